// rotsync orientation math: the types and the conventions every function in
// rotsync::math (and every layer above it) follows. Stated once, here.
//
// Quaternions
//   * Unit quaternions represent orientations and rotations. A rotation of
//     angle a (radians) about the unit axis n is
//         (x, y, z, w) = (n.x sin(a/2), n.y sin(a/2), n.z sin(a/2), cos(a/2)).
//   * Field order in text, JSON, the CLI and the wire is x, y, z, w (scalar
//     last), the tutorial's and scipy's order. GLM's quaternion *constructor*
//     takes (w, x, y, z): never call it directly, use quat_xyzw().
//   * The product is Hamilton's. compose(first, second) = second * first:
//     apply `first`, then `second`, as with matrices.
//   * q and -q are the same orientation. Functions that return "the" value of
//     an orientation return it with w >= 0 where they say "canonical".
//
// Frames
//   * Right-handed. An orientation q maps object (local) coordinates to world
//     coordinates: world = q * local.
//   * look_at() turns the object's forward axis toward a direction: +Z
//     forward, +Y up by default (the tutorial's convention). Forward::kMinusZ
//     gives the OpenGL camera convention of GLM's quatLookAtRH.
//
// Units
//   * Angles are radians everywhere, except where a parameter is of type
//     AngleUnit and says otherwise. Angular speeds are radians per second.
//
// Euler angles
//   * A sequence is three letters of x, y, z, adjacent letters different:
//     upper case is intrinsic (rotations about the body's moving axes), lower
//     case is extrinsic (about the fixed world axes), scipy's convention.
//     "YXZ" is intrinsic Y, then X, then Z (Unity's and Godot's order):
//     q = Ry(a) * Rx(b) * Rz(c). "xyz" is extrinsic x, then y, then z:
//     q = Rz(c) * Ry(b) * Rx(a). Intrinsic ABC(a, b, c) == extrinsic
//     cba(c, b, a).
//
// Precision
//   * The scalar API is double precision. The batch stepper (turn_set.h)
//     stores float and is accurate to 1e-6 rad against this double API.
//
// Thread-safety: every free function in rotsync::math is pure and
// reentrant. Classes document their own rules.
#pragma once

#include <glm/ext/matrix_double3x3.hpp>
#include <glm/ext/matrix_double4x4.hpp>
#include <glm/ext/quaternion_double.hpp>
#include <glm/ext/vector_double3.hpp>

namespace rotsync::math {

using Quat = glm::dquat;
using Vec3 = glm::dvec3;
using Mat3 = glm::dmat3;
using Mat4 = glm::dmat4;

// Builds a quaternion from its components in rotsync's order (x, y, z, w).
// No normalisation or validation: see validate.h for boundary checks.
constexpr Quat quat_xyzw(double x, double y, double z, double w) noexcept {
  return Quat(w, x, y, z);
}

constexpr Quat identity() noexcept { return quat_xyzw(0.0, 0.0, 0.0, 1.0); }

enum class AngleUnit { kRadians, kDegrees };

constexpr double kPi = 3.14159265358979323846;

constexpr double to_radians(double angle, AngleUnit unit) noexcept {
  return unit == AngleUnit::kDegrees ? angle * (kPi / 180.0) : angle;
}
constexpr double from_radians(double angle_rad, AngleUnit unit) noexcept {
  return unit == AngleUnit::kDegrees ? angle_rad * (180.0 / kPi) : angle_rad;
}

}  // namespace rotsync::math
