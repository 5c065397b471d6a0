// SegmentsFrameEncoder: frames for SEGMENTS subscriptions (rotsync.v1
// SegmentsFrame): each object's motion (at rest, or a turn a client
// evaluates tick by tick) when it changes, objects by room index as in
// COMPACT. A turn costs about 15 bytes once (at the default 0.3 degrees:
// 11-bit start and target), however many ticks it lasts; objects at rest
// and turns under way cost nothing.
//
// Frames are drawn from the room (Room::motions_since / motion_snapshot):
// there is no per-tick sink. Regular frames (a stream's frame of its tick)
// also carry keyframes: the motions of objects that did not change, taken
// in turn, in batches at most every keyframe_ticks / 16 ticks (and frame
// interval), so that every object's motion is sent again within about
// keyframe_ticks ticks.
//
// As FrameWriter: the tick thread only.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/codec/frame_writer.h"

namespace rotsync::codec {

class SegmentsFrameEncoder final : public FrameWriter, private core::MotionSink {
 public:
  // `object_ids`: sorted and unique, empty for all; `component_bits` in
  // [wire::kMinComponentBits, wire::kMaxComponentBits] or
  // wire::kFloatComponentBits; keyframe_ticks 0 for none.
  SegmentsFrameEncoder(std::string room_id, std::vector<std::string> object_ids,
                       int component_bits, WallClock clock, core::Tick keyframe_ticks,
                       core::Tick frame_interval_ticks);

  void set_kind(v1::FrameKind kind) noexcept override { kind_ = kind; }
  core::FrameSink* tick_sink() noexcept override { return nullptr; }
  bool write_since(const core::Room& room, core::Tick since, bool regular) override;
  void write_snapshot(const core::Room& room) override;

  std::string_view bytes() const noexcept override { return bytes_; }
  core::Tick tick() const noexcept override { return tick_; }
  std::size_t object_count() const noexcept override { return rests_.size() + turns_.size(); }
  std::size_t removed_count() const noexcept override { return removed_.size(); }
  int component_bits() const noexcept { return bits_; }

 private:
  // core::MotionSink
  void begin(core::Tick tick, core::Nanos server_time) override;
  void removed(std::string_view id, core::ObjectIndex index) override;
  void indexed(core::ObjectIndex index, std::string_view id) override;
  void motion(std::string_view id, core::ObjectIndex index, const core::Motion& motion) override;
  void end() override;

  bool wants(std::string_view id) const { return subscribed(object_ids_, id); }

  const std::string room_id_;
  const std::vector<std::string> object_ids_;
  const int bits_;
  const double max_error_deg_;
  const WallClock clock_;
  const core::Tick keyframe_ticks_;
  const core::Tick keyframe_stride_;  // ticks between keyframe batches
  v1::FrameKind kind_ = v1::FRAME_KIND_DELTA;
  core::KeyframeCursor cursor_;
  core::Tick last_keyframes_ = 0;  // tick of the last batch (0: none yet)
  core::Tick tick_ = 0;
  core::Nanos server_time_{0};
  // This frame so far (capacity kept across frames).
  std::vector<core::ObjectIndex> removed_;
  std::string entries_;
  std::vector<std::pair<core::ObjectIndex, glm::quat>> rests_;
  std::vector<std::pair<core::ObjectIndex, core::Motion>> turns_;
  std::string list_, orientations_, records_, segments_, frame_, entry_;
  std::string bytes_;
};

}  // namespace rotsync::codec
