#include "rotsync/math/look_at.h"

#include <cmath>

#include "rotsync/math/matrix.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"

namespace rotsync::math {
namespace {

double norm(const Vec3& v) { return std::sqrt(glm::dot(v, v)); }

}  // namespace

Vec3 perpendicular_axis(const Vec3& v) noexcept {
  const Vec3 a(std::abs(v.x), std::abs(v.y), std::abs(v.z));
  Vec3 e(0, 0, 1);
  if (a.x <= a.y && a.x <= a.z) {
    e = Vec3(1, 0, 0);
  } else if (a.y <= a.z) {
    e = Vec3(0, 1, 0);
  }
  const Vec3 p = glm::cross(v, e);
  return p / norm(p);
}

Result<Quat> rotation_between(const Vec3& from, const Vec3& to) {
  auto u = check_direction(from, "from");
  if (!u) return u.error();
  auto v = check_direction(to, "to");
  if (!v) return v.error();
  const Vec3 cross = glm::cross(*u, *v);
  const double s = norm(cross);
  const double c = glm::dot(*u, *v);
  const double angle = std::atan2(s, c);
  Vec3 axis;
  if (s > 0) {
    // For nearly opposite vectors the cross product is tiny and its rounding
    // is no longer perpendicular to `from`; a component along `from` would
    // turn `from` off course by up to twice that component. Projecting it out
    // keeps the result exact: rotating `from` by ~pi about any axis
    // perpendicular to it lands near -from, and the axis direction only moves
    // the small residual.
    axis = cross / s;
    axis -= glm::dot(axis, *u) * *u;
    const double n = norm(axis);
    axis = n > 0 ? axis / n : perpendicular_axis(*u);
  } else {
    if (c > 0) return identity();
    axis = perpendicular_axis(*u);
  }
  const double h = 0.5 * angle;
  return canonical(normalized(quat_xyzw(axis.x * std::sin(h), axis.y * std::sin(h),
                                        axis.z * std::sin(h), std::cos(h))));
}

Result<Quat> look_at(const Vec3& direction, const Vec3& up, Forward forward) {
  auto f = check_direction(direction, "direction");
  if (!f) return f.error();
  auto u = check_direction(up, "up");
  if (!u) return u.error();
  // The object's local +Z axis in world coordinates.
  const Vec3 z = forward == Forward::kPlusZ ? *f : -*f;
  const Vec3 x_raw = glm::cross(*u, z);
  const double x_len = norm(x_raw);
  if (x_len <= kLookAtParallelTolerance) {
    return rotation_between(forward == Forward::kPlusZ ? Vec3(0, 0, 1)
                                                       : Vec3(0, 0, -1),
                            *f);
  }
  // When up is nearly parallel to the direction, x_raw is short and its
  // rounding leans along z; projecting that out keeps forward exact.
  Vec3 x = x_raw / x_len;
  x -= glm::dot(x, z) * z;
  x /= norm(x);
  const Vec3 y = glm::cross(z, x);
  // Columns are the images of the local axes: world = M * local. They are
  // orthonormal by construction, so from_mat3 cannot refuse them.
  return from_mat3(Mat3(x, y, z));
}

Result<Quat> look_at_point(const Vec3& from, const Vec3& to, const Vec3& up,
                           Forward forward) {
  auto p = check_finite(from, "from");
  if (!p) return p.error();
  auto t = check_finite(to, "to");
  if (!t) return t.error();
  // Halves first: to - from of finite points can overflow (1e308 - -1e308),
  // their half-difference cannot, and the direction is the same.
  const Vec3 d = 0.5 * *t - 0.5 * *p;
  if (*t == *p) {
    return Error{"to", "must differ from 'from': both are (" +
                           format_number(from.x) + ", " + format_number(from.y) +
                           ", " + format_number(from.z) +
                           "), so there is no direction to look along"};
  }
  auto q = look_at(d, up, forward);
  if (!q && q.error().field == "direction") {
    return Error{"to", "is too close to 'from' to give a direction (to - from "
                       "has every |component| below " +
                           format_number(kMinVectorLength) + ")"};
  }
  return q;
}

}  // namespace rotsync::math
