// Rate-limited rotation: move an orientation toward a target by at most a
// given 3D angle per step. This is what the server does to every object on
// every tick.
#pragma once

#include <cstdint>

#include "rotsync/math/types.h"

namespace rotsync::math {

// One step from `current` toward `target`, along the shorter great arc.
//
//  * max_angle_rad is the true 3D rotation angle of the step (the tutorial
//    compares it with half of it and so turns up to 2x too fast). The step
//    never exceeds it, beyond rounding (relative 1e-15).
//  * When the remaining angle is at most max_angle_rad, the result is the
//    target itself, sign-aligned with current (target or -target, whichever
//    has a non-negative dot product with current): arrival is exact and the
//    next steps return the same value.
//  * target and -target give bit-identical results.
//  * max_angle_rad <= 0 or NaN: no movement (current is returned);
//    +infinity: the target at once.
//  * Any step, however small, moves (no dead zone); for finite unit inputs
//    the result is never NaN.
// Precondition: current and target are unit quaternions.
Quat rotate_towards(const Quat& current, const Quat& target,
                    double max_angle_rad) noexcept;

// The number of steps of max_angle_rad that rotate_towards takes to arrive
// from an angle of angle_rad away: ceil(angle_rad / max_angle_rad), 0 when
// already there. Saturates at UINT64_MAX; max_angle_rad <= 0 never arrives.
std::uint64_t steps_to_arrive(double angle_rad, double max_angle_rad) noexcept;

// The closed form of a constant-speed turn: where an object that starts at
// `start` and turns toward `target` at speed_rad_per_s is after elapsed_s
// seconds. Because rotate_towards moves along one great arc, k steps of
// max_angle equal one step of k * max_angle; computing each tick from the
// start of the turn means rounding never accumulates, however long it runs.
Quat turn_at(const Quat& start, const Quat& target, double speed_rad_per_s,
             double elapsed_s) noexcept;

}  // namespace rotsync::math
