// FrameEncoder: a room's frame as the bytes every subscriber is sent.
//
// The room reports a tick's frame (or a snapshot, or a catch-up) to a
// core::FrameSink; this sink turns it into one serialised
// v1::SubscribeResponse. SubscribeResponse and SyncResponse are both
// `Frame frame = 1`, so the same bytes are a valid SyncResponse: a frame is
// serialised once per room, tick and kind of subscription, and the bytes
// are shared by every stream that asked for the same thing.
//
// A subscription that names objects sees only those (in objects and
// removed_object_ids); one that asks for Euler angles gets them, in
// degrees, in its sequence. Objects appear in the order the room reports
// them (the order of its storage, stable between ticks, not by id).
//
// Use: set_kind(), then the room calls begin() / object()... / removed()...
// / end(); then bytes(). Reusable: begin() starts over (keeping capacity).
// Thread-safety: none (the tick thread, under the room's lock).
//
// The bytes are written directly in protobuf's wire format (wire_format.h),
// exactly as SubscribeResponse::SerializeToString would write the same
// message (fields in number order, proto3 defaults omitted, sub-messages
// present): tests/server/codec checks them byte for byte against it. This
// skips building a message per frame, the cost that dominates a tick with
// many objects (docs/BENCHMARKS.md).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rotsync/math/euler.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/codec/frame_writer.h"
#include "server/codec/model_codec.h"
#include "server/core/room.h"

namespace rotsync::codec {

class FrameEncoder final : public SinkFrameWriter {
 public:
  // `object_ids`: sorted and unique (SubscribeOptions), empty for all.
  FrameEncoder(std::string room_id, std::vector<std::string> object_ids,
               std::optional<math::EulerSequence> euler, WallClock clock);

  // The kind of the next frame (DELTA unless told otherwise).
  void set_kind(v1::FrameKind kind) noexcept override { kind_ = kind; }

  void begin(core::Tick tick, core::Nanos server_time) override;
  void object(std::string_view id, core::ObjectIndex index, const glm::quat& orientation) override;
  void removed(std::string_view id, core::ObjectIndex index) override;
  void end() override;

  // After end(): the serialised SubscribeResponse, valid until the next
  // begin().
  std::string_view bytes() const noexcept override {
    return std::string_view(buf_.data() + start_, end_ - start_);
  }
  core::Tick tick() const noexcept override { return tick_; }
  // Objects and removals in the last frame (after the filter).
  std::size_t object_count() const noexcept override { return objects_; }
  std::size_t removed_count() const noexcept override { return removed_; }
  // Does this subscription see the object?
  bool wants(std::string_view id) const;

 private:
  std::string room_id_;
  std::vector<std::string> object_ids_;
  std::optional<math::EulerSequence> euler_;
  std::string euler_name_;  // euler_->name(), once
  WallClock clock_;
  v1::FrameKind kind_ = v1::FRAME_KIND_DELTA;
  core::Nanos server_time_{0};
  // Bytes reserved before the objects for the frame's head.
  std::size_t head_room() const noexcept;
  // Makes room for n more bytes at end_; returns where they go.
  char* room_for(std::size_t n);

  // The frame is built in place in buf_: head_room() bytes, then the
  // ObjectState entries (field 5) written as the room reports them, then
  // at end() the removed ids (field 6, gathered apart so that the bytes
  // follow field order whatever order the room reports them in) and the
  // head, right-aligned before the objects. The frame is buf_[start_,
  // end_): no copy of the objects. buf_ only grows (a frame as big as the
  // last costs no allocation); its size is its capacity, end_ the bytes
  // used.
  std::string buf_;
  std::size_t start_ = 0, end_ = 0;
  std::string removed_bytes_;
  std::string euler_bytes_, euler_body_;  // scratch for one object's Euler field
  std::string head_;                      // scratch for the frame's head
  core::Tick tick_ = 0;
  std::size_t objects_ = 0;
  std::size_t removed_ = 0;
};

}  // namespace rotsync::codec
