#include "rotsync/math/explain.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rotsync/math/validate.h"

namespace rotsync::math {
namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s(buf);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

double degrees(double rad) { return rad * 180.0 / kPi; }

}  // namespace

Explanation explain(const Quat& q) {
  Explanation e{};
  e.norm = norm(q);
  // Divide by the largest component first: q / norm would overflow or
  // underflow for quaternions near the ends of the double range.
  const double m = std::max({std::abs(q.x), std::abs(q.y), std::abs(q.z),
                             std::abs(q.w)});
  const Quat scaled = q / m;
  e.unit = canonical(scaled / norm(scaled));
  e.axis_angle = to_axis_angle(e.unit);
  const Vec3& a = e.axis_angle.axis;
  int n = 0;
  if (std::abs(a.y) > std::abs(a[n])) n = 1;
  if (std::abs(a.z) > std::abs(a[n])) n = 2;
  e.nearest_axis = static_cast<char>('X' + n);
  e.nearest_axis_sign = a[n] < 0 ? -1 : 1;
  const double other = std::sqrt(std::max(0.0, 1.0 - a[n] * a[n]));
  e.off_axis_rad = std::atan2(other, std::abs(a[n]));

  std::string t;
  if (std::abs(e.norm - 1) > 1e-9) {
    t += "Norm " + fixed(e.norm, 6) +
         " is not 1: read as the unit quaternion (x=" + fixed(e.unit.x, 6) +
         ", y=" + fixed(e.unit.y, 6) + ", z=" + fixed(e.unit.z, 6) +
         ", w=" + fixed(e.unit.w, 6) + ").\n";
  }
  if (q.w < 0) {
    t += "w < 0: q and -q are the same orientation; read as its negation, "
         "which has w >= 0.\n";
  }
  const double angle = e.axis_angle.angle_rad;
  if (angle == 0) {
    t += "No rotation: this is the identity (w = cos(0) = 1, x = y = z = 0).";
  } else {
    const std::string axis_name =
        std::string(e.nearest_axis_sign < 0 ? "-" : "+") + e.nearest_axis;
    t += "Rotation of " + fixed(degrees(angle), 4) + " degrees (" +
         fixed(angle, 6) + " rad) about the axis (" + fixed(a.x, 6) + ", " +
         fixed(a.y, 6) + ", " + fixed(a.z, 6) + ")";
    const double off_deg = degrees(e.off_axis_rad);
    if (off_deg < 1e-6) {
      t += ", which is the " + axis_name + " axis.";
    } else {
      t += ", mostly about " + axis_name + " (" + fixed(off_deg, 4) +
           " degrees off it).";
    }
    t += "\nHow to read it: w = cos(angle/2) = " + fixed(e.unit.w, 6) +
         ", so angle = 2 atan2(|xyz|, w); (x, y, z) = axis * sin(angle/2).";
  }
  e.text = std::move(t);
  return e;
}

}  // namespace rotsync::math
