// What the `rotsync math ...` subcommands share: their flags and word
// options, the help footer, and the text lines several of them print.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/units.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/types.h"

namespace rotsync::cli::math_internal {

using Words = std::vector<std::string>;

void add_json_flag(CLI::App* cmd, bool& json);

// --degrees and --radians (cli/units.h) for `what`: "<what> in degrees",
// "<what> in radians", and " (the default)" after the latter unless
// `required` (the subcommand reads an angle: it needs one of them).
void add_unit_flags(CLI::App* cmd, UnitFlags& units, const std::string& what,
                    bool required);

// An option of exactly n words; CLI11 refuses another count (given twice, it
// has 2n words). The help shows `type_name` as is ("X Y Z W", not CLI11's
// "X Y Z W x 4").
CLI::Option* add_words(CLI::App* cmd, const std::string& name, Words& words,
                       int n, const std::string& type_name,
                       const std::string& description, bool required = false);

// The positional numbers of a subcommand: all words that are not options,
// counted by the subcommand (CLI11 2.1 does not split a vector positional
// with expected(4) from the next one).
void add_positionals(CLI::App* cmd, const std::string& name, Words& words,
                     const std::string& type_name,
                     const std::string& description);

// Each subcommand's help ends with its own notes and the conventions.
void add_notes(CLI::App* cmd, std::string_view notes);

// "quaternion (x y z w): ...\n".
std::string quat_line(const math::Quat& q);
// "axis-angle (ax ay az angle, <unit>): ...\n".
std::string axis_angle_line(const math::AxisAngle& a, math::AngleUnit unit);

}  // namespace rotsync::cli::math_internal
