#include "cli/math_commands.h"

#include <ostream>

#include <CLI/CLI.hpp>

#include "cli/math_common.h"
#include "cli/math_subcommands.h"

namespace rotsync::cli {

CLI::App* add_math_commands(CLI::App& app, std::ostream& out) {
  using namespace math_internal;
  CLI::App* math = app.add_subcommand(
      "math", "Orientation math on the command line (no server needed)");
  math->require_subcommand(1);
  add_notes(math, "");
  add_convert(math, out);
  add_explain(math, out);
  add_angle(math, out);
  add_slerp(math, out);
  add_between(math, out);
  add_look_at(math, out);
  add_towards(math, out);
  add_rotate(math, out);
  add_compose(math, out);
  return math;
}

}  // namespace rotsync::cli
