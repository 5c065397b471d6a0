#include "server/codec/target_codec.h"

#include <absl/strings/escaping.h>

#include <cmath>
#include <limits>
#include <string>
#include <string_view>

#include "rotsync/math/euler.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"
#include "server/codec/geometry_codec.h"

namespace rotsync::codec {
namespace {

constexpr math::Vec3 kDefaultUp(0, 1, 0);

std::string format_vec(const math::Vec3& v) {
  return "(" + math::format_number(v.x) + ", " + math::format_number(v.y) +
         ", " + math::format_number(v.z) + ")";
}

// Ids reach here already checked (UTF-8, no control characters), so only the
// quote and the backslash need escaping for the message to read back.
std::string quoted_id(std::string_view id) {
  return "'" +
         absl::Utf8SafeCHexEscape(absl::string_view(id.data(), id.size())) +
         "'";
}

// The quaternion of a rotation given as a quaternion, Euler angles or an
// axis-angle: the three forms Target and RelativeRotation share. The caller
// has checked that one of the three is set.
template <typename Message>
absl::StatusOr<math::Quat> parse_rotation(const Message& m,
                                          const FieldPath& field) {
  if (m.has_quaternion())
    return parse_quaternion(m.quaternion(), field.child("quaternion"));
  if (m.has_euler()) return parse_euler(m.euler(), field.child("euler"));
  return parse_axis_angle(m.axis_angle(), field.child("axis_angle"));
}

absl::StatusOr<core::RelativeFrame> parse_relative_frame(
    int frame, const FieldPath& field) {
  switch (frame) {
    case v1::RELATIVE_FRAME_WORLD:
      return core::RelativeFrame::kWorld;
    case v1::RELATIVE_FRAME_LOCAL:
      return core::RelativeFrame::kLocal;
    default:
      break;
  }
  std::string got = std::to_string(frame);
  if (v1::RelativeFrame_IsValid(frame)) {
    got = v1::RelativeFrame_Name(static_cast<v1::RelativeFrame>(frame)) + " (" +
          got + ")";
  }
  return invalid_argument(
      field,
      "must be RELATIVE_FRAME_WORLD or RELATIVE_FRAME_LOCAL (there is "
      "no default frame), got " +
          got);
}

// Up and forward, as LookAtDirection and LookAtPoint both carry them.
template <typename Message>
absl::Status parse_up_forward(const Message& m, const FieldPath& field,
                              math::Vec3& up, math::Forward& forward) {
  up = kDefaultUp;
  if (m.has_up()) {
    auto u = parse_direction(m.up(), field.child("up"));
    if (!u.ok()) return u.status();
    up = *u;
  }
  auto f = parse_forward_axis(m.forward(), field.child("forward"));
  if (!f.ok()) return f.status();
  forward = *f;
  return absl::OkStatus();
}

// A math error of look_at, named after the request field it came from.
absl::Status look_at_error(const math::Error& e, const FieldPath& field) {
  if (e.field == "direction")
    return invalid_argument(field.child("direction"), e.message);
  if (e.field == "up") return invalid_argument(field.child("up"), e.message);
  return invalid_argument(field, e.to_string());
}

// A value a client sent, for a message: escaped, and cut short when long
// (a client may send megabytes, and a status message travels as a header).
std::string quoted_value(std::string_view value) {
  constexpr std::size_t kMaxQuoted = 32;
  const bool cut = value.size() > kMaxQuoted;
  const std::string_view shown = cut ? value.substr(0, kMaxQuoted) : value;
  std::string out =
      "'" + absl::CHexEscape(absl::string_view(shown.data(), shown.size())) +
      "'";
  if (cut) out += "... (" + std::to_string(value.size()) + " bytes)";
  return out;
}

ParsedTarget absolute(const math::Quat& q, bool snap) {
  ParsedTarget out;
  out.kind = snap ? core::CommandKind(core::Snap{q})
                  : core::CommandKind(core::AbsoluteTarget{q});
  out.resolved = q;
  return out;
}

}  // namespace

absl::StatusOr<math::EulerSequence> parse_euler_sequence(
    std::string_view name, const FieldPath& field) {
  auto sequence = math::EulerSequence::parse(name);
  if (sequence.ok()) return *sequence;
  // The math library quotes the name as it is; requote it safely and keep
  // the explanation.
  std::string message = sequence.error().message;
  const std::string raw = "'" + std::string(name) + "'";
  if (message.starts_with(raw)) {
    message = quoted_value(name) + message.substr(raw.size());
  }
  return invalid_argument(field, message);
}

absl::StatusOr<math::Quat> parse_euler(const v1::EulerAngles& euler,
                                       const FieldPath& field) {
  auto sequence =
      parse_euler_sequence(euler.sequence(), field.child("sequence"));
  if (!sequence.ok()) return sequence.status();
  auto unit = parse_angle_unit(euler.unit(), field.child("unit"));
  if (!unit.ok()) return unit.status();
  auto first = parse_finite(euler.first(), field.child("first"));
  if (!first.ok()) return first.status();
  auto second = parse_finite(euler.second(), field.child("second"));
  if (!second.ok()) return second.status();
  auto third = parse_finite(euler.third(), field.child("third"));
  if (!third.ok()) return third.status();
  auto q =
      math::from_euler(*sequence, math::Vec3(*first, *second, *third), *unit);
  if (!q.ok()) return invalid_argument(field, q.error().message);
  return *q;
}

absl::StatusOr<math::Quat> parse_axis_angle(const v1::AxisAngle& axis_angle,
                                            const FieldPath& field) {
  auto axis = parse_direction(axis_angle.axis(), field.child("axis"));
  if (!axis.ok()) return axis.status();
  auto angle = parse_finite(axis_angle.angle(), field.child("angle"));
  if (!angle.ok()) return angle.status();
  auto unit = parse_angle_unit(axis_angle.unit(), field.child("unit"));
  if (!unit.ok()) return unit.status();
  const double angle_rad = math::to_radians(*angle, *unit);
  // Finite degrees stay finite in radians (the factor is < 1), but say so
  // rather than rely on it.
  if (!std::isfinite(angle_rad)) {
    return invalid_argument(
        field.child("angle"),
        "must be a finite number, got " + math::format_number(*angle));
  }
  auto q = math::from_axis_angle(*axis, angle_rad);
  if (!q.ok())
    return invalid_argument(field.child(q.error().field), q.error().message);
  return *q;
}

absl::StatusOr<double> parse_speed(double rad_per_s, const FieldPath& field) {
  if (!std::isfinite(rad_per_s) || rad_per_s < 0) {
    return invalid_argument(field, "must be finite and >= 0, got " +
                                       math::format_number(rad_per_s));
  }
  constexpr double kLargest = std::numeric_limits<float>::max();
  if (rad_per_s > kLargest) {
    return invalid_argument(field, "must be at most " + math::format_number(kLargest) +
                                       " (speeds are kept in single precision), got " +
                                       math::format_number(rad_per_s));
  }
  // -0 passes the check; the core and the wire should see a plain 0.
  return rad_per_s + 0.0;
}

absl::StatusOr<ParsedTarget> parse_target(const v1::Target& target,
                                          const FieldPath& field) {
  const bool snap = target.snap();
  switch (target.kind_case()) {
    case v1::Target::kQuaternion:
    case v1::Target::kEuler:
    case v1::Target::kAxisAngle: {
      auto q = parse_rotation(target, field);
      if (!q.ok()) return q.status();
      return absolute(*q, snap);
    }
    case v1::Target::kRelative: {
      const FieldPath path = field.child("relative");
      const v1::RelativeRotation& r = target.relative();
      if (r.rotation_case() == v1::RelativeRotation::ROTATION_NOT_SET) {
        return invalid_argument(
            path, "must set one of quaternion, euler, axis_angle");
      }
      auto q = parse_rotation(r, path);
      if (!q.ok()) return q.status();
      auto frame = parse_relative_frame(r.frame(), path.child("frame"));
      if (!frame.ok()) return frame.status();
      ParsedTarget out;
      out.kind = core::CommandKind(core::RelativeTarget{*q, *frame, snap});
      out.resolved = *q;
      return out;
    }
    case v1::Target::kLookAtDirection: {
      const FieldPath path = field.child("look_at_direction");
      const v1::LookAtDirection& l = target.look_at_direction();
      auto direction = parse_direction(l.direction(), path.child("direction"));
      if (!direction.ok()) return direction.status();
      math::Vec3 up;
      math::Forward forward;
      if (absl::Status s = parse_up_forward(l, path, up, forward); !s.ok())
        return s;
      auto q = math::look_at(*direction, up, forward);
      if (!q.ok()) return look_at_error(q.error(), path);
      return absolute(*q, snap);
    }
    case v1::Target::kLookAtPoint: {
      const FieldPath path = field.child("look_at_point");
      const v1::LookAtPoint& l = target.look_at_point();
      auto point = parse_point(l.point(), path.child("point"));
      if (!point.ok()) return point.status();
      math::Vec3 up;
      math::Forward forward;
      if (absl::Status s = parse_up_forward(l, path, up, forward); !s.ok())
        return s;
      ParsedTarget out;
      out.kind = LookAtPointRequest{*point, up, forward, snap};
      return out;
    }
    case v1::Target::KIND_NOT_SET:
      break;
  }
  return invalid_argument(field,
                          "must set one of quaternion, euler, axis_angle, "
                          "relative, look_at_direction, look_at_point");
}

absl::StatusOr<core::CommandKind> resolve_target(
    ParsedTarget& parsed, const std::optional<math::Vec3>& position,
    std::string_view object_id, const FieldPath& field) {
  const auto* request = std::get_if<LookAtPointRequest>(&parsed.kind);
  if (request == nullptr) return std::get<core::CommandKind>(parsed.kind);

  const FieldPath path = field.child("look_at_point");
  if (!position.has_value()) {
    return field_error(absl::StatusCode::kFailedPrecondition, path,
                       "object " + quoted_id(object_id) +
                           " has no position; give one at CreateObject");
  }
  const FieldPath point = path.child("point");
  if (*position == request->point) {
    return invalid_argument(point, "must differ from the position of object " +
                                       quoted_id(object_id) + ", " +
                                       format_vec(*position) +
                                       ": there is no direction to look along");
  }
  auto q = math::look_at_point(*position, request->point, request->up,
                               request->forward);
  if (!q.ok()) {
    if (q.error().field == "to") {
      return invalid_argument(
          point, "is too close to the position of object " +
                     quoted_id(object_id) + ", " + format_vec(*position) +
                     ", to give a direction (point - position has every "
                     "|component| below " +
                     math::format_number(math::kMinVectorLength) + ")");
    }
    return look_at_error(q.error(), path);
  }
  parsed.resolved = *q;
  if (request->snap) return core::CommandKind(core::Snap{*q});
  return core::CommandKind(core::AbsoluteTarget{*q});
}

}  // namespace rotsync::codec
