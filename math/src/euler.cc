#include "rotsync/math/euler.h"

#include <cmath>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"

namespace rotsync::math {
namespace {

constexpr std::array<std::string_view, 12> kOrders = {
    "xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
    "xyx", "xzx", "yxy", "yzy", "zxz", "zyz"};

Quat elemental(int axis, double angle) {
  const double s = std::sin(0.5 * angle), c = std::cos(0.5 * angle);
  switch (axis) {
    case 0: return quat_xyzw(s, 0, 0, c);
    case 1: return quat_xyzw(0, s, 0, c);
    default: return quat_xyzw(0, 0, s, c);
  }
}

double component(const Quat& q, int axis) {
  return axis == 0 ? q.x : axis == 1 ? q.y : q.z;
}

// Into (-pi, pi].
double wrap(double a) {
  if (a > kPi) return a - 2 * kPi;
  if (a <= -kPi) return a + 2 * kPi;
  return a;
}

}  // namespace

Result<EulerSequence> EulerSequence::parse(std::string_view name) {
  auto bad = [&](const std::string& why) {
    return Error{"sequence", "'" + std::string(name) + "' " + why +
                                 "; expected three letters of x, y, z with no "
                                 "two adjacent the same, upper case for "
                                 "intrinsic (e.g. YXZ), lower case for "
                                 "extrinsic (e.g. xyz)"};
  };
  if (name.size() != 3) return bad("is not three letters");
  std::array<int, 3> axes{};
  int upper = 0;
  for (int i = 0; i < 3; ++i) {
    const char c = name[i];
    if (c >= 'x' && c <= 'z') {
      axes[i] = c - 'x';
    } else if (c >= 'X' && c <= 'Z') {
      axes[i] = c - 'X';
      ++upper;
    } else {
      return bad("has a letter other than x, y, z");
    }
  }
  if (upper != 0 && upper != 3) return bad("mixes upper and lower case");
  if (axes[0] == axes[1] || axes[1] == axes[2]) {
    return bad("repeats an axis in adjacent positions");
  }
  return EulerSequence(axes, upper == 3);
}

std::string EulerSequence::name() const {
  std::string s(3, ' ');
  for (int i = 0; i < 3; ++i) {
    s[i] = static_cast<char>((intrinsic_ ? 'X' : 'x') + axes_[i]);
  }
  return s;
}

EulerSequence EulerSequence::reversed() const noexcept {
  return EulerSequence({axes_[2], axes_[1], axes_[0]}, !intrinsic_);
}

const std::array<std::string_view, 12>& euler_axis_orders() noexcept {
  return kOrders;
}

Result<Quat> from_euler(const EulerSequence& sequence, const Vec3& angles,
                        AngleUnit unit) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(angles[i])) {
      return Error{"angles", "angle " + std::to_string(i + 1) + " of " +
                                 sequence.name() + " must be finite, got " +
                                 format_number(angles[i])};
    }
  }
  const auto& ax = sequence.axes();
  const Quat a = elemental(ax[0], to_radians(angles[0], unit));
  const Quat b = elemental(ax[1], to_radians(angles[1], unit));
  const Quat c = elemental(ax[2], to_radians(angles[2], unit));
  // Intrinsic: each rotation about the already rotated axes, so the first
  // stands leftmost. Extrinsic: about fixed axes, so the first acts first.
  const Quat q = sequence.intrinsic() ? a * b * c : c * b * a;
  return canonical(normalized(q));
}

EulerAngles to_euler(const Quat& q, const EulerSequence& sequence,
                     AngleUnit unit) noexcept {
  // The method works on extrinsic sequences; intrinsic ABC is extrinsic cba
  // with the angles in reverse order.
  const bool intrinsic = sequence.intrinsic();
  const auto& seq = sequence.axes();
  const int i = intrinsic ? seq[2] : seq[0];
  const int j = seq[1];
  int k = intrinsic ? seq[0] : seq[2];
  const bool proper = i == k;
  if (proper) k = 3 - i - j;
  // +1 for an even permutation (i, j, k) of (0, 1, 2), -1 for odd.
  const int sign = (i - j) * (j - k) * (k - i) / 2;

  // Bernardes & Viollet: permute (and for Tait-Bryan, rotate by 45 degrees
  // about the middle axis) so that every sequence becomes a proper one.
  double a, b, c, d;
  const double qi = component(q, i), qj = component(q, j),
               qk = component(q, k) * sign;
  if (proper) {
    a = q.w, b = qi, c = qj, d = qk;
  } else {
    a = q.w - qj, b = qi + qk, c = qj + q.w, d = qk - qi;
  }
  double t2 = 2 * std::atan2(std::hypot(c, d), std::hypot(a, b));
  const double half_sum = std::atan2(b, a);
  const double half_diff = std::atan2(d, c);
  const bool lock_zero = std::abs(t2) <= kGimbalLockTolerance;
  const bool lock_pi = std::abs(t2 - kPi) <= kGimbalLockTolerance;

  double t1, t3;  // in the extrinsic order of (i, j, k)
  if (!lock_zero && !lock_pi) {
    t1 = half_sum - half_diff;
    t3 = half_sum + half_diff;
  } else {
    // Only t1 + t3 (at 0) or t3 - t1 (at pi) is determined. Put it all in
    // the first angle of the sequence as the caller named it, zero the
    // third: for intrinsic that is the extrinsic t3, for extrinsic t1.
    const double determined = lock_zero ? 2 * half_sum : 2 * half_diff;
    if (intrinsic) {
      t1 = 0;
      t3 = determined;
    } else {
      t1 = lock_zero ? determined : -determined;
      t3 = 0;
    }
  }
  if (!proper) {
    t3 *= sign;
    t2 -= kPi / 2;
  }
  Vec3 out = intrinsic ? Vec3(t3, t2, t1) : Vec3(t1, t2, t3);
  for (int n = 0; n < 3; ++n) out[n] = from_radians(wrap(out[n]), unit);
  return EulerAngles{sequence, out, lock_zero || lock_pi};
}

}  // namespace rotsync::math
