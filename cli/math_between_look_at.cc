// `rotsync math between` (shortest-arc rotation between two directions) and
// `rotsync math look-at` (orientation looking along a direction).
#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/math_common.h"
#include "cli/math_subcommands.h"
#include "cli/output.h"
#include "cli/run.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/result.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::math_internal {

using math::AngleUnit;
using math::AxisAngle;
using math::Quat;
using math::Vec3;

namespace {

// The library names fields as its parameters ("from", "direction"); the
// CLI names them as the options the user typed.
math::Error as_option(math::Error e) {
  if (e.field == "direction") {
    e.field = "--dir";
  } else if (!e.field.empty()) {
    e.field = "--" + e.field;
  }
  return e;
}

template <typename T>
T option_value_or_throw(math::Result<T> r) {
  if (!r) throw UsageError(as_option(r.error()));
  return std::move(r).value();
}

}  // namespace

// --- between -----------------------------------------------------------------

namespace {

struct BetweenOptions {
  Words from, to;
  UnitFlags units;
  bool json = false;
};

void run_between(const BetweenOptions& o, std::ostream& out) {
  const Vec3 from = parse_direction(o.from, "--from");
  const Vec3 to = parse_direction(o.to, "--to");
  const Quat q = option_value_or_throw(math::rotation_between(from, to));
  const AxisAngle a = math::to_axis_angle(q);
  const AngleUnit unit = output_unit(o.units);
  if (o.json) {
    Json doc;
    doc["quaternion"] = json_quat(q);
    doc["axis_angle"] = json_axis_angle(a, unit);
    print_json(out, doc);
  } else {
    out << quat_line(q) << axis_angle_line(a, unit);
  }
}

}  // namespace

void add_between(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<BetweenOptions>();
  CLI::App* cmd = math->add_subcommand(
      "between", "Shortest-arc rotation from one direction to another");
  add_notes(cmd,
            "Lengths do not matter. Exact at every angle up to 180 degrees; "
            "for exactly\nopposite directions the axis is a fixed "
            "perpendicular one.");
  add_words(cmd, "--from", o->from, 3, "X Y Z", "Start direction (not zero)",
            true);
  add_words(cmd, "--to", o->to, 3, "X Y Z", "End direction (not zero)", true);
  add_unit_flags(cmd, o->units, "The axis-angle output", false);
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_between(*o, out); });
}

// --- look-at -----------------------------------------------------------------

namespace {

struct LookAtOptions {
  Words dir, from, to, up;
  std::string forward = "+z";
  bool json = false;
  CLI::Option* dir_opt = nullptr;
  CLI::Option* from_opt = nullptr;
  CLI::Option* to_opt = nullptr;
  CLI::Option* up_opt = nullptr;
};

math::Forward parse_forward(const std::string& f) {
  if (f == "+z" || f == "z" || f == "+Z" || f == "Z")
    return math::Forward::kPlusZ;
  if (f == "-z" || f == "-Z") return math::Forward::kMinusZ;
  throw UsageError("--forward", "must be +z or -z, got '" + f + "'");
}

void run_look_at(const LookAtOptions& o, std::ostream& out) {
  const bool by_dir = o.dir_opt->count() > 0;
  const bool by_points = o.from_opt->count() > 0 || o.to_opt->count() > 0;
  if (by_dir == by_points) {
    throw UsageError("", by_dir
                             ? "give either --dir or --from and --to, not both"
                             : "give --dir X Y Z, or --from X Y Z --to X Y Z");
  }
  if (by_points && o.from_opt->count() == 0) {
    throw UsageError("--from", "is required with --to (the point looking)");
  }
  if (by_points && o.to_opt->count() == 0) {
    throw UsageError("--to", "is required with --from (the point looked at)");
  }
  const math::Forward forward = parse_forward(o.forward);
  const Vec3 up =
      o.up_opt->count() > 0 ? parse_direction(o.up, "--up") : Vec3(0, 1, 0);
  Vec3 dir;
  Quat q;
  if (by_dir) {
    dir = parse_direction(o.dir, "--dir");
    q = option_value_or_throw(math::look_at(dir, up, forward));
  } else {
    const Vec3 from = parse_point(o.from, "--from");
    const Vec3 to = parse_point(o.to, "--to");
    q = option_value_or_throw(math::look_at_point(from, to, up, forward));
    dir = value_or_throw(math::check_direction(to - from, "--to"));
  }
  // look_at's documented fallback: up parallel to the direction gives no
  // roll, and the result is the shortest turn from the forward axis.
  const bool up_ignored =
      std::sqrt(glm::dot(glm::cross(up, dir), glm::cross(up, dir))) <=
      math::kLookAtParallelTolerance;
  const bool plus_z = forward == math::Forward::kPlusZ;
  const Vec3 forward_world = math::rotate(q, Vec3(0, 0, plus_z ? 1 : -1));
  const Vec3 up_world = math::rotate(q, Vec3(0, 1, 0));
  if (o.json) {
    Json doc;
    doc["quaternion"] = json_quat(q);
    doc["forward"] = plus_z ? "+z" : "-z";
    doc["forward_world"] = json_vec3(forward_world);
    doc["up_world"] = json_vec3(up_world);
    doc["up_ignored"] = up_ignored;
    print_json(out, doc);
    return;
  }
  out << quat_line(q);
  out << "local " << (plus_z ? "+z" : "-z")
      << " (forward) points along: " << human_vec3(forward_world) << "\n";
  out << "local +y (up) points along: " << human_vec3(up_world) << "\n";
  if (up_ignored) {
    out << "note: the direction is parallel to up, which then gives no roll: "
           "this is the shortest turn from the forward axis\n";
  }
}

}  // namespace

void add_look_at(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<LookAtOptions>();
  CLI::App* cmd = math->add_subcommand(
      "look-at", "Orientation looking along a direction or at a point");
  add_notes(cmd,
            "Give --dir, or --from and --to. The forward axis points along "
            "the direction and\n+y as close to --up as it can be. When the "
            "direction is parallel to up, up gives\nno roll and the result "
            "is the shortest turn from the forward axis.");
  o->dir_opt = add_words(cmd, "--dir", o->dir, 3, "X Y Z",
                         "Direction to look along (not zero)");
  o->from_opt = add_words(cmd, "--from", o->from, 3, "X Y Z",
                          "Position of the object (with --to)");
  o->to_opt = add_words(cmd, "--to", o->to, 3, "X Y Z",
                        "Point to look at (with --from)");
  o->up_opt = add_words(cmd, "--up", o->up, 3, "X Y Z",
                        "Desired up direction (default 0 1 0)");
  cmd->add_option("--forward", o->forward,
                  "The object's forward axis: +z (default; the tutorial's and "
                  "most models') or -z (OpenGL cameras, GLM quatLookAtRH)")
      ->option_text("+z|-z");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_look_at(*o, out); });
}

}  // namespace rotsync::cli::math_internal
