#include "server/codec/compact_frame_encoder.h"

#include <algorithm>
#include <cassert>
#include <functional>

#include "rotsync/wire/compact.h"
#include "rotsync/wire/protobuf_writer.h"
#include "server/codec/frame_head.h"

namespace rotsync::codec {

CompactFrameEncoder::CompactFrameEncoder(std::string room_id,
                                         std::vector<std::string> object_ids,
                                         int component_bits, WallClock clock)
    : room_id_(std::move(room_id)),
      object_ids_(std::move(object_ids)),
      bits_(component_bits),
      max_error_deg_(wire::max_error_deg(component_bits)),
      clock_(clock) {
  assert(bits_ >= wire::kMinComponentBits && bits_ <= wire::kMaxComponentBits);
}

bool CompactFrameEncoder::wants(std::string_view id) const { return subscribed(object_ids_, id); }

void CompactFrameEncoder::begin(core::Tick tick, core::Nanos server_time) {
  tick_ = tick;
  server_time_ = server_time;
  removed_.clear();
  entries_.clear();
  changed_.clear();
}

void CompactFrameEncoder::removed(std::string_view id, core::ObjectIndex index) {
  if (wants(id)) removed_.push_back(index);
}

void CompactFrameEncoder::indexed(core::ObjectIndex index, std::string_view id) {
  if (!wants(id)) return;
  put_index_entry(entries_, v1::CompactFrame::kIndexEntriesFieldNumber, index, id, entry_);
}

void CompactFrameEncoder::object(std::string_view id, core::ObjectIndex index,
                                 const glm::quat& orientation) {
  if (wants(id)) changed_.emplace_back(index, orientation);
}

void CompactFrameEncoder::end() {
  // Index lists are increasing. The room reports each object once per
  // frame; a removal log may name an index twice (two objects that had it).
  std::sort(removed_.begin(), removed_.end());
  removed_.erase(std::unique(removed_.begin(), removed_.end()), removed_.end());
  // Storage order is index order until deletions move objects: usually
  // nothing to sort.
  const auto by_index = [](const auto& a, const auto& b) { return a.first < b.first; };
  if (!std::is_sorted(changed_.begin(), changed_.end(), by_index)) {
    std::sort(changed_.begin(), changed_.end(), by_index);
  }

  removed_list_.clear();
  wire::IndexListWriter removed_writer(removed_list_);
  for (const core::ObjectIndex i : removed_) removed_writer.add(i);
  removed_writer.finish();

  changed_list_.clear();
  orientations_.clear();
  wire::IndexListWriter changed_writer(changed_list_);
  wire::BitWriter bits(orientations_);
  for (const auto& [index, q] : changed_) {
    changed_writer.add(index);
    wire::put_orientation(bits, q, bits_);
  }
  changed_writer.finish();
  bits.finish();

  // CompactFrame, fields in number order (as protobuf would write them).
  compact_.clear();
  wire::put_varint_field(compact_, v1::CompactFrame::kComponentBitsFieldNumber,
                         static_cast<std::uint64_t>(bits_));
  wire::put_fixed64(compact_, v1::CompactFrame::kMaxErrorDegFieldNumber, max_error_deg_);
  compact_ += entries_;
  if (!removed_list_.empty()) {
    wire::put_bytes(compact_, v1::CompactFrame::kRemovedFieldNumber, removed_list_);
  }
  if (!changed_list_.empty()) {
    wire::put_bytes(compact_, v1::CompactFrame::kChangedFieldNumber, changed_list_);
    wire::put_bytes(compact_, v1::CompactFrame::kOrientationsFieldNumber, orientations_);
  }

  frame_.clear();
  put_frame_head(frame_, room_id_, tick_, clock_.unix_nanos(server_time_), kind_);
  wire::put_bytes(frame_, v1::Frame::kCompactFieldNumber, compact_);
  bytes_.clear();
  wire::put_bytes(bytes_, v1::SubscribeResponse::kFrameFieldNumber, frame_);
}

}  // namespace rotsync::codec
