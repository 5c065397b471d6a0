// FrameWriter: a core::FrameSink that turns what the room reports into the
// bytes of one serialised v1::SubscribeResponse (which are also a valid
// SyncResponse: both are `Frame frame = 1`), in one of the encodings a
// subscription may ask for (FrameEncoder: PROTO; CompactFrameEncoder:
// COMPACT). The publisher encodes each frame once per kind of subscription
// and shares the bytes.
//
// Use: set_kind(), then the room calls begin() / removed()... / indexed()...
// / object()... / end(); then bytes(). Reusable: begin() starts over.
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

class FrameWriter : public core::FrameSink {
 public:
  // The kind of the next frame (DELTA unless told otherwise); sticky.
  virtual void set_kind(v1::FrameKind kind) noexcept = 0;
  // After end(): the serialised SubscribeResponse, valid until the next
  // begin().
  virtual std::string_view bytes() const noexcept = 0;
  virtual core::Tick tick() const noexcept = 0;
  // Objects and removals in the last frame (after the subscription's filter).
  virtual std::size_t object_count() const noexcept = 0;
  virtual std::size_t removed_count() const noexcept = 0;
};

// Whether a subscription to `object_ids` (sorted, unique; empty: every
// object) sees the object `id`.
bool subscribed(const std::vector<std::string>& object_ids, std::string_view id);

// The writer for `options` (its encoding, filter, Euler sequence,
// precision).
std::unique_ptr<FrameWriter> make_frame_writer(std::string room_id,
                                               const SubscribeOptions& options,
                                               WallClock clock);

}  // namespace rotsync::codec
