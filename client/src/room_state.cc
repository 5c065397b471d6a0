#include "rotsync/client/room_state.h"

namespace rotsync::client {

void RoomState::apply(const Frame& frame) {
  if (frame.kind == FrameKind::kSnapshot) {
    objects_.clear();
    has_snapshot_ = true;
  }
  // Removals first: an id in both lists was deleted, then created again,
  // and the entry in `objects` is the new object.
  for (const std::string& id : frame.removed_object_ids) {
    if (const auto it = objects_.find(id); it != objects_.end()) objects_.erase(it);
  }
  for (const ObjectState& s : frame.objects) objects_.insert_or_assign(s.object_id, s);
  tick_ = frame.tick;
}

const ObjectState* RoomState::find(std::string_view object_id) const {
  const auto it = objects_.find(object_id);
  return it == objects_.end() ? nullptr : &it->second;
}

void RoomState::clear() {
  objects_.clear();
  tick_ = 0;
  has_snapshot_ = false;
}

}  // namespace rotsync::client
