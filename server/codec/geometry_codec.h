// Quaternions, vectors, angle units and forward axes between rotsync.v1
// messages and rotsync::math, checked as the API promises (see the Errors
// paragraph of rotsync.proto). Every error is INVALID_ARGUMENT with a message
// naming the field path and the value.
//
// Pure functions; thread-safe.
#pragma once

#include <absl/status/statusor.h>
#include <glm/ext/quaternion_float.hpp>

#include "rotsync/math/look_at.h"
#include "rotsync/math/types.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/codec/field_path.h"

namespace rotsync::codec {

// A unit quaternion: finite, norm within 1 +- math::kUnitNormTolerance,
// returned normalised and canonical (w >= 0). Messages quote the float
// components in their shortest form ("x=0.7", not "x=0.699999988"):
//   "target.quaternion: quaternion must be unit length (norm within 1 +-
//    0.05), got norm 5.477225575051661 for (x=1, y=2, z=3, w=4)"
absl::StatusOr<math::Quat> parse_quaternion(const v1::Quaternion& q,
                                            const FieldPath& field);

// Every component finite (a position, a point).
absl::StatusOr<math::Vec3> parse_point(const v1::Vector3& v,
                                       const FieldPath& field);

// Finite and not zero; returned unit length (an axis, a direction, up).
absl::StatusOr<math::Vec3> parse_direction(const v1::Vector3& v,
                                           const FieldPath& field);

// Finite (an angle).
absl::StatusOr<double> parse_finite(double value, const FieldPath& field);

// RADIANS or DEGREES. UNSPECIFIED and numbers this server does not know
// (proto3 enums are open) are rejected: there is no default unit.
absl::StatusOr<math::AngleUnit> parse_angle_unit(int unit,
                                                 const FieldPath& field);

// UNSPECIFIED and PLUS_Z are +Z, MINUS_Z is -Z; unknown numbers rejected.
absl::StatusOr<math::Forward> parse_forward_axis(int forward,
                                                 const FieldPath& field);

// To the wire, which carries single precision (rounded to nearest).
void to_proto(const math::Quat& q, v1::Quaternion* out);
void to_proto(const glm::quat& q, v1::Quaternion* out);
void to_proto(const math::Vec3& v, v1::Vector3* out);

// Unchecked: components as they are.
math::Vec3 from_proto(const v1::Vector3& v) noexcept;

}  // namespace rotsync::codec
