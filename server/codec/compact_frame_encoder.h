// CompactFrameEncoder: frames for COMPACT subscriptions (rotsync.v1
// CompactFrame): objects by their room index, orientations quantised as
// smallest-three at the subscription's precision, index lists run-coded.
// About 4 bytes per changed object at the default 0.3 degrees (10 bits),
// against about 33 for PROTO.
//
// Within a frame the room reports objects in its storage order; the frame
// lists them by increasing index (sorted at end()). Index table entries
// are written as the room reports them (indexed()): for the objects
// created since the previous tick, and for every object of a snapshot or a
// catch-up.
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

class CompactFrameEncoder final : public SinkFrameWriter {
 public:
  // `object_ids`: sorted and unique, empty for all; `component_bits` in
  // [wire::kMinComponentBits, wire::kMaxComponentBits].
  CompactFrameEncoder(std::string room_id, std::vector<std::string> object_ids,
                      int component_bits, WallClock clock);

  void set_kind(v1::FrameKind kind) noexcept override { kind_ = kind; }
  void begin(core::Tick tick, core::Nanos server_time) override;
  void removed(std::string_view id, core::ObjectIndex index) override;
  void indexed(core::ObjectIndex index, std::string_view id) override;
  void object(std::string_view id, core::ObjectIndex index, const glm::quat& orientation) override;
  void end() override;

  std::string_view bytes() const noexcept override { return bytes_; }
  core::Tick tick() const noexcept override { return tick_; }
  std::size_t object_count() const noexcept override { return changed_.size(); }
  std::size_t removed_count() const noexcept override { return removed_.size(); }
  int component_bits() const noexcept { return bits_; }

 private:
  bool wants(std::string_view id) const;

  const std::string room_id_;
  const std::vector<std::string> object_ids_;
  const int bits_;
  const double max_error_deg_;
  const WallClock clock_;
  v1::FrameKind kind_ = v1::FRAME_KIND_DELTA;
  core::Tick tick_ = 0;
  core::Nanos server_time_{0};
  // This frame so far (capacity kept across frames).
  std::vector<core::ObjectIndex> removed_;
  std::string entries_;  // CompactIndexEntry fields, written as reported
  std::vector<std::pair<core::ObjectIndex, glm::quat>> changed_;
  std::string removed_list_, changed_list_, orientations_, compact_, frame_, entry_;
  std::string bytes_;
};

}  // namespace rotsync::codec
