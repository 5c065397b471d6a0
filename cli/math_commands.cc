#include "cli/math_commands.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/output.h"
#include "cli/run.h"
#include "rotsync/math/euler.h"
#include "rotsync/math/explain.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/matrix.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/rotate_towards.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli {
namespace {

using math::AngleUnit;
using math::AxisAngle;
using math::Quat;
using math::Vec3;
using Words = std::vector<std::string>;

// `towards` without --steps refuses trajectories longer than this rather
// than flooding the terminal; --steps itself is capped at kMaxSteps.
constexpr std::uint64_t kMaxTrajectoryWithoutSteps = 10000;
constexpr std::uint64_t kMaxSteps = 1000000;

constexpr std::string_view kFooter =
    "Conventions:\n"
    "  Quaternions are written x y z w (scalar last). q and -q are the same\n"
    "  orientation; results are printed canonical (w >= 0).\n"
    "  Angles are radians unless --degrees (input and output).\n"
    "  Euler sequences: upper case intrinsic (YXZ, Unity's and Godot's\n"
    "  order), lower case extrinsic (xyz); intrinsic ABC(a, b, c) equals\n"
    "  extrinsic cba(c, b, a). Frames are right-handed; world = q * local.\n"
    "  --json prints one JSON document. Bad input: exit status 2, one line\n"
    "  on stderr naming the field.";

AngleUnit unit_of(bool degrees) {
  return degrees ? AngleUnit::kDegrees : AngleUnit::kRadians;
}

void add_json_flag(CLI::App* cmd, bool& json) {
  cmd->add_flag("--json", json, "Print one JSON document instead of text");
}

void add_degrees_flag(CLI::App* cmd, bool& degrees, const std::string& what) {
  cmd->add_flag("--degrees", degrees, what + " in degrees (default radians)");
}

// An option of exactly n words; CLI11 refuses another count (given twice, it
// has 2n words). The help shows `type_name` as is ("X Y Z W", not CLI11's
// "X Y Z W x 4").
CLI::Option* add_words(CLI::App* cmd, const std::string& name, Words& words,
                       int n, const std::string& type_name,
                       const std::string& description, bool required = false) {
  CLI::Option* opt = cmd->add_option(name, words, description)->expected(n);
  opt->required(required);
  return opt->option_text(type_name + (required ? " REQUIRED" : ""));
}

// The positional numbers of a subcommand: all words that are not options,
// counted by the subcommand (CLI11 2.1 does not split a vector positional
// with expected(4) from the next one).
void add_positionals(CLI::App* cmd, const std::string& name, Words& words,
                     const std::string& type_name,
                     const std::string& description) {
  cmd->add_option(name, words, description)
      ->required()
      ->option_text(type_name + " REQUIRED");
}

// Each subcommand's help ends with its own notes and the conventions.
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

// --- convert -----------------------------------------------------------------

enum class Form { kQuat, kEuler, kAxisAngle, kMatrix, kMat4 };

struct Target {
  Form form;
  std::optional<math::EulerSequence> sequence;  // for kEuler
};

Target parse_target(const std::string& to) {
  if (to == "quat") return {Form::kQuat, std::nullopt};
  if (to == "axis-angle") return {Form::kAxisAngle, std::nullopt};
  if (to == "matrix") return {Form::kMatrix, std::nullopt};
  if (to == "mat4") return {Form::kMat4, std::nullopt};
  constexpr std::string_view kEuler = "euler:";
  if (to.starts_with(kEuler)) {
    auto seq = math::EulerSequence::parse(to.substr(kEuler.size()));
    if (!seq) throw UsageError("--to", seq.error().message);
    return {Form::kEuler, *seq};
  }
  if (to == "euler") {
    throw UsageError("--to",
                     "'euler' needs a sequence: euler:SEQ, e.g. euler:YXZ "
                     "(intrinsic) or euler:xyz (extrinsic)");
  }
  throw UsageError("--to", "'" + to +
                               "' is not a form; expected quat, euler:SEQ, "
                               "axis-angle, matrix or mat4");
}

struct ConvertOptions {
  Words quat, euler, axis_angle, matrix;
  std::string to;
  bool degrees = false;
  bool json = false;
  CLI::Option* quat_opt = nullptr;
  CLI::Option* euler_opt = nullptr;
  CLI::Option* axis_angle_opt = nullptr;
  CLI::Option* matrix_opt = nullptr;
};

Quat convert_input(const ConvertOptions& o, AngleUnit unit) {
  std::string given;
  int count = 0;
  for (const CLI::Option* opt :
       {o.quat_opt, o.euler_opt, o.axis_angle_opt, o.matrix_opt}) {
    if (opt->count() == 0) continue;
    given += (count++ == 0 ? "" : " and ") + opt->get_name();
  }
  if (count != 1) {
    throw UsageError("",
                     "give exactly one input: --quat, --euler, "
                     "--axis-angle or --matrix" +
                         (count == 0 ? std::string() : " (got " + given + ")"));
  }
  if (o.quat_opt->count() > 0) return parse_unit_quat(o.quat, "--quat");
  if (o.euler_opt->count() > 0) {
    require_count(o.euler, "--euler",
                  std::array<std::string_view, 4>{"SEQ", "A", "B", "C"});
    auto seq = math::EulerSequence::parse(o.euler[0]);
    if (!seq) throw UsageError("--euler", seq.error().message);
    const auto a =
        parse_numbers(std::span(o.euler).subspan(1), "--euler",
                      std::array<std::string_view, 3>{"A", "B", "C"});
    return value_or_throw(math::from_euler(*seq, Vec3(a[0], a[1], a[2]), unit)
                              .with_field("--euler"));
  }
  if (o.axis_angle_opt->count() > 0) {
    const auto v = parse_numbers(
        o.axis_angle, "--axis-angle",
        std::array<std::string_view, 4>{"ax", "ay", "az", "angle"});
    const Vec3 axis = value_or_throw(
        math::check_direction(Vec3(v[0], v[1], v[2]), "--axis-angle axis"));
    const double angle =
        value_or_throw(math::check_finite(v[3], "--axis-angle angle"));
    return value_or_throw(
        math::from_axis_angle(axis, math::to_radians(angle, unit))
            .with_field("--axis-angle"));
  }
  const auto v = parse_numbers(
      o.matrix, "--matrix",
      std::array<std::string_view, 9>{"m00", "m01", "m02", "m10", "m11", "m12",
                                      "m20", "m21", "m22"});
  math::Mat3 m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      m[c][r] = v[static_cast<std::size_t>(3 * r + c)];
  }
  return value_or_throw(math::from_mat3(m).with_field("--matrix"));
}

