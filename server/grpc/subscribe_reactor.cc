// Subscribe: a room's frames on a server stream (frame_reactor.h).
#include "server/grpc/frame_reactor.h"
#include "server/grpc/raw_message.h"

namespace rotsync::grpc_service {
namespace {

class SubscribeReactor final : public FrameReactor<::grpc::ServerWriteReactor<::grpc::ByteBuffer>> {
 public:
  SubscribeReactor(RotsyncService& service, const ::grpc::CallbackServerContext& context,
                   const ::grpc::ByteBuffer* request)
      : FrameReactor(service, "subscribe", "Subscribe") {
    const absl::Status s = start(context, request);
    if (!s.ok()) stream_->request_finish(to_grpc(s));
  }

 private:
  absl::Status start(const ::grpc::CallbackServerContext& context,
                     const ::grpc::ByteBuffer* request) {
    if (auto s = open(context, auth::Action::kSubscribe); !s.ok()) return s;
    v1::SubscribeRequest req;
    if (auto s = parse_raw(*request, &req); !s.ok()) return s;
    const config::ServerConfig& config = service_.deps().config;
    auto options = codec::parse_subscribe(req, config.max_id_bytes, config.max_objects_per_room);
    if (!options.ok()) return options.status();
    if (auto s = service_.gate().authorize_room(caller_.caller(), options->room_id); !s.ok()) {
      return s;
    }
    return subscription_.begin(stream_, *options, caller_.caller());
  }
};

}  // namespace

::grpc::ServerWriteReactor<::grpc::ByteBuffer>* RotsyncService::Subscribe(
    ::grpc::CallbackServerContext* context, const ::grpc::ByteBuffer* request) {
  return new SubscribeReactor(*this, *context, request);
}

}  // namespace rotsync::grpc_service
