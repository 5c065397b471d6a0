// IndexTableEdit: one frame's changes to a COMPACT or SEGMENTS stream's
// index table (index -> object id), undone unless committed, so that a
// frame refused half-way leaves the table as it was. A SNAPSHOT starts the
// table over.
//
// Internal to the client library; one thread at a time.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "google/protobuf/repeated_ptr_field.h"
#include "rotsync/v1/rotsync.pb.h"

namespace rotsync::client::internal {

// Indexes are below this (a room holds at most a few million objects): a
// bound on the memory a hostile peer's frame can make the table take.
inline constexpr std::uint32_t kMaxIndex = 1u << 24;

// DATA_LOSS "malformed <encoding> frame: <what>".
absl::Status malformed_frame(const char* encoding, const std::string& what);

// The entries' indexes below kMaxIndex and ids not empty.
absl::Status check_index_entries(
    const char* encoding,
    const google::protobuf::RepeatedPtrField<v1::CompactIndexEntry>& entries);

class IndexTableEdit {
 public:
  IndexTableEdit(std::vector<std::string>& table, bool snapshot);
  ~IndexTableEdit();  // undoes everything unless commit() was called
  IndexTableEdit(const IndexTableEdit&) = delete;
  IndexTableEdit& operator=(const IndexTableEdit&) = delete;

  // Forgets index i; its id, if it had one, is appended to `removed_ids`.
  void remove(std::uint32_t i, std::vector<std::string>& removed_ids);
  // Index i stands for `id` from now on (i < kMaxIndex).
  void enter(std::uint32_t i, std::string id);
  // The id of index i, or null when the table has none.
  const std::string* find(std::uint32_t i) const;
  void commit() noexcept { committed_ = true; }

 private:
  std::vector<std::string>& table_;
  const bool snapshot_;
  bool committed_ = false;
  std::vector<std::string> before_;                          // snapshot: the old table
  std::vector<std::pair<std::uint32_t, std::string>> undo_;  // otherwise: old entries
};

}  // namespace rotsync::client::internal