void run_convert(const ConvertOptions& o, std::ostream& out) {
  const AngleUnit unit = unit_of(o.degrees);
  const Target target = parse_target(o.to);
  const Quat q = convert_input(o, unit);
  Json doc;
  doc["quaternion"] = json_quat(q);
  std::string text;
  switch (target.form) {
    case Form::kQuat:
      text = quat_line(q);
      break;
    case Form::kEuler: {
      const math::EulerAngles e = math::to_euler(q, *target.sequence, unit);
      doc["euler"] = json_euler(e, unit);
      text = "euler " + e.sequence.name() + " (" +
             (e.sequence.intrinsic() ? "intrinsic" : "extrinsic") + ", " +
             std::string(unit_name(unit)) + "): " + human_vec3(e.angles) + "\n";
      if (e.gimbal_lock) {
        text +=
            "gimbal lock: the middle angle is at its limit, so the first and "
            "third axes coincide and only their combination is determined; "
            "it is all in the first angle, the third is 0\n";
      }
      break;
    }
    case Form::kAxisAngle: {
      const AxisAngle a = math::to_axis_angle(q);
      doc["axis_angle"] = json_axis_angle(a, unit);
      text = axis_angle_line(a, unit);
      break;
    }
    case Form::kMatrix: {
      const math::Mat3 m = math::to_mat3(q);
      doc["matrix"] = json_matrix(m);
      text = "matrix (row-major; world = M * local):\n" + human_matrix(m);
      break;
    }
    case Form::kMat4: {
      const math::Mat4 m = math::to_mat4(q);
      doc["matrix"] = json_matrix(m);
      text = "mat4 (row-major; world = M * local, no translation):\n" +
             human_matrix(m);
      break;
    }
  }
  if (o.json) {
    print_json(out, doc);
  } else {
    out << text;
  }
}

