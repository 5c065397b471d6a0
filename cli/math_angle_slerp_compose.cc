// `rotsync math angle`, `slerp` and `compose`: two orientations (and for
// slerp a fraction) given as positional numbers.
#include <array>
#include <cstddef>
#include <memory>
#include <ostream>
#include <span>
#include <string_view>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/math_common.h"
#include "cli/math_subcommands.h"
#include "cli/output.h"
#include "cli/run.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::math_internal {

using math::AngleUnit;
using math::Quat;

namespace {

// Quaternion i (0-based) of positional words already counted.
Quat positional_quat(const Words& words, std::size_t i,
                     std::string_view field) {
  return parse_unit_quat(std::span(words).subspan(4 * i, 4), field);
}

}  // namespace

// --- angle -------------------------------------------------------------------

namespace {

struct AngleOptions {
  Words values;
  UnitFlags units;
  bool json = false;
};

void run_angle(const AngleOptions& o, std::ostream& out) {
  require_count(o.values, "quaternions",
                std::array<std::string_view, 8>{"a.x", "a.y", "a.z", "a.w",
                                                "b.x", "b.y", "b.z", "b.w"});
  const Quat a = positional_quat(o.values, 0, "a");
  const Quat b = positional_quat(o.values, 1, "b");
  const AngleUnit unit = output_unit(o.units);
  const double angle = math::from_radians(math::angle_between(a, b), unit);
  if (o.json) {
    Json doc;
    doc["angle"] = json_number(angle);
    doc["unit"] = unit_name(unit);
    print_json(out, doc);
  } else {
    out << "angle: " << human_angle(angle, unit) << "\n";
  }
}

}  // namespace

void add_angle(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<AngleOptions>();
  CLI::App* cmd =
      math->add_subcommand("angle", "3D angle between two orientations");
  add_notes(cmd,
            "The angle of the rotation taking a to b, in [0, 180] degrees; "
            "q and -q are the\nsame orientation (angle 0).");
  add_positionals(cmd, "quaternions", o->values, "AX AY AZ AW BX BY BZ BW",
                  "a, then b, each x y z w");
  add_unit_flags(cmd, o->units, "The angle", false);
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_angle(*o, out); });
}

// --- slerp -------------------------------------------------------------------

namespace {

struct SlerpOptions {
  Words values;
  bool json = false;
};

void run_slerp(const SlerpOptions& o, std::ostream& out) {
  require_count(
      o.values, "arguments",
      std::array<std::string_view, 9>{"a.x", "a.y", "a.z", "a.w", "b.x", "b.y",
                                      "b.z", "b.w", "t"});
  const Quat a = positional_quat(o.values, 0, "a");
  const Quat b = positional_quat(o.values, 1, "b");
  const double t =
      value_or_throw(math::check_finite(parse_number(o.values[8], "t"), "t"));
  const Quat q = math::canonical(math::slerp(a, b, t));
  if (o.json) {
    Json doc;
    doc["quaternion"] = json_quat(q);
    doc["t"] = json_number(t);
    print_json(out, doc);
  } else {
    out << quat_line(q);
  }
}

}  // namespace

void add_slerp(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<SlerpOptions>();
  CLI::App* cmd = math->add_subcommand(
      "slerp", "Spherical interpolation from a to b at fraction t");
  add_notes(cmd,
            "t = 0 gives a, t = 1 gives b, at constant angular speed along "
            "the shorter arc;\nt outside [0, 1] extrapolates along the same "
            "great circle.");
  add_positionals(cmd, "arguments", o->values, "AX AY AZ AW BX BY BZ BW T",
                  "a and b (x y z w each), then t");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_slerp(*o, out); });
}

// --- compose -----------------------------------------------------------------

namespace {

struct ComposeOptions {
  Words values;
  bool json = false;
};

void run_compose(const ComposeOptions& o, std::ostream& out) {
  require_count(o.values, "quaternions",
                std::array<std::string_view, 8>{
                    "first.x", "first.y", "first.z", "first.w", "second.x",
                    "second.y", "second.z", "second.w"});
  const Quat first = positional_quat(o.values, 0, "first");
  const Quat second = positional_quat(o.values, 1, "second");
  const Quat q = math::canonical(math::compose(first, second));
  if (o.json) {
    Json doc;
    doc["quaternion"] = json_quat(q);
    print_json(out, doc);
  } else {
    out << quat_line(q);
  }
}

}  // namespace

void add_compose(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<ComposeOptions>();
  CLI::App* cmd = math->add_subcommand(
      "compose", "Compose two rotations, the first given applied first");
  add_notes(cmd,
            "The result is second * first (Hamilton product): apply the "
            "first, then the\nsecond, as with matrices.");
  add_positionals(cmd, "quaternions", o->values, "X1 Y1 Z1 W1 X2 Y2 Z2 W2",
                  "first, then second, each x y z w");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_compose(*o, out); });
}

}  // namespace rotsync::cli::math_internal
