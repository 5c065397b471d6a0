// `rotsync math convert` (quaternion, Euler angles, axis-angle, matrix) and
// `rotsync math explain` (a quaternion in words).
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/math_common.h"
#include "cli/math_subcommands.h"
#include "cli/output.h"
#include "cli/run.h"
#include "rotsync/math/euler.h"
#include "rotsync/math/explain.h"
#include "rotsync/math/matrix.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli::math_internal {

using math::AngleUnit;
using math::AxisAngle;
using math::Quat;
using math::Vec3;

// --- convert -----------------------------------------------------------------

namespace {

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
  UnitFlags units;
  bool json = false;
  CLI::Option* quat_opt = nullptr;
  CLI::Option* euler_opt = nullptr;
  CLI::Option* axis_angle_opt = nullptr;
  CLI::Option* matrix_opt = nullptr;
};

// The input option given; exactly one must be.
const CLI::Option* convert_input_option(const ConvertOptions& o) {
  std::string given;
  int count = 0;
  const CLI::Option* input = nullptr;
  for (const CLI::Option* opt :
       {o.quat_opt, o.euler_opt, o.axis_angle_opt, o.matrix_opt}) {
    if (opt->count() == 0) continue;
    given += (count++ == 0 ? "" : " and ") + opt->get_name();
    input = opt;
  }
  if (count != 1) {
    throw UsageError("",
                     "give exactly one input: --quat, --euler, "
                     "--axis-angle or --matrix" +
                         (count == 0 ? std::string() : " (got " + given + ")"));
  }
  return input;
}

Quat convert_input(const ConvertOptions& o, AngleUnit unit) {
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
  const Target target = parse_target(o.to);
  const CLI::Option* input = convert_input_option(o);
  // Angles read need their unit; angles only printed default to radians.
  const bool reads_angles = input == o.euler_opt || input == o.axis_angle_opt;
  const AngleUnit unit =
      reads_angles ? required_unit(o.units, input->get_name()) : output_unit(o.units);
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

}  // namespace

void add_convert(CLI::App* math, std::ostream& out) {
  auto o = std::make_shared<ConvertOptions>();
  CLI::App* cmd = math->add_subcommand(
      "convert", "Convert: quaternion, Euler angles, axis-angle, matrix");
  add_notes(cmd,
            "Give exactly one input form. --euler and --axis-angle need their "
            "unit,\n--degrees or --radians, which the output angles share. "
            "Euler angles are in\nthe order of SEQ: --euler YXZ 90 45 0 "
            "--degrees is Ry(90) * Rx(45) * Rz(0).\nAt gimbal lock (middle "
            "angle at its limit) the first angle holds the whole\nturn about "
            "the coinciding axes, the third is 0.\n"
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
  cli::add_unit_flags(cmd, o->units,
                      "Input and output angles in degrees",
                      "Input and output angles in radians (the output's "
                      "default)");
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_convert(*o, out); });
}

// --- explain -----------------------------------------------------------------

namespace {

struct ExplainOptions {
  Words values;
  UnitFlags units;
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

  const AngleUnit unit = output_unit(o.units);  // refuses both flags
  const math::Explanation e = math::explain(q);
  if (!o.json) {
    out << e.text << "\n";
    return;
  }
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

}  // namespace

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
  add_unit_flags(cmd, o->units, "JSON angles", false);
  add_json_flag(cmd, o->json);
  cmd->callback([o, &out] { run_explain(*o, out); });
}

}  // namespace rotsync::cli::math_internal
