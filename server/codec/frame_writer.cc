#include "server/codec/frame_writer.h"

#include <algorithm>
#include <functional>

#include "server/codec/compact_frame_encoder.h"
#include "server/codec/frame_encoder.h"

namespace rotsync::codec {

bool subscribed(const std::vector<std::string>& object_ids, std::string_view id) {
  return object_ids.empty() ||
         std::binary_search(object_ids.begin(), object_ids.end(), id, std::less<>());
}

std::unique_ptr<FrameWriter> make_frame_writer(std::string room_id,
                                               const SubscribeOptions& options,
                                               WallClock clock) {
  switch (options.encoding) {
    case SubscribeOptions::Encoding::kCompact:
      return std::make_unique<CompactFrameEncoder>(std::move(room_id), options.object_ids,
                                                   options.component_bits, clock);
    case SubscribeOptions::Encoding::kProto:
      break;
  }
  return std::make_unique<FrameEncoder>(std::move(room_id), options.object_ids, options.euler,
                                        clock);
}

}  // namespace rotsync::codec
