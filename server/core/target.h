// What clients ask of an object, as the simulation core receives it.
//
// Every form that does not depend on the object's state (a quaternion, Euler
// angles, axis-angle, a look-at direction, a look-at point with the object's
// known position) is resolved to an absolute target quaternion at the
// boundary, where a bad value can still be refused with a status. Only a
// relative rotation depends on state: it is applied to the object's target
// as it stands when the command is applied, so that several relative turns
// in one tick add up in arrival order.
#pragma once

#include <string>
#include <variant>

#include "rotsync/math/types.h"

namespace rotsync::core {

// Turn toward this orientation at the object's maximum speed.
struct AbsoluteTarget {
  math::Quat orientation;  // unit
};

// Which side a relative rotation multiplies the current target from.
enum class RelativeFrame {
  kWorld,  // about world axes: target = rotation * target
  kLocal,  // about the object's own axes: target = target * rotation
};

struct RelativeTarget {
  math::Quat rotation;  // unit
  RelativeFrame frame;
  bool snap = false;  // also set the orientation to the new target at once
};

// Set the orientation (and the target) at once, with no rate limit.
struct Snap {
  math::Quat orientation;  // unit
};

// Change the maximum angular speed; a turn in progress continues from where
// it is at the new speed.
struct SetSpeed {
  double max_speed_rad_per_s;  // finite, >= 0; 0 holds the object still
};

using CommandKind = std::variant<AbsoluteTarget, RelativeTarget, Snap, SetSpeed>;

struct Command {
  std::string object_id;
  CommandKind kind;
};

}  // namespace rotsync::core
