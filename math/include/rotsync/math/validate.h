// Checks for every API boundary (RPC handlers, the CLI, the client library).
//
// Each check takes the value and the name of the field it came from, and
// returns either the value made ready for the math (normalised, canonical) or
// an Error whose message names the field and the offending value. None of
// them ever returns NaN or a zero quaternion.
#pragma once

#include <string_view>

#include "rotsync/math/result.h"
#include "rotsync/math/types.h"

namespace rotsync::math {

// A quaternion whose norm is within 1 +- kUnitNormTolerance is taken as a unit
// quaternion with rounding error and normalised; one further away is rejected
// as not a rotation. The tolerance admits quaternions written with one or two
// decimals, such as the tutorial's [0.7, 0, 0, 0.7] (norm 0.98995), and
// rejects the usual mistakes: a vector or Euler angles in a quaternion field,
// a zero quaternion, an unnormalised product of many quaternions.
inline constexpr double kUnitNormTolerance = 0.05;

// A vector whose largest |component| is below this (in its own units) is
// zero for the purpose of taking a direction.
inline constexpr double kMinVectorLength = 1e-12;

// Finite: not NaN, not +-Inf.
Result<double> check_finite(double value, std::string_view field);

// Finite and >= 0 (a speed, a rate, a tolerance).
Result<double> check_non_negative(double value, std::string_view field);

// Every component finite.
Result<Vec3> check_finite(const Vec3& v, std::string_view field);

// Finite and not zero (largest |component| >= kMinVectorLength); returned
// unit length.
Result<Vec3> check_direction(const Vec3& v, std::string_view field);

// Finite, norm within 1 +- tolerance; returned normalised and canonical.
Result<Quat> check_unit_quat(const Quat& q, std::string_view field,
                             double tolerance = kUnitNormTolerance);

// |q|, computed without overflow or underflow for any finite q (the largest
// component is factored out first).
double norm(const Quat& q) noexcept;

// The representative of q's orientation with w > 0, or with w == 0 and the
// first non-zero of x, y, z positive. Unit length is preserved exactly
// (negation is exact). Precondition: q is not zero.
Quat canonical(const Quat& q) noexcept;

// Formats a number the way messages and the human CLI output show it
// (shortest form that reads back to the same double, as "%.17g" trimmed).
std::string format_number(double value);

}  // namespace rotsync::math
