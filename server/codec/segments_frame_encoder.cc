#include "server/codec/segments_frame_encoder.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "rotsync/wire/compact.h"
#include "rotsync/wire/protobuf_writer.h"
#include "rotsync/wire/segments.h"
#include "server/codec/frame_head.h"

namespace rotsync::codec {
namespace {

// Keyframe batches per keyframe period: fewer, larger batches cost fewer
// frames in a quiet room; more, smaller ones spread the bytes.
constexpr core::Tick kKeyframeBatches = 16;

template <typename Pairs>
void sort_by_index(Pairs& v) {
  const auto by_index = [](const auto& a, const auto& b) { return a.first < b.first; };
  if (!std::is_sorted(v.begin(), v.end(), by_index)) std::sort(v.begin(), v.end(), by_index);
}

}  // namespace

SegmentsFrameEncoder::SegmentsFrameEncoder(std::string room_id,
                                           std::vector<std::string> object_ids,
                                           int component_bits, WallClock clock,
                                           core::Tick keyframe_ticks,
                                           core::Tick frame_interval_ticks)
    : room_id_(std::move(room_id)),
      object_ids_(std::move(object_ids)),
      bits_(component_bits),
      max_error_deg_(wire::segments_max_error_deg(component_bits)),
      clock_(clock),
      keyframe_ticks_(keyframe_ticks),
      keyframe_stride_(std::max<core::Tick>(
          {1, frame_interval_ticks, keyframe_ticks / kKeyframeBatches})) {
  assert(bits_ == wire::kFloatComponentBits ||
         (bits_ >= wire::kMinComponentBits && bits_ <= wire::kMaxComponentBits));
}

bool SegmentsFrameEncoder::write_since(const core::Room& room, core::Tick since, bool regular) {
  const core::Tick now = room.last_tick();
  if (!regular || keyframe_ticks_ == 0 || now < last_keyframes_ + keyframe_stride_) {
    return room.motions_since(since, *this);
  }
  // The objects this batch's share of the period owes: every object once
  // per keyframe_ticks, rounded up.
  const core::Tick elapsed = last_keyframes_ == 0 ? keyframe_stride_ : now - last_keyframes_;
  const auto n = static_cast<core::Tick>(room.object_count());
  cursor_.count = static_cast<std::size_t>(
      std::min(n, (n * elapsed + keyframe_ticks_ - 1) / keyframe_ticks_));
  if (!room.motions_since(since, *this, &cursor_)) return false;
  last_keyframes_ = now;
  return true;
}

void SegmentsFrameEncoder::write_snapshot(const core::Room& room) { room.motion_snapshot(*this); }

void SegmentsFrameEncoder::begin(core::Tick tick, core::Nanos server_time) {
  tick_ = tick;
  server_time_ = server_time;
  removed_.clear();
  entries_.clear();
  rests_.clear();
  turns_.clear();
}

void SegmentsFrameEncoder::removed(std::string_view id, core::ObjectIndex index) {
  if (wants(id)) removed_.push_back(index);
}

void SegmentsFrameEncoder::indexed(core::ObjectIndex index, std::string_view id) {
  if (!wants(id)) return;
  put_index_entry(entries_, v1::SegmentsFrame::kIndexEntriesFieldNumber, index, id, entry_);
}

void SegmentsFrameEncoder::motion(std::string_view id, core::ObjectIndex index,
                                  const core::Motion& motion) {
  if (!wants(id)) return;
  if (motion.turning) {
    turns_.emplace_back(index, motion);
  } else {
    rests_.emplace_back(index, motion.orientation);
  }
}

void SegmentsFrameEncoder::end() {
  std::sort(removed_.begin(), removed_.end());
  removed_.erase(std::unique(removed_.begin(), removed_.end()), removed_.end());
  sort_by_index(rests_);
  sort_by_index(turns_);

  segments_.clear();
  wire::put_varint_field(segments_, v1::SegmentsFrame::kComponentBitsFieldNumber,
                         static_cast<std::uint64_t>(bits_));
  wire::put_fixed64(segments_, v1::SegmentsFrame::kMaxErrorDegFieldNumber, max_error_deg_);
  segments_ += entries_;

  if (!removed_.empty()) {
    list_.clear();
    wire::IndexListWriter w(list_);
    for (const core::ObjectIndex i : removed_) w.add(i);
    w.finish();
    wire::put_bytes(segments_, v1::SegmentsFrame::kRemovedFieldNumber, list_);
  }

  if (!rests_.empty()) {
    list_.clear();
    orientations_.clear();
    wire::IndexListWriter w(list_);
    wire::BitWriter bits(orientations_);
    for (const auto& [index, q] : rests_) {
      w.add(index);
      wire::put_segment_orientation(bits, q, bits_);
    }
    w.finish();
    bits.finish();
    wire::put_bytes(segments_, v1::SegmentsFrame::kRestedFieldNumber, list_);
    wire::put_bytes(segments_, v1::SegmentsFrame::kRestOrientationsFieldNumber, orientations_);
  }

  if (!turns_.empty()) {
    list_.clear();
    orientations_.clear();
    records_.clear();
    wire::IndexListWriter w(list_);
    wire::BitWriter bits(orientations_);
    const bool floats = bits_ == wire::kFloatComponentBits;
    for (const auto& [index, m] : turns_) {
      w.add(index);
      wire::put_segment_orientation(bits, m.start, bits_);
      wire::put_segment_orientation(bits, m.target, bits_);
      // Smallest-three sends each of start and target with the sign that
      // makes its largest component positive: the reader needs to know
      // whether the two signs differ, or a turn near 180 degrees could go
      // the other way round.
      const bool negate = !floats && wire::smallest_three_sign(m.start) !=
                                         wire::smallest_three_sign(m.target);
      const auto step_now = static_cast<std::uint64_t>(static_cast<std::int64_t>(tick_) - m.origin);
      wire::put_turn_record(records_, {step_now, static_cast<std::uint32_t>(m.steps),
                                       negate, static_cast<float>(m.fraction_per_step)});
    }
    w.finish();
    bits.finish();
    wire::put_bytes(segments_, v1::SegmentsFrame::kTurningFieldNumber, list_);
    wire::put_bytes(segments_, v1::SegmentsFrame::kTurnsFieldNumber, records_);
    wire::put_bytes(segments_, v1::SegmentsFrame::kTurnOrientationsFieldNumber, orientations_);
  }

  frame_.clear();
  put_frame_head(frame_, room_id_, tick_, clock_.unix_nanos(server_time_), kind_);
  wire::put_bytes(frame_, v1::Frame::kSegmentsFieldNumber, segments_);
  bytes_.clear();
  wire::put_bytes(bytes_, v1::SubscribeResponse::kFrameFieldNumber, frame_);
}

}  // namespace rotsync::codec
