// CompactDecoder: one COMPACT stream's frames (rotsync.v1.CompactFrame) as
// the client's Frame values, by object id. Keeps the stream's index table
// (index -> id); a SNAPSHOT replaces it. Feed it every frame of one stream,
// in order.
//
// Refuses (DATA_LOSS, naming what is wrong) a frame it cannot decode
// exactly: a truncated or malformed index list, an index at or beyond
// kMaxIndex, component_bits outside 4..16, orientations shorter than the
// changed list needs, an index in `changed` with no table entry. The table
// is then left as it was before the frame.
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

class CompactDecoder {
 public:
  CompactDecoder() = default;
  // Continues a previous stream's table (a COMPACT resume).
  explicit CompactDecoder(std::vector<std::string> table) : ids_(std::move(table)) {}
  const std::vector<std::string>& table() const noexcept { return ids_; }

  static constexpr std::uint32_t kMaxIndex = internal::kMaxIndex;

  // Decodes frame.compact() into out's objects and removed_object_ids (the
  // rest of `out` is the caller's).
  absl::Status apply(const v1::Frame& frame, Frame& out);

 private:
  std::vector<std::string> ids_;  // by index; empty: unknown
  std::vector<std::uint32_t> removed_, changed_;  // scratch
};

}  // namespace rotsync::client::internal
