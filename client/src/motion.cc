#include "rotsync/client/types.h"
#include "rotsync/wire/segments.h"

namespace rotsync::client {

math::Quat ObjectMotion::orientation_at(double tick) const noexcept {
  if (!turning) return orientation;
  wire::Turn turn;
  turn.origin = origin;
  turn.start = glm::dquat(start);
  turn.target = glm::dquat(target);
  turn.fraction = fraction_per_step;
  turn.steps = steps;
  return math::Quat(wire::turn_at_tick(turn, tick));
}

}  // namespace rotsync::client
