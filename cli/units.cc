#include "cli/units.h"

#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "cli/run.h"
#include "rotsync/math/types.h"

namespace rotsync::cli {

void add_unit_flags(CLI::App* cmd, UnitFlags& flags, const std::string& degrees_help,
                    const std::string& radians_help) {
  cmd->add_flag("--degrees", flags.degrees, degrees_help);
  cmd->add_flag("--radians", flags.radians, radians_help);
}

math::AngleUnit output_unit(const UnitFlags& flags) {
  if (flags.degrees && flags.radians) {
    throw UsageError("", "give --degrees or --radians, not both");
  }
  return flags.degrees ? math::AngleUnit::kDegrees : math::AngleUnit::kRadians;
}

math::AngleUnit required_unit(const UnitFlags& flags, std::string_view option) {
  const math::AngleUnit unit = output_unit(flags);
  if (!flags.degrees && !flags.radians) {
    // A bare number of degrees read as radians is a silent, large error.
    throw UsageError("", std::string(option) +
                             " needs a unit: add --degrees or --radians");
  }
  return unit;
}

void refuse_unit_flags(const UnitFlags& flags, std::string_view to,
                       std::string_view got) {
  if (!flags.degrees && !flags.radians) return;
  throw UsageError(flags.degrees ? "--degrees" : "--radians",
                   "applies to " + std::string(to) + " only, not " +
                       std::string(got));
}

}  // namespace rotsync::cli
