#include "rotsync/math/rotate_towards.h"

#include <cmath>
#include <limits>

#include "rotsync/math/quaternion.h"

namespace rotsync::math {

Quat rotate_towards(const Quat& current, const Quat& target,
                    double max_angle_rad) noexcept {
  // Aligning the target's sign first makes target and -target identical
  // bit for bit from here on (negation is exact).
  const double d = current.x * target.x + current.y * target.y +
                   current.z * target.z + current.w * target.w;
  const Quat aligned = d < 0 ? -target : target;
  if (!(max_angle_rad > 0)) return current;
  const double angle = angle_between(current, aligned);
  if (angle <= max_angle_rad) return aligned;
  // The full 3D angle against the full 3D limit (the tutorial compared the
  // half-angle with it), and the fraction of the way fed to slerp, which
  // moves at constant speed along the same arc.
  return slerp(current, aligned, max_angle_rad / angle);
}

std::uint64_t steps_to_arrive(double angle_rad, double max_angle_rad) noexcept {
  constexpr auto kMax = std::numeric_limits<std::uint64_t>::max();
  if (!(angle_rad > 0)) return 0;
  if (!(max_angle_rad > 0)) return kMax;
  const double n = std::ceil(angle_rad / max_angle_rad);
  return n >= 0x1p64 ? kMax : static_cast<std::uint64_t>(n);
}

Quat turn_at(const Quat& start, const Quat& target, double speed_rad_per_s,
             double elapsed_s) noexcept {
  return rotate_towards(start, target, speed_rad_per_s * elapsed_s);
}

}  // namespace rotsync::math
