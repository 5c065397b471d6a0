#include "rotsync/math/quaternion.h"

#include <cmath>

#include "rotsync/math/validate.h"

namespace rotsync::math {
namespace {

Vec3 vec(const Quat& q) { return Vec3(q.x, q.y, q.z); }

double dot4(const Quat& a, const Quat& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}

double length4(const Quat& q) { return std::sqrt(dot4(q, q)); }

}  // namespace

Result<Quat> from_axis_angle(const Vec3& axis, double angle_rad) {
  auto n = check_direction(axis, "axis");
  if (!n) return n.error();
  auto angle = check_finite(angle_rad, "angle");
  if (!angle) return angle.error();
  const double s = std::sin(0.5 * angle_rad);
  return canonical(quat_xyzw(n->x * s, n->y * s, n->z * s,
                             std::cos(0.5 * angle_rad)));
}

AxisAngle to_axis_angle(const Quat& q) noexcept {
  const Quat c = canonical(q);
  const Vec3 v = vec(c);
  const double s = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
  if (s == 0) return AxisAngle{Vec3(1, 0, 0), 0.0};
  // atan2 keeps full relative precision at tiny angles, where acos(w) of a
  // w rounded to 1 would give 0.
  return AxisAngle{v / s, 2.0 * std::atan2(s, c.w)};
}

Quat compose(const Quat& first, const Quat& second) noexcept {
  return normalized(second * first);
}

Quat inverse(const Quat& q) noexcept { return quat_xyzw(-q.x, -q.y, -q.z, q.w); }

Vec3 rotate(const Quat& q, const Vec3& point) noexcept {
  // p' = p + 2w (v x p) + 2 v x (v x p), the expanded q p q* for unit q.
  const Vec3 v = vec(q);
  const Vec3 t = 2.0 * glm::cross(v, point);
  return point + q.w * t + glm::cross(v, t);
}

Vec3 rotate_about(const Quat& q, const Vec3& point, const Vec3& pivot) noexcept {
  return pivot + rotate(q, point - pivot);
}

double angle_between(const Quat& a, const Quat& b) noexcept {
  const Quat d = inverse(a) * b;
  const Vec3 v = vec(d);
  return 2.0 * std::atan2(std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z),
                          std::abs(d.w));
}

bool similar(const Quat& a, const Quat& b, double tolerance_rad) noexcept {
  return angle_between(a, b) <= tolerance_rad;
}

Quat slerp(const Quat& a, const Quat& b, double t) noexcept {
  const Quat bb = dot4(a, b) < 0 ? -b : b;
  // The arc between a and bb on the unit 3-sphere, from the chord lengths:
  // accurate at every separation, where acos(dot) is not near 0.
  const double theta = 2.0 * std::atan2(length4(bb - a), length4(bb + a));
  if (theta < 1e-9) {
    // sin((1-t)x)/sin(x) = (1-t) + O(x^2): the linear blend is exact here.
    return normalized(a + t * (bb - a));
  }
  const double s = std::sin(theta);
  return normalized((std::sin((1.0 - t) * theta) / s) * a +
                    (std::sin(t * theta) / s) * bb);
}

Quat normalized(const Quat& q) noexcept { return q / length4(q); }

}  // namespace rotsync::math
