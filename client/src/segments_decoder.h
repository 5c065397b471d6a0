// SegmentsDecoder: one SEGMENTS stream's frames (rotsync.v1.SegmentsFrame)
// as the client's Frame values: each carried motion in Frame::motions, its
// orientation at the frame's tick in Frame::objects. Keeps the stream's
// index table (index -> id), as CompactDecoder does; the motions are the
// caller's to keep (RoomState, InterpolatedRoom).
//
// Refuses (DATA_LOSS, naming what is wrong) a frame it cannot decode
// exactly: a malformed index list or turn record, an index at or beyond
// kMaxIndex, component_bits other than 4..16 or 32, orientations or turn
// records shorter than their lists need, float orientations that are no
// rotation, a turn step past the frame's tick, an index in rested or
// turning with no table entry. The table is then left as it was.
//
// Internal to the client library; one thread at a time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "index_table_edit.h"
#include "rotsync/client/types.h"
#include "rotsync/v1/rotsync.pb.h"

namespace rotsync::client::internal {

class SegmentsDecoder {
 public:
  SegmentsDecoder() = default;
  // Continues a previous stream's table (a SEGMENTS resume).
  explicit SegmentsDecoder(std::vector<std::string> table) : ids_(std::move(table)) {}
  const std::vector<std::string>& table() const noexcept { return ids_; }

  // Decodes frame.segments() into out's objects, motions and
  // removed_object_ids (the rest of `out` is the caller's).
  absl::Status apply(const v1::Frame& frame, Frame& out);

 private:
  std::vector<std::string> ids_;  // by index; empty: unknown
  std::vector<std::uint32_t> removed_, rested_, turning_;  // scratch
};

}  // namespace rotsync::client::internal
