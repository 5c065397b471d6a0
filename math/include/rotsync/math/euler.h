// Euler angles in all 12 axis sequences, intrinsic or extrinsic.
// Naming (types.h): "XYZ" upper case is intrinsic, "xyz" lower case extrinsic.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "rotsync/math/result.h"
#include "rotsync/math/types.h"

namespace rotsync::math {

class EulerSequence {
 public:
  // Parses a name such as "YXZ" or "zyz". Error: not three letters of x/y/z
  // in one case, or two equal adjacent letters ("XXY").
  static Result<EulerSequence> parse(std::string_view name);

  // The three axes in the order they are applied (0 = x, 1 = y, 2 = z).
  const std::array<int, 3>& axes() const noexcept { return axes_; }
  bool intrinsic() const noexcept { return intrinsic_; }
  // Proper Euler (first axis == last axis, e.g. "ZXZ") rather than
  // Tait-Bryan (three different axes, e.g. "YXZ").
  bool proper() const noexcept { return axes_[0] == axes_[2]; }
  std::string name() const;

  // Intrinsic ABC equals extrinsic cba with the angles reversed.
  EulerSequence reversed() const noexcept;

  friend bool operator==(const EulerSequence&, const EulerSequence&) = default;

 private:
  EulerSequence(std::array<int, 3> axes, bool intrinsic)
      : axes_(axes), intrinsic_(intrinsic) {}
  std::array<int, 3> axes_;
  bool intrinsic_;
};

// The 12 names in lower case: xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz.
const std::array<std::string_view, 12>& euler_axis_orders() noexcept;

struct EulerAngles {
  EulerSequence sequence;
  // Angles in the sequence's order, in the unit asked for.
  //   first, third: (-pi, pi]
  //   second: [-pi/2, pi/2] for Tait-Bryan, [0, pi] for proper Euler.
  Vec3 angles;
  // The second angle is at its limit (within kGimbalLockTolerance): the
  // first and third axes coincide and only their sum (or difference) is
  // determined. rotsync then puts all of it in the first angle and sets the
  // third to zero, so that the angles still give back the same rotation
  // (to about 2 * kGimbalLockTolerance, the part of the middle angle's
  // distance from its limit that the lock rounds away).
  bool gimbal_lock;
};

inline constexpr double kGimbalLockTolerance = 1e-7;  // radians

// The rotation of the angles (a, b, c) in `sequence`; the unit is stated in
// the call so that degrees never reach a radians parameter by accident.
// Error: a non-finite angle.
Result<Quat> from_euler(const EulerSequence& sequence, const Vec3& angles,
                        AngleUnit unit);

// Euler angles of q in `sequence`, directly from the quaternion (Bernardes &
// Viollet, "Quaternion to Euler angles conversion: a direct, general and
// computationally efficient method", PLOS ONE 17(11), 2022), so every
// sequence goes through one formula. Ranges as in EulerAngles.
EulerAngles to_euler(const Quat& q, const EulerSequence& sequence,
                     AngleUnit unit) noexcept;

}  // namespace rotsync::math
