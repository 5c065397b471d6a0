#include "compact_decoder.h"

#include <utility>

#include "rotsync/wire/compact.h"

namespace rotsync::client::internal {
namespace {

absl::Status malformed(const std::string& what) {
  return absl::DataLossError("malformed COMPACT frame: " + what);
}

}  // namespace

absl::Status CompactDecoder::apply(const v1::Frame& frame, Frame& out) {
  const v1::CompactFrame& c = frame.compact();
  const int bits = static_cast<int>(c.component_bits());
  if (c.component_bits() < static_cast<std::uint32_t>(wire::kMinComponentBits) ||
      c.component_bits() > static_cast<std::uint32_t>(wire::kMaxComponentBits)) {
    return malformed("component_bits " + std::to_string(c.component_bits()) +
                     " is outside 4..16");
  }
  std::string error;
  if (!wire::read_index_list(c.removed(), kMaxIndex, removed_, &error)) {
    return malformed("removed: " + error);
  }
  if (!wire::read_index_list(c.changed(), kMaxIndex, changed_, &error)) {
    return malformed("changed: " + error);
  }
  for (const std::uint32_t i : removed_) {
    if (i >= kMaxIndex) return malformed("removed index " + std::to_string(i) + " too large");
  }
  for (const v1::CompactIndexEntry& e : c.index_entries()) {
    if (e.index() >= kMaxIndex) {
      return malformed("index_entries: index " + std::to_string(e.index()) + " too large");
    }
    if (e.object_id().empty()) {
      return malformed("index_entries: index " + std::to_string(e.index()) + " has no id");
    }
  }

  // Checked against the table as it will be, before anything changes.
  std::vector<std::string> next;
  const bool snapshot = frame.kind() == v1::FRAME_KIND_SNAPSHOT;
  std::vector<std::string>& table = ids_;
  std::vector<std::pair<std::uint32_t, std::string>> restore;  // undo on failure
  if (snapshot) {
    next.swap(table);
    table.clear();
  }
  const auto rollback = [&] {
    if (snapshot) {
      table.swap(next);
    } else {
      for (auto it = restore.rbegin(); it != restore.rend(); ++it) {
        table[it->first] = std::move(it->second);
      }
    }
  };
  const auto set = [&](std::uint32_t index, std::string id) {
    if (index >= table.size()) table.resize(index + 1);
    if (!snapshot) restore.emplace_back(index, table[index]);
    table[index] = std::move(id);
  };

  out.objects.clear();
  out.removed_object_ids.clear();
  for (const std::uint32_t i : removed_) {
    // Removed before this frame's entries: an index both removed and
    // entered was given to a new object.
    if (i < table.size() && !table[i].empty()) {
      out.removed_object_ids.push_back(table[i]);
      set(i, std::string());
    }
  }
  for (const v1::CompactIndexEntry& e : c.index_entries()) set(e.index(), e.object_id());

  wire::BitReader reader(c.orientations());
  out.objects.reserve(changed_.size());
  for (const std::uint32_t i : changed_) {
    if (i >= table.size() || table[i].empty()) {
      rollback();
      return malformed("changed index " + std::to_string(i) + " is not in the index table");
    }
    const std::optional<glm::dquat> q = wire::get_orientation(reader, bits);
    if (!q) {
      rollback();
      return malformed("orientations: " + std::to_string(c.orientations().size()) +
                       " bytes, too few for " + std::to_string(changed_.size()) + " objects");
    }
    ObjectState s;
    s.object_id = table[i];
    s.orientation = math::Quat(*q);
    out.objects.push_back(std::move(s));
  }
  out.component_bits = bits;
  out.max_error_deg = c.max_error_deg();
  return absl::OkStatus();
}

}  // namespace rotsync::client::internal
