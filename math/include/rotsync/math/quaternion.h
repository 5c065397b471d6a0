// Building, reading and combining unit quaternions. Conventions: types.h.
//
// Preconditions: quaternion arguments are unit length (use check_unit_quat at
// the boundary). Functions that take input a caller may get wrong without
// noticing (a zero axis) return Result.
#pragma once

#include "rotsync/math/result.h"
#include "rotsync/math/types.h"

namespace rotsync::math {

struct AxisAngle {
  Vec3 axis;         // unit length
  double angle_rad;  // in [0, pi]
};

// Rotation of angle_rad about axis (normalised here). Any finite angle; the
// result is canonical (w >= 0). Error: zero or non-finite axis, non-finite
// angle.
Result<Quat> from_axis_angle(const Vec3& axis, double angle_rad);

// Axis and angle of q, angle in [0, pi] (the axis flips rather than the angle
// exceeding pi). For the identity the axis is +X and the angle 0. Exact for
// tiny angles (uses atan2 of the vector part's norm, not acos of w).
AxisAngle to_axis_angle(const Quat& q) noexcept;

// second * first: apply `first`, then `second`. Renormalised so that long
// chains do not drift off unit length.
Quat compose(const Quat& first, const Quat& second) noexcept;

// The rotation that undoes q (its conjugate).
Quat inverse(const Quat& q) noexcept;

// q applied to a point about the origin.
Vec3 rotate(const Quat& q, const Vec3& point) noexcept;

// q applied to a point about a pivot: pivot + q * (point - pivot).
Vec3 rotate_about(const Quat& q, const Vec3& point, const Vec3& pivot) noexcept;

// The 3D angle of the rotation taking a to b, in [0, pi]: 2 atan2(|v|, |w|) of
// conj(a) * b. Sign-invariant (angle_between(a, -a) == 0) and exact for tiny
// angles, where 2 acos(|dot|) loses all precision.
double angle_between(const Quat& a, const Quat& b) noexcept;

// True when angle_between(a, b) <= tolerance_rad.
bool similar(const Quat& a, const Quat& b, double tolerance_rad) noexcept;

// Spherical linear interpolation along the shorter arc: t = 0 gives a, t = 1
// gives b or -b (whichever lies on a's side), constant angular speed in
// between; t outside [0, 1] extrapolates along the same great circle. Never
// returns a zero quaternion, also for b == -a; exact as a and b get close.
Quat slerp(const Quat& a, const Quat& b, double t) noexcept;

// q / |q|. Precondition: q is finite and not zero.
Quat normalized(const Quat& q) noexcept;

}  // namespace rotsync::math
