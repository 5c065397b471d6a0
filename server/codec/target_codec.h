// Targets between rotsync.v1 and the simulation core.
//
// A v1::Target is parsed in two steps so that the room's lock is held only
// for what needs the room:
//   1. parse_target(): every check that needs no state (numbers finite,
//      quaternions unit, axes and directions non-zero, known sequences,
//      units and frames), outside any lock. The result is either a
//      ready core command kind or, for a look-at-point target, a request
//      that still needs the object's position.
//   2. resolve_target(): with the object's position (read under the room's
//      lock; positions never change after creation), the command kind.
//
// Forms (rotsync.proto, message Target):
//   quaternion, euler, axis_angle, look_at_direction -> AbsoluteTarget, or
//     Snap when target.snap is set;
//   relative -> RelativeTarget (snap carried in it);
//   look_at_point -> resolved with the position, then as look_at_direction.
// Every error is INVALID_ARGUMENT naming the field path
// ("targets[3].target.euler.sequence: ..."), except a look-at-point target
// for an object without a position: FAILED_PRECONDITION.
//
// Pure functions; thread-safe.
#pragma once

#include <optional>
#include <string_view>
#include <variant>

#include <absl/status/statusor.h>

#include "rotsync/math/euler.h"
#include "rotsync/math/look_at.h"
#include "rotsync/math/types.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/codec/field_path.h"
#include "server/core/target.h"

namespace rotsync::codec {

// A look-at-point target waiting for the object's position.
struct LookAtPointRequest {
  math::Vec3 point;  // finite
  math::Vec3 up;     // unit
  math::Forward forward;
  bool snap;
};

struct ParsedTarget {
  // Ready, or waiting for a position.
  std::variant<core::CommandKind, LookAtPointRequest> kind;
  // What SetTargetResponse.resolved reports: the absolute target, or for a
  // relative target the rotation. Unset for a look-at-point before
  // resolve_target().
  std::optional<math::Quat> resolved;

  bool needs_position() const noexcept {
    return std::holds_alternative<LookAtPointRequest>(kind);
  }
};

// `field` names the Target message itself ("target", "targets[3].target").
// An unset oneof is INVALID_ARGUMENT ("target: must set one of quaternion,
// euler, axis_angle, relative, look_at_direction, look_at_point").
absl::StatusOr<ParsedTarget> parse_target(const v1::Target& target,
                                          const FieldPath& field);

// The command kind of a parsed target. For a look-at-point target:
// FAILED_PRECONDITION when `position` is unset ("...look_at_point: object
// 'turret' has no position; give one at CreateObject"), INVALID_ARGUMENT
// when the point equals the position. Sets parsed.resolved.
absl::StatusOr<core::CommandKind> resolve_target(
    ParsedTarget& parsed, const std::optional<math::Vec3>& position,
    std::string_view object_id, const FieldPath& field);

// A quaternion, Euler angles or an axis-angle (the forms a relative
// rotation may take too) as a unit quaternion. `field` names the message.
absl::StatusOr<math::Quat> parse_euler(const v1::EulerAngles& euler,
                                       const FieldPath& field);
absl::StatusOr<math::Quat> parse_axis_angle(const v1::AxisAngle& axis_angle,
                                            const FieldPath& field);

// An Euler sequence name ("YXZ", "xyz"), as EulerAngles.sequence and
// SubscribeRequest.euler_sequence carry it. INVALID_ARGUMENT naming `field`
// and quoting the value (escaped, and cut short when long).
absl::StatusOr<math::EulerSequence> parse_euler_sequence(std::string_view name,
                                                         const FieldPath& field);

// A maximum angular speed: finite and >= 0, radians per second.
absl::StatusOr<double> parse_speed(double rad_per_s, const FieldPath& field);

}  // namespace rotsync::codec
