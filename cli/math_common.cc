// What the `rotsync math ...` subcommands share: flags, word options, the
// help footer, and the quaternion and axis-angle lines.
#include "cli/math_common.h"

#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "cli/output.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/types.h"

namespace rotsync::cli::math_internal {

using math::AngleUnit;
using math::AxisAngle;
using math::Quat;

namespace {

constexpr std::string_view kFooter =
    "Conventions:\n"
    "  Quaternions are written x y z w (scalar last). q and -q are the same\n"
    "  orientation; results are printed canonical (w >= 0).\n"
    "  An angle given as input needs its unit, --degrees or --radians;\n"
    "  angles printed are radians unless --degrees.\n"
    "  Euler sequences: upper case intrinsic (YXZ, Unity's and Godot's\n"
    "  order), lower case extrinsic (xyz); intrinsic ABC(a, b, c) equals\n"
    "  extrinsic cba(c, b, a). Frames are right-handed; world = q * local.\n"
    "  --json prints one JSON document. Bad input: exit status 2, one line\n"
    "  on stderr naming the field.";

}  // namespace

void add_json_flag(CLI::App* cmd, bool& json) {
  cmd->add_flag("--json", json, "Print one JSON document instead of text");
}

void add_unit_flags(CLI::App* cmd, UnitFlags& units, const std::string& what,
                    bool required) {
  cli::add_unit_flags(cmd, units, what + " in degrees",
                      what + " in radians" + (required ? "" : " (the default)"));
}

CLI::Option* add_words(CLI::App* cmd, const std::string& name, Words& words,
                       int n, const std::string& type_name,
                       const std::string& description, bool required) {
  CLI::Option* opt = cmd->add_option(name, words, description)->expected(n);
  opt->required(required);
  return opt->option_text(type_name + (required ? " REQUIRED" : ""));
}

void add_positionals(CLI::App* cmd, const std::string& name, Words& words,
                     const std::string& type_name,
                     const std::string& description) {
  cmd->add_option(name, words, description)
      ->required()
      ->option_text(type_name + " REQUIRED");
}

void add_notes(CLI::App* cmd, std::string_view notes) {
  cmd->footer(std::string(notes) + (notes.empty() ? "" : "\n\n") +
              std::string(kFooter));
}

std::string quat_line(const Quat& q) {
  return "quaternion (x y z w): " + human_quat(q) + "\n";
}

std::string axis_angle_line(const AxisAngle& a, AngleUnit unit) {
  return "axis-angle (ax ay az angle, " + std::string(unit_name(unit)) +
         "): " + human_vec3(a.axis) + " " +
         human_number(math::from_radians(a.angle_rad, unit)) + "\n";
}

}  // namespace rotsync::cli::math_internal