void add_convert(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<ConvertOptions>();
  CLI::App* cmd = math->add_subcommand(
      "convert", "Convert: quaternion, Euler angles, axis-angle, matrix");
  add_notes(cmd,
            "Give exactly one input form. Euler angles are in the order of "
            "SEQ: --euler YXZ 90 45 0\n"
            "is Ry(90) * Rx(45) * Rz(0). At gimbal lock (middle angle at its "
            "limit) the\nfirst angle holds the whole turn about the "
            "coinciding axes, the third is 0.\n"
            "Matrices act on column vectors (world = M * local) and are "
            "written row by row;\nmat4 is the same rotation as a 4x4 "
            "homogeneous matrix.");
  o->quat_opt = add_words(cmd, "--quat", o->quat, 4, "X Y Z W",
                          "Input: a unit quaternion");
  o->euler_opt = add_words(cmd, "--euler", o->euler, 4, "SEQ A B C",
                           "Input: Euler angles in sequence SEQ (e.g. YXZ "
                           "intrinsic, xyz extrinsic)");
  o->axis_angle_opt =
      add_words(cmd, "--axis-angle", o->axis_angle, 4, "AX AY AZ ANGLE",
                "Input: a rotation of ANGLE about the axis "
                "(any length but zero)");
  o->matrix_opt = add_words(cmd, "--matrix", o->matrix, 9, "M00 M01 ... M22",
                            "Input: a 3x3 rotation matrix, row by row");
  cmd->add_option("--to", o->to,
                  "Output form: quat, euler:SEQ (e.g. euler:YXZ), axis-angle, "
                  "matrix or mat4")
      ->required()
      ->option_text("FORM REQUIRED");
  add_degrees_flag(cmd, o->degrees, "Input and output angles");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_convert(*o, out); });
}

// --- explain -----------------------------------------------------------------

struct ExplainOptions {
  Words values;
  bool degrees = false;
  bool json = false;
};

void run_explain(const ExplainOptions& o, std::ostream& out) {
  const Quat q = parse_quat(o.values, "quaternion");
  // explain() accepts any finite, non-zero quaternion: check_unit_quat with
  // no limit on the norm checks exactly that. Before it, a non-zero
  // quaternion whose norm underflows or overflows, which explain() could
  // not normalise (and which check_unit_quat would call "zero").
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  const bool finite = std::isfinite(q.x) && std::isfinite(q.y) &&
                      std::isfinite(q.z) && std::isfinite(q.w);
  if (finite && q != math::quat_xyzw(0, 0, 0, 0) &&
      (norm == 0 || std::isinf(norm))) {
    throw UsageError("quaternion", "components " + join_words(o.values) +
                                       " are too " +
                                       (norm == 0 ? "small" : "large") +
                                       " for their norm to be computed in "
                                       "double precision");
  }
  (void)value_or_throw(math::check_unit_quat(
      q, "quaternion", std::numeric_limits<double>::infinity()));

  const math::Explanation e = math::explain(q);
  if (!o.json) {
    out << e.text << "\n";
    return;
  }
  const AngleUnit unit = unit_of(o.degrees);
  Json doc;
  doc["input"] = json_quat(q);
  doc["norm"] = json_number(e.norm);
  doc["unit_length"] = std::abs(e.norm - 1) <= 1e-9;
  doc["quaternion"] = json_quat(e.unit);
  doc["axis_angle"] = json_axis_angle(e.axis_angle, unit);
  doc["nearest_axis"] =
      std::string(e.nearest_axis_sign < 0 ? "-" : "+") + e.nearest_axis;
  doc["off_axis_angle"] = json_number(math::from_radians(e.off_axis_rad, unit));
  doc["unit"] = unit_name(unit);
  doc["text"] = e.text;
  print_json(out, doc);
}

