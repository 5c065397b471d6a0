#include "compact_decoder.h"

#include <utility>

#include "index_table_edit.h"
#include "rotsync/wire/compact.h"

namespace rotsync::client::internal {
namespace {

absl::Status malformed(const std::string& what) { return malformed_frame("COMPACT", what); }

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
  if (absl::Status s = check_index_entries("COMPACT", c.index_entries()); !s.ok()) return s;

  // Undone unless the whole frame decodes.
  IndexTableEdit table(ids_, frame.kind() == v1::FRAME_KIND_SNAPSHOT);
  out.objects.clear();
  out.removed_object_ids.clear();
  // Removed before this frame's entries: an index both removed and entered
  // was given to a new object.
  for (const std::uint32_t i : removed_) table.remove(i, out.removed_object_ids);
  for (const v1::CompactIndexEntry& e : c.index_entries()) table.enter(e.index(), e.object_id());

  wire::BitReader reader(c.orientations());
  out.objects.reserve(changed_.size());
  for (const std::uint32_t i : changed_) {
    const std::string* id = table.find(i);
    if (id == nullptr) {
      return malformed("changed index " + std::to_string(i) + " is not in the index table");
    }
    const std::optional<glm::dquat> q = wire::get_orientation(reader, bits);
    if (!q) {
      return malformed("orientations: " + std::to_string(c.orientations().size()) +
                       " bytes, too few for " + std::to_string(changed_.size()) + " objects");
    }
    ObjectState s;
    s.object_id = *id;
    s.orientation = math::Quat(*q);
    out.objects.push_back(std::move(s));
  }
  table.commit();
  out.component_bits = bits;
  out.max_error_deg = c.max_error_deg();
  return absl::OkStatus();
}

}  // namespace rotsync::client::internal
