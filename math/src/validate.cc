#include "rotsync/math/validate.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include "rotsync/math/quaternion.h"

namespace rotsync::math {
namespace {

Error error(std::string_view field, std::string message) {
  return Error{std::string(field), std::move(message)};
}

std::string format_vec(const Vec3& v) {
  return "(" + format_number(v.x) + ", " + format_number(v.y) + ", " +
         format_number(v.z) + ")";
}

std::string format_quat(const Quat& q) {
  return "(x=" + format_number(q.x) + ", y=" + format_number(q.y) +
         ", z=" + format_number(q.z) + ", w=" + format_number(q.w) + ")";
}

bool finite(const Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

std::string format_number(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) return std::to_string(value);
  std::string s(buf, end);
  return s == "-0" ? "0" : s;
}

Result<double> check_finite(double value, std::string_view field) {
  if (!std::isfinite(value)) {
    return error(field, "must be a finite number, got " + format_number(value));
  }
  return value;
}

Result<double> check_non_negative(double value, std::string_view field) {
  if (!std::isfinite(value) || value < 0) {
    return error(field, "must be a finite number >= 0, got " +
                            format_number(value));
  }
  return value;
}

Result<Vec3> check_finite(const Vec3& v, std::string_view field) {
  if (!finite(v)) {
    return error(field, "must have finite components, got " + format_vec(v));
  }
  return v;
}

Result<Vec3> check_direction(const Vec3& v, std::string_view field) {
  if (!finite(v)) {
    return error(field, "must have finite components, got " + format_vec(v));
  }
  // Scale first so that very large or very small (but representable) vectors
  // keep their direction: length() of (1e200, 0, 0) would overflow.
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(m >= kMinVectorLength)) {
    return error(field, "must not be a zero vector, got " + format_vec(v) +
                            " (every |component| below " +
                            format_number(kMinVectorLength) + ")");
  }
  const Vec3 s = v / m;
  return s / std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
}

Result<Quat> check_unit_quat(const Quat& q, std::string_view field,
                             double tolerance) {
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) ||
      !std::isfinite(q.w)) {
    return error(field,
                 "quaternion must have finite components, got " + format_quat(q));
  }
  const double n = norm(q);
  if (n == 0) {
    return error(field, "quaternion must not be zero, got " + format_quat(q));
  }
  if (std::abs(n - 1.0) > tolerance) {
    return error(field, "quaternion must be unit length (norm within 1 +- " +
                            format_number(tolerance) + "), got norm " +
                            format_number(n) + " for " + format_quat(q));
  }
  return canonical(q / n);
}

double norm(const Quat& q) noexcept {
  // The plain sum of squares where it cannot overflow or underflow, so that
  // a unit quaternion keeps its exact bits; scaled by the largest component
  // only near the ends of the double range.
  const double n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
  if (n2 > 1e-290 && n2 < 1e290) return std::sqrt(n2);
  const double m = std::max({std::abs(q.x), std::abs(q.y), std::abs(q.z),
                             std::abs(q.w)});
  if (m == 0) return 0;
  const Quat s = q / m;
  return m * std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z + s.w * s.w);
}

Quat canonical(const Quat& q) noexcept {
  bool negate;
  if (q.w != 0) {
    negate = q.w < 0;
  } else if (q.x != 0) {
    negate = q.x < 0;
  } else if (q.y != 0) {
    negate = q.y < 0;
  } else {
    negate = q.z < 0;
  }
  return negate ? -q : q;
}

}  // namespace rotsync::math
