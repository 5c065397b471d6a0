// RoomState: a room's objects as one subscriber's frames describe them.
//
// Feed it every frame of one stream (Subscription, CallbackSubscription or
// SyncStream), in the order they arrive; objects() is then the state of the
// watched objects as of the last frame's tick. apply() follows the rules of
// rotsync.v1.Frame:
//   * a SNAPSHOT replaces the whole state with its objects;
//   * a DELTA or COALESCED frame removes its removed_object_ids first, then
//     sets its objects. So an id in both lists (deleted and created again
//     between two frames) ends present with the new object's orientation;
//     an id only among the removals ends absent (also one created and
//     deleted before this subscriber saw it: removing an unknown id does
//     nothing).
// An empty DELTA (a heartbeat) changes nothing but tick().
//
// A value type: copyable, no shared state; one thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>

#include "rotsync/client/types.h"

namespace rotsync::client {

class RoomState {
 public:
  using Objects = std::map<std::string, ObjectState, std::less<>>;

  // Applies one frame (see above). Frames of kind kUnspecified, which a
  // correct server never sends, are applied as deltas.
  void apply(const Frame& frame);

  // The watched objects, by id.
  const Objects& objects() const noexcept { return objects_; }
  // The object's latest state, or nullptr if it is not in the room (as far
  // as the frames tell).
  const ObjectState* find(std::string_view object_id) const;
  std::size_t size() const noexcept { return objects_.size(); }

  // The tick of the last frame applied; 0 before the first.
  std::uint64_t tick() const noexcept { return tick_; }
  // Whether a SNAPSHOT has been applied: before it, objects() holds only
  // what deltas told.
  bool has_snapshot() const noexcept { return has_snapshot_; }

  // Forgets everything (for a new stream).
  void clear();

 private:
  Objects objects_;
  std::uint64_t tick_ = 0;
  bool has_snapshot_ = false;
};

}  // namespace rotsync::client
