// TurnSet: the batch RotateTowards stepper of the tick engine.
//
// A turn is one object moving from the orientation it had when its target
// was set toward that target, by a fixed 3D angle per step. TurnSet holds the
// turns of the objects that are moving, and only those, in contiguous float
// arrays (structure of arrays), and advances them all in one pass written for
// the compiler's vectoriser. Objects at rest are not in the set and cost
// nothing.
//
// Each step is computed in closed form from the start of the turn, not from
// the previous step, so rounding never accumulates: with the half-angle phase
// p = k * max_angle / 2 after k steps,
//     q_k = cos(p) * q_start + sin(p) * u,
// where u is the unit quaternion orthogonal to q_start in the plane of
// q_start and the (sign-aligned) target, computed once per turn in double.
// This is slerp(q_start, target, k * max_angle / angle), the same great arc
// rotate_towards() walks. The step after which k * max_angle >= angle writes
// the target exactly; that is step steps_to_arrive(angle, max_angle), the
// same count as rotate_towards().
//
// Accuracy: within 1e-6 rad (3D angle) of the double-precision rotate_towards
// trajectory at every step (tests/math/turn_set_test.cc measures it), unit
// norm within 1e-6.
//
// Limits: a turn takes at most kMaxSteps steps (over 100 days at 240 Hz); a
// slower one is sped up to arrive in kMaxSteps.
//
// Thread-safety: none; one owner (the room's tick) uses it at a time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/ext/quaternion_float.hpp>

#include "rotsync/math/types.h"

namespace rotsync::math {

class TurnSet {
 public:
  // Position of a turn in the set. Stable until erase() moves another turn
  // into a freed position.
  using Index = std::uint32_t;
  static constexpr std::int32_t kMaxSteps = 0x7fffffff;

  // Starts a turn for `key` (the caller's id for the object, returned by
  // key()) from `from` to `target`, moving max_angle_per_step radians of 3D
  // angle per step. Returns its index.
  // Preconditions: unit quaternions; max_angle_per_step > 0 and finite.
  // A target already reached (angle 0) arrives at the first step.
  Index add(std::uint32_t key, const Quat& from, const Quat& target,
            double max_angle_per_step);

  // Replaces turn i by a new turn from its current orientation toward
  // `target` (a new target, or the same target at a new speed). The key
  // stays. Preconditions as add().
  void restart(Index i, const Quat& target, double max_angle_per_step);

  // Removes turn i. The last turn moves into position i (unless i was the
  // last): the caller re-reads key(i) to learn which one, when i < size().
  void erase(Index i);

  void clear() noexcept;
  void reserve(std::size_t n);

  // Advances every turn by `steps` steps (1 or more; at most to its
  // arrival): the same orientation, bit for bit, as that many calls of
  // step(1). Returns the number of turns that arrived in this call.
  // Arrived turns stay in the set, with orientation() == target(), until
  // erased: stepping them again changes nothing.
  std::size_t step(std::int32_t steps = 1) noexcept;

  std::size_t size() const noexcept { return key_.size(); }
  bool empty() const noexcept { return key_.empty(); }

  std::uint32_t key(Index i) const noexcept { return key_[i]; }
  // Re-labels turn i (its owner moved in the caller's own storage).
  void set_key(Index i, std::uint32_t key) noexcept { key_[i] = key; }
  // The orientation after the steps taken so far (float storage).
  glm::quat orientation_f(Index i) const noexcept {
    return glm::quat(cw_[i], cx_[i], cy_[i], cz_[i]);
  }
  Quat orientation(Index i) const noexcept;
  // The target, sign-aligned with the start of the turn.
  Quat target(Index i) const noexcept;
  // The turn's start and target as stored (float), and the half-angle it
  // moves per step (radians, as 4-vectors): step k is
  // cos(k p) start + sin(k p) u, until the arrival step writes the target.
  glm::quat start_f(Index i) const noexcept {
    return glm::quat(sw_[i], sx_[i], sy_[i], sz_[i]);
  }
  glm::quat target_f(Index i) const noexcept {
    return glm::quat(tw_[i], tx_[i], ty_[i], tz_[i]);
  }
  double phase_per_step(Index i) const noexcept {
    return static_cast<double>(phase_hi_[i]) + static_cast<double>(phase_lo_[i]);
  }
  bool arrived(Index i) const noexcept { return step_[i] >= arrive_step_[i]; }
  std::int32_t steps_taken(Index i) const noexcept { return step_[i]; }
  std::int32_t steps_to_arrive(Index i) const noexcept {
    return arrive_step_[i];
  }

  // Bytes of storage per turn in the set.
  static constexpr std::size_t kBytesPerTurn =
      18 * sizeof(float) + 2 * sizeof(std::int32_t) + sizeof(std::uint32_t);

 private:
  void write(Index i, const Quat& from, const Quat& target,
             double max_angle_per_step);
  // Every float column, for operations that treat all columns alike.
  std::array<std::vector<float>*, 18> float_columns() noexcept;

  // Start of the turn and its orthogonal companion u.
  std::vector<float> sx_, sy_, sz_, sw_;
  std::vector<float> ux_, uy_, uz_, uw_;
  // Current orientation.
  std::vector<float> cx_, cy_, cz_, cw_;
  // Sign-aligned target, written exactly on arrival.
  std::vector<float> tx_, ty_, tz_, tw_;
  // Half-angle per step, split into a float and the float of its remainder,
  // so that k * phase is as accurate as one rounding.
  std::vector<float> phase_hi_, phase_lo_;
  std::vector<std::int32_t> step_, arrive_step_;
  std::vector<std::uint32_t> key_;
};

}  // namespace rotsync::math
