#include "index_table_edit.h"

namespace rotsync::client::internal {

absl::Status malformed_frame(const char* encoding, const std::string& what) {
  return absl::DataLossError(std::string("malformed ") + encoding + " frame: " + what);
}

absl::Status check_index_entries(
    const char* encoding,
    const google::protobuf::RepeatedPtrField<v1::CompactIndexEntry>& entries) {
  for (const v1::CompactIndexEntry& e : entries) {
    if (e.index() >= kMaxIndex) {
      return malformed_frame(encoding,
                             "index_entries: index " + std::to_string(e.index()) + " too large");
    }
    if (e.object_id().empty()) {
      return malformed_frame(encoding,
                             "index_entries: index " + std::to_string(e.index()) + " has no id");
    }
  }
  return absl::OkStatus();
}

IndexTableEdit::IndexTableEdit(std::vector<std::string>& table, bool snapshot)
    : table_(table), snapshot_(snapshot) {
  if (snapshot_) {
    before_.swap(table_);
    table_.clear();
  }
}

IndexTableEdit::~IndexTableEdit() {
  if (committed_) return;
  if (snapshot_) {
    table_.swap(before_);
    return;
  }
  for (auto it = undo_.rbegin(); it != undo_.rend(); ++it) table_[it->first] = std::move(it->second);
}

void IndexTableEdit::remove(std::uint32_t i, std::vector<std::string>& removed_ids) {
  if (i >= table_.size() || table_[i].empty()) return;
  removed_ids.push_back(table_[i]);
  enter(i, std::string());
}

void IndexTableEdit::enter(std::uint32_t i, std::string id) {
  if (i >= table_.size()) table_.resize(i + 1);
  if (!snapshot_) undo_.emplace_back(i, table_[i]);
  table_[i] = std::move(id);
}

const std::string* IndexTableEdit::find(std::uint32_t i) const {
  return i < table_.size() && !table_[i].empty() ? &table_[i] : nullptr;
}

}  // namespace rotsync::client::internal
