#include "server/grpc/frame_reactor.h"

#include <string>
#include <utility>

namespace rotsync::grpc_service {

absl::Status in_message(const absl::Status& status, std::uint64_t index) {
  return codec::with_field(status, codec::FieldPath("message " + std::to_string(index)));
}

absl::Status Subscription::begin(const std::shared_ptr<FrameStream>& stream,
                                 const codec::SubscribeOptions& options, const Caller& caller) {
  auto room = service_.subscription_room(options);
  if (!room.ok()) return room.status();
  if (!room->streams->add(stream, options, caller.client)) {
    return absl::NotFoundError("room '" + options.room_id + "' was deleted");
  }
  room_ = std::move(*room);
  return absl::OkStatus();
}

void Subscription::end(const FrameStream* stream) {
  if (room_.streams) room_.streams->remove(stream);
  room_ = {};
}

}  // namespace rotsync::grpc_service
