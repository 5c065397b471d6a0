// Orientations from directions: the rotation between two vectors, and an
// orientation that looks along a direction with a desired up.
#pragma once

#include "rotsync/math/result.h"
#include "rotsync/math/types.h"

namespace rotsync::math {

// The shortest-arc rotation taking the direction of `from` to the direction
// of `to` (lengths do not matter). Exact for every angle in [0, pi]: the
// angle comes from atan2(|from x to|, from . to) and the axis is kept exactly
// perpendicular to `from`, so nearly opposite vectors keep their small
// residual angle instead of snapping to a guessed half-turn. For exactly
// opposite vectors the axis is perpendicular_axis(from).
// Error: a zero or non-finite vector.
Result<Quat> rotation_between(const Vec3& from, const Vec3& to);

// A unit vector perpendicular to v, chosen deterministically: v crossed with
// the world axis least aligned with it. Precondition: v is not zero.
Vec3 perpendicular_axis(const Vec3& v) noexcept;

// Which local axis of the object is its forward direction.
enum class Forward {
  kPlusZ,   // the tutorial's and most game models' convention (default)
  kMinusZ,  // the OpenGL camera convention, as GLM's quatLookAtRH
};

// Below this angle (radians) between direction and up, up gives no usable
// roll and look_at falls back as documented below.
inline constexpr double kLookAtParallelTolerance = 1e-9;

// The orientation whose forward axis (+Z, or -Z) points along `direction`,
// and whose +Y axis is as close to `up` as it can be (up projected onto the
// plane perpendicular to direction). Right-handed: +X = +Y cross +Z. Exact
// for every direction, including behind and above or below.
//
// Fallback: when direction is parallel to up (within kLookAtParallelTolerance)
// there is no roll to take from up; the result is then the shortest-arc
// rotation from the forward axis to direction (rotation_between), the
// orientation closest to the identity that looks along direction.
// Error: zero or non-finite direction, zero or non-finite up.
Result<Quat> look_at(const Vec3& direction, const Vec3& up = Vec3(0, 1, 0),
                     Forward forward = Forward::kPlusZ);

// look_at(to - from, up): the orientation of an object at `from` looking at
// the point `to`. Error: from == to (no direction), non-finite points.
Result<Quat> look_at_point(const Vec3& from, const Vec3& to,
                           const Vec3& up = Vec3(0, 1, 0),
                           Forward forward = Forward::kPlusZ);

}  // namespace rotsync::math