void add_explain(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<ExplainOptions>();
  CLI::App* cmd = math->add_subcommand(
      "explain", "Explain a quaternion in words (angle, axis)");
  add_notes(cmd,
            "Any finite non-zero quaternion is accepted; one off unit length "
            "is read as its\nnormalised self, and the text says so. "
            "Example: explain 0.7 0 0 0.7");
  add_positionals(cmd, "quaternion", o->values, "X Y Z W",
                  "The quaternion, x y z w");
  add_degrees_flag(cmd, o->degrees, "JSON angles");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_explain(*o, out); });
}

// --- angle, slerp, compose: positional quaternions
// ----------------------------

constexpr std::array<std::string_view, 4> kXyzw = {"x", "y", "z", "w"};

// Quaternion i (0-based) of positional words already counted.
Quat positional_quat(const Words& words, std::size_t i,
                     std::string_view field) {
  return parse_unit_quat(std::span(words).subspan(4 * i, 4), field);
}

struct AngleOptions {
  Words values;
  bool degrees = false;
  bool json = false;
};

void run_angle(const AngleOptions& o, std::ostream& out) {
  require_count(o.values, "quaternions",
                std::array<std::string_view, 8>{"a.x", "a.y", "a.z", "a.w",
                                                "b.x", "b.y", "b.z", "b.w"});
  const Quat a = positional_quat(o.values, 0, "a");
  const Quat b = positional_quat(o.values, 1, "b");
  const AngleUnit unit = unit_of(o.degrees);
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

void add_angle(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<AngleOptions>();
  CLI::App* cmd =
      math->add_subcommand("angle", "3D angle between two orientations");
  add_notes(cmd,
            "The angle of the rotation taking a to b, in [0, 180] degrees; "
            "q and -q are the\nsame orientation (angle 0).");
  add_positionals(cmd, "quaternions", o->values, "AX AY AZ AW BX BY BZ BW",
                  "a, then b, each x y z w");
  add_degrees_flag(cmd, o->degrees, "The angle");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_angle(*o, out); });
}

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

// --- between -----------------------------------------------------------------

struct BetweenOptions {
  Words from, to;
  bool degrees = false;
  bool json = false;
};

void run_between(const BetweenOptions& o, std::ostream& out) {
  const Vec3 from = parse_direction(o.from, "--from");
  const Vec3 to = parse_direction(o.to, "--to");
  const Quat q = option_value_or_throw(math::rotation_between(from, to));
  const AxisAngle a = math::to_axis_angle(q);
  const AngleUnit unit = unit_of(o.degrees);
  if (o.json) {
    Json doc;
    doc["quaternion"] = json_quat(q);
    doc["axis_angle"] = json_axis_angle(a, unit);
    print_json(out, doc);
  } else {
    out << quat_line(q) << axis_angle_line(a, unit);
  }
}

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
  add_degrees_flag(cmd, o->degrees, "The axis-angle output");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_between(*o, out); });
}

// --- look-at -----------------------------------------------------------------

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

// --- towards -----------------------------------------------------------------

struct TowardsOptions {
  Words from, to;
  std::string max_angle, steps;
  bool degrees = false;
  bool json = false;
  CLI::Option* steps_opt = nullptr;
};

void run_towards(const TowardsOptions& o, std::ostream& out) {
  const Quat start = parse_unit_quat(o.from, "--from");
  const Quat target = parse_unit_quat(o.to, "--to");
  const AngleUnit unit = unit_of(o.degrees);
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

void add_towards(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<TowardsOptions>();
  CLI::App* cmd = math->add_subcommand(
      "towards", "Turn toward a target, at most --max-angle per step");
  add_notes(cmd,
            "Prints step 0 (the start) and each step until arrival, or until "
            "--steps N:\nthe orientation and the angle still to turn. Each "
            "step turns at most --max-angle\n(the true 3D angle) along the "
            "shorter arc; arrival is exact, at step\nceil(angle / "
            "max-angle). --max-angle 0 never moves.");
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
  add_degrees_flag(cmd, o->degrees, "--max-angle and the remaining angles");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_towards(*o, out); });
}

// --- rotate ------------------------------------------------------------------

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

}  // namespace

CLI::App* add_math_commands(CLI::App& app, std::ostream& out) {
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
