// FrameWriter: the bytes of one serialised v1::SubscribeResponse (which are
// also a valid SyncResponse: both are `Frame frame = 1`) built from what a
// room reports, in one of the encodings a subscription may ask for
// (FrameEncoder: PROTO; CompactFrameEncoder: COMPACT; SegmentsFrameEncoder:
// SEGMENTS). The publisher encodes each frame once per kind of
// subscription and shares the bytes.
//
// Two ways to a frame:
//   * a tick's frame, reported by Room::run_tick to tick_sink() (PROTO and
//     COMPACT); SEGMENTS has no tick sink: its frames are drawn from the
//     room after the tick with write_since();
//   * write_since() / write_snapshot(): the writer asks the room itself
//     (Room::changes_since / snapshot, or motions_since / motion_snapshot).
// set_kind() first; then bytes(). Reusable: each frame starts over.
// Thread-safety: none (the tick thread, under the room's lock).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "rotsync/v1/rotsync.pb.h"
#include "server/codec/model_codec.h"
#include "server/core/room.h"

namespace rotsync::codec {

class FrameWriter {
 public:
  virtual ~FrameWriter() = default;
  // The kind of the next frame (DELTA unless told otherwise); sticky.
  virtual void set_kind(v1::FrameKind kind) noexcept = 0;
  // Where Room::run_tick reports a tick's frame; null when this writer's
  // frames are drawn with write_since() instead.
  virtual core::FrameSink* tick_sink() noexcept = 0;
  // This frame: what changed in `room` after tick `since`, at its last
  // tick. `regular`: a stream's frame of the tick (SEGMENTS keyframes ride
  // on those), not a catch-up. False, nothing written, when the room no
  // longer remembers that far back (write_snapshot() then).
  virtual bool write_since(const core::Room& room, core::Tick since, bool regular) = 0;
  virtual void write_snapshot(const core::Room& room) = 0;
  // After a frame: the serialised SubscribeResponse, valid until the next.
  virtual std::string_view bytes() const noexcept = 0;
  virtual core::Tick tick() const noexcept = 0;
  // Objects and removals in the last frame (after the subscription's filter).
  virtual std::size_t object_count() const noexcept = 0;
  virtual std::size_t removed_count() const noexcept = 0;
};

// A FrameWriter fed as a core::FrameSink (PROTO and COMPACT).
class SinkFrameWriter : public FrameWriter, public core::FrameSink {
 public:
  core::FrameSink* tick_sink() noexcept final { return this; }
  bool write_since(const core::Room& room, core::Tick since, bool regular) final;
  void write_snapshot(const core::Room& room) final;
};

// Whether a subscription to `object_ids` (sorted, unique; empty: every
// object) sees the object `id`.
bool subscribed(const std::vector<std::string>& object_ids, std::string_view id);

// What the server's settings give every writer.
struct WriterSettings {
  WallClock clock;
  // SEGMENTS: every object's motion is sent again at least once in this
  // many ticks (keyframes); 0: never.
  core::Tick keyframe_ticks = 0;
};

// The writer for `options` (its encoding, filter, Euler sequence,
// precision, frame interval).
std::unique_ptr<FrameWriter> make_frame_writer(std::string room_id,
                                               const SubscribeOptions& options,
                                               const WriterSettings& settings);

}  // namespace rotsync::codec
