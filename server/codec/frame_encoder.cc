#include "server/codec/frame_encoder.h"

#include <algorithm>
#include <functional>
#include <utility>

#include "server/codec/geometry_codec.h"

namespace rotsync::codec {

FrameEncoder::FrameEncoder(std::string room_id,
                           std::vector<std::string> object_ids,
                           std::optional<math::EulerSequence> euler,
                           WallClock clock)
    : room_id_(std::move(room_id)),
      object_ids_(std::move(object_ids)),
      euler_(euler),
      clock_(clock) {
  // Never cleared, so set once.
  message_.mutable_frame()->set_room_id(room_id_);
}

void FrameEncoder::begin(core::Tick tick, core::Nanos server_time) {
  tick_ = tick;
  objects_ = 0;
  removed_ = 0;
  v1::Frame* frame = message_.mutable_frame();
  frame->set_tick(tick);
  to_timestamp(clock_.unix_nanos(server_time), frame->mutable_server_time());
  // RepeatedPtrField::Clear keeps the cleared elements for the next add_*()
  // (strings keep their buffers); only each ObjectState's sub-messages are
  // freed and allocated again.
  frame->mutable_objects()->Clear();
  frame->mutable_removed_object_ids()->Clear();
}

void FrameEncoder::object(std::string_view id, const glm::quat& orientation) {
  if (!wants(id)) return;
  ++objects_;
  v1::ObjectState* state = message_.mutable_frame()->add_objects();
  state->mutable_object_id()->assign(id.data(), id.size());
  to_proto(orientation, state->mutable_orientation());
  if (!euler_.has_value()) return;
  // From the float orientation the frame carries, so that the angles and the
  // quaternion a subscriber sees describe the same rotation.
  const math::EulerAngles e = math::to_euler(math::Quat(orientation), *euler_,
                                             math::AngleUnit::kDegrees);
  v1::EulerAngles* out = state->mutable_euler();
  out->set_sequence(e.sequence.name());
  out->set_first(e.angles[0]);
  out->set_second(e.angles[1]);
  out->set_third(e.angles[2]);
  out->set_unit(v1::ANGLE_UNIT_DEGREES);
  out->set_gimbal_lock(e.gimbal_lock);
}

void FrameEncoder::removed(std::string_view id) {
  if (!wants(id)) return;
  ++removed_;
  message_.mutable_frame()->add_removed_object_ids()->assign(id.data(),
                                                             id.size());
}

void FrameEncoder::end() {
  // The kind is sticky (set_kind() before the frame, not reset after it): the
  // service sets it for every frame it asks for, and one encoder that only
  // makes deltas need not repeat itself. Read here rather than in begin() so
  // that a set_kind() between begin() and end() still counts.
  message_.mutable_frame()->set_kind(kind_);
  // SerializeToString clears bytes_ first, which keeps its capacity.
  message_.SerializeToString(&bytes_);
}

bool FrameEncoder::wants(std::string_view id) const {
  return object_ids_.empty() ||
         std::binary_search(object_ids_.begin(), object_ids_.end(), id,
                            std::less<>());
}

}  // namespace rotsync::codec
