#include "server/codec/frame_writer.h"

#include <algorithm>
#include <functional>

#include "server/codec/compact_frame_encoder.h"
#include "server/codec/frame_encoder.h"
#include "server/codec/segments_frame_encoder.h"

namespace rotsync::codec {

bool SinkFrameWriter::write_since(const core::Room& room, core::Tick since, bool /*regular*/) {
  return room.changes_since(since, *this);
}

void SinkFrameWriter::write_snapshot(const core::Room& room) { room.snapshot(*this); }

bool subscribed(const std::vector<std::string>& object_ids, std::string_view id) {
  return object_ids.empty() ||
         std::binary_search(object_ids.begin(), object_ids.end(), id, std::less<>());
}

std::unique_ptr<FrameWriter> make_frame_writer(std::string room_id,
                                               const SubscribeOptions& options,
                                               const WriterSettings& settings) {
  switch (options.encoding) {
    case SubscribeOptions::Encoding::kCompact:
      return std::make_unique<CompactFrameEncoder>(std::move(room_id), options.object_ids,
                                                   options.component_bits, settings.clock);
    case SubscribeOptions::Encoding::kSegments:
      return std::make_unique<SegmentsFrameEncoder>(
          std::move(room_id), options.object_ids, options.component_bits, settings.clock,
          settings.keyframe_ticks, options.frame_interval_ticks);
    case SubscribeOptions::Encoding::kProto:
      break;
  }
  return std::make_unique<FrameEncoder>(std::move(room_id), options.object_ids, options.euler,
                                        settings.clock);
}

}  // namespace rotsync::codec
