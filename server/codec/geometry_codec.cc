#include "server/codec/geometry_codec.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <string>

#include "rotsync/math/validate.h"

namespace rotsync::codec {
namespace {

absl::Status to_status(const math::Error& e, const FieldPath& field) {
  return invalid_argument(field, e.message);
}

// The double nearest to the float's shortest decimal form: the value the
// client most likely wrote, for messages only.
double as_written(float f) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, f);
  double d = static_cast<double>(f);
  if (ec == std::errc() && std::isfinite(f)) std::from_chars(buf, end, d);
  return d;
}

std::string enum_value(const std::string& name, int number) {
  return name.empty() ? std::to_string(number)
                      : name + " (" + std::to_string(number) + ")";
}

}  // namespace

absl::StatusOr<math::Quat> parse_quaternion(const v1::Quaternion& q,
                                            const FieldPath& field) {
  const math::Quat exact =
      math::quat_xyzw(static_cast<double>(q.x()), static_cast<double>(q.y()),
                      static_cast<double>(q.z()), static_cast<double>(q.w()));
  auto r = math::check_unit_quat(exact, "");
  if (r.ok()) {
    // A quaternion that is unit to single precision (one the server sent,
    // read back and sent again) keeps its bits: dividing by a norm of 1 +-
    // an ulp and rounding to float again moves the last bit of some 1% of
    // them, and a snap to the current orientation would then be a change.
    if (std::abs(math::norm(exact) - 1.0) <=
        2.0 * static_cast<double>(std::numeric_limits<float>::epsilon())) {
      return math::canonical(exact);
    }
    return *r;
  }
  // Checked again as written only to word the message; the verdict is the
  // exact value's (the two differ only within float rounding of the limit).
  auto written = math::check_unit_quat(
      math::quat_xyzw(as_written(q.x()), as_written(q.y()), as_written(q.z()),
                      as_written(q.w())),
      "");
  return to_status(written.ok() ? r.error() : written.error(), field);
}

absl::StatusOr<math::Vec3> parse_point(const v1::Vector3& v,
                                       const FieldPath& field) {
  auto r = math::check_finite(from_proto(v), "");
  if (!r.ok()) return to_status(r.error(), field);
  return *r;
}

absl::StatusOr<math::Vec3> parse_direction(const v1::Vector3& v,
                                           const FieldPath& field) {
  auto r = math::check_direction(from_proto(v), "");
  if (!r.ok()) return to_status(r.error(), field);
  return *r;
}

absl::StatusOr<double> parse_finite(double value, const FieldPath& field) {
  auto r = math::check_finite(value, "");
  if (!r.ok()) return to_status(r.error(), field);
  return *r;
}

absl::StatusOr<math::AngleUnit> parse_angle_unit(int unit,
                                                 const FieldPath& field) {
  switch (unit) {
    case v1::ANGLE_UNIT_RADIANS: return math::AngleUnit::kRadians;
    case v1::ANGLE_UNIT_DEGREES: return math::AngleUnit::kDegrees;
    default: break;
  }
  const std::string name =
      v1::AngleUnit_IsValid(unit)
          ? v1::AngleUnit_Name(static_cast<v1::AngleUnit>(unit))
          : std::string();
  return invalid_argument(
      field, "must be ANGLE_UNIT_RADIANS or ANGLE_UNIT_DEGREES (there is no "
             "default unit), got " + enum_value(name, unit));
}

absl::StatusOr<math::Forward> parse_forward_axis(int forward,
                                                 const FieldPath& field) {
  switch (forward) {
    case v1::FORWARD_AXIS_UNSPECIFIED:
    case v1::FORWARD_AXIS_PLUS_Z: return math::Forward::kPlusZ;
    case v1::FORWARD_AXIS_MINUS_Z: return math::Forward::kMinusZ;
    default: break;
  }
  return invalid_argument(
      field, "must be FORWARD_AXIS_UNSPECIFIED, FORWARD_AXIS_PLUS_Z or "
             "FORWARD_AXIS_MINUS_Z, got " + std::to_string(forward));
}

void to_proto(const math::Quat& q, v1::Quaternion* out) {
  out->set_x(static_cast<float>(q.x));
  out->set_y(static_cast<float>(q.y));
  out->set_z(static_cast<float>(q.z));
  out->set_w(static_cast<float>(q.w));
}

void to_proto(const glm::quat& q, v1::Quaternion* out) {
  out->set_x(q.x);
  out->set_y(q.y);
  out->set_z(q.z);
  out->set_w(q.w);
}

void to_proto(const math::Vec3& v, v1::Vector3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

math::Vec3 from_proto(const v1::Vector3& v) noexcept {
  return math::Vec3(v.x(), v.y(), v.z());
}

}  // namespace rotsync::codec
