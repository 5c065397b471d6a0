// Angle units on the command line.
//
// The rule: a value the CLI reads as an angle or an angular speed needs its
// unit said, --degrees or --radians (not both), unless the option's name
// carries it (create-object's --max-speed-rad, --max-speed-deg). Nothing
// is assumed: `--euler YXZ 90 0 0` alone is refused, not read as 90
// radians. Angles the CLI only prints are radians unless --degrees
// (--radians is accepted there too).
#pragma once

#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "rotsync/math/types.h"

namespace rotsync::cli {

struct UnitFlags {
  bool degrees = false;
  bool radians = false;
};

// Adds --degrees and --radians to cmd, with these help texts.
void add_unit_flags(CLI::App* cmd, UnitFlags& flags, const std::string& degrees_help,
                    const std::string& radians_help);

// The unit of the angles read from `option` ("--euler", "speed"). Throws
// UsageError: "<option> needs a unit: add --degrees or --radians" when
// neither flag is given, and for both.
math::AngleUnit required_unit(const UnitFlags& flags, std::string_view option);

// The unit of printed angles: degrees with --degrees, else radians. Throws
// UsageError for both flags.
math::AngleUnit output_unit(const UnitFlags& flags);

// Throws UsageError("--degrees" or "--radians", "applies to <to> only, not
// <got>") if either flag is given: for a form that has no angle.
void refuse_unit_flags(const UnitFlags& flags, std::string_view to,
                       std::string_view got);

}  // namespace rotsync::cli
