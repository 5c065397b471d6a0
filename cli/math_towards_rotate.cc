// `rotsync math towards` (a rate-limited turn, step by step) and
// `rotsync math rotate` (a point by a quaternion).
#include <cmath>
#include <cstdint>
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
#include "rotsync/math/quaternion.h"
#include "rotsync/math/rotate_towards.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::math_internal {

using math::AngleUnit;
using math::Quat;
using math::Vec3;

// --- towards -----------------------------------------------------------------

namespace {

// `towards` without --steps refuses trajectories longer than this rather
// than flooding the terminal; --steps itself is capped at kMaxSteps.
constexpr std::uint64_t kMaxTrajectoryWithoutSteps = 10000;
constexpr std::uint64_t kMaxSteps = 1000000;

struct TowardsOptions {
  Words from, to;
  std::string max_angle, steps;
  UnitFlags units;
  bool json = false;
  CLI::Option* steps_opt = nullptr;
};

void run_towards(const TowardsOptions& o, std::ostream& out) {
  const Quat start = parse_unit_quat(o.from, "--from");
  const Quat target = parse_unit_quat(o.to, "--to");
  const AngleUnit unit = required_unit(o.units, "--max-angle");
  const double max_angle = value_or_throw(math::check_non_negative(
      parse_number(o.max_angle, "--max-angle"), "--max-angle"));
  const double max_rad = math::to_radians(max_angle, unit);
  const double total = math::angle_between(start, target);
  const std::uint64_t arrive = math::steps_to_arrive(total, max_rad);
  const bool never = total > 0 && !(max_rad > 0);

  std::uint64_t limit;
  if (o.steps_opt->count() > 0) {
    limit = parse_count(o.steps, "--steps", kMaxSteps);
  } else if (never || arrive > kMaxTrajectoryWithoutSteps) {
    throw UsageError(
        "--max-angle",
        "a step of " + human_angle(max_angle, unit) +
            (never ? " never arrives"
                   : " takes " + std::to_string(arrive) + " steps to arrive") +
            " (" + human_angle(math::from_radians(total, unit), unit) +
            " to turn)" +
            (never ? std::string()
                   : ", more than the " +
                         std::to_string(kMaxTrajectoryWithoutSteps) +
                         " steps printed without --steps") +
            "; pass --steps N to print the first N steps, or a larger "
            "--max-angle");
  } else {
    // Arrival is at step `arrive`; one more covers a quotient rounded down.
    limit = arrive + 1;
  }

  Json trajectory = Json::array();
  std::string text;
  bool arrived = false;
  std::uint64_t k = 0;
  for (;; ++k) {
    // Closed form from the start of the turn: k steps of max_rad along one
    // great arc are one step of k * max_rad (rotate_towards.h), so rounding
    // does not accumulate. Arrival is exact: the target itself, sign-aligned
    // with the start.
    const double turned = static_cast<double>(k) * max_rad;
    const Quat q = k == 0 ? start : math::rotate_towards(start, target, turned);
    arrived = total <= turned;
    const double remaining = math::from_radians(
        arrived ? 0.0 : math::angle_between(q, target), unit);
    if (o.json) {
      Json step;
      step["step"] = k;
      step["quaternion"] = json_quat(q);
      step["remaining"] = json_number(remaining);
      trajectory.push_back(std::move(step));
    } else {
      text += "step " + std::to_string(k) + ": " + human_quat(q) +
              "  remaining " + human_angle(remaining, unit) + "\n";
    }
    if (arrived || k >= limit) break;
  }
  if (o.json) {
    Json doc;
    doc["unit"] = unit_name(unit);
    doc["max_angle"] = json_number(max_angle);
    doc["angle"] = json_number(math::from_radians(total, unit));
    doc["steps_to_arrive"] = never ? Json(nullptr) : Json(arrive);
    doc["arrived"] = arrived;
    doc["trajectory"] = std::move(trajectory);
    print_json(out, doc);
    return;
  }
  out << text;
  if (arrived) {
    out << "arrived at step " << k << "\n";
  } else {
    out << "not arrived after " << k << " steps"
        << (never ? " (a step of 0 never arrives)"
                  : " (arrival at step " + std::to_string(arrive) + ")")
        << "\n";
  }
}

}  // namespace

void add_towards(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<TowardsOptions>();
  CLI::App* cmd = math->add_subcommand(
      "towards", "Turn toward a target, at most --max-angle per step");
  add_notes(cmd,
            "Prints step 0 (the start) and each step until arrival, or until "
            "--steps N:\nthe orientation and the angle still to turn. Each "
            "step turns at most --max-angle\n(the true 3D angle) along the "
            "shorter arc; arrival is exact, at step\nceil(angle / "
            "max-angle). --max-angle 0 never moves. --max-angle needs its "
            "unit:\n--degrees or --radians.");
  add_words(cmd, "--from", o->from, 4, "X Y Z W", "Start orientation", true);
  add_words(cmd, "--to", o->to, 4, "X Y Z W", "Target orientation", true);
  cmd->add_option("--max-angle", o->max_angle,
                  "Largest 3D rotation angle of one step (>= 0)")
      ->required()
      ->option_text("A REQUIRED");
  o->steps_opt =
      cmd->add_option(
             "--steps", o->steps,
             "Print at most N steps (without it, trajectories "
             "longer than " +
                 std::to_string(kMaxTrajectoryWithoutSteps) +
                 " steps are refused; N <= " + std::to_string(kMaxSteps) + ")")
          ->option_text("N");
  add_unit_flags(cmd, o->units, "--max-angle and the remaining angles", true);
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_towards(*o, out); });
}

// --- rotate ------------------------------------------------------------------

namespace {

struct RotateOptions {
  Words quat, point, pivot;
  bool json = false;
  CLI::Option* pivot_opt = nullptr;
};

void run_rotate(const RotateOptions& o, std::ostream& out) {
  const Quat q = parse_unit_quat(o.quat, "--quat");
  const Vec3 point = parse_point(o.point, "--point");
  const bool has_pivot = o.pivot_opt->count() > 0;
  const Vec3 pivot = has_pivot ? parse_point(o.pivot, "--pivot") : Vec3(0);
  const Vec3 p =
      has_pivot ? math::rotate_about(q, point, pivot) : math::rotate(q, point);
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
    throw UsageError(has_pivot ? "--point, --pivot" : "--point",
                     "too large: the rotated point overflows a double");
  }
  if (o.json) {
    Json doc;
    doc["point"] = json_vec3(p);
    print_json(out, doc);
  } else {
    out << "point: " << human_vec3(p) << "\n";
  }
}

}  // namespace

void add_rotate(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<RotateOptions>();
  CLI::App* cmd = math->add_subcommand(
      "rotate", "Rotate a point (about the origin or a pivot)");
  add_notes(cmd, "Prints pivot + q * (point - pivot).");
  add_words(cmd, "--quat", o->quat, 4, "X Y Z W", "The rotation", true);
  add_words(cmd, "--point", o->point, 3, "X Y Z", "The point", true);
  o->pivot_opt = add_words(cmd, "--pivot", o->pivot, 3, "X Y Z",
                           "Rotate about this point (default the origin)");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_rotate(*o, out); });
}

}  // namespace rotsync::cli::math_internal
