// Sync: a game client's bidirectional stream. Its first message subscribes
// (as Subscribe); the others push targets (as PushTargets), each checked
// and applied as it arrives; a bad one ends the stream with its status,
// naming the message's index.
#include "server/grpc/frame_reactor.h"
#include "server/grpc/raw_message.h"

namespace rotsync::grpc_service {
namespace {

class SyncReactor final
    : public FrameReactor<::grpc::ServerBidiReactor<::grpc::ByteBuffer, ::grpc::ByteBuffer>> {
 public:
  explicit SyncReactor(RotsyncService& service) : FrameReactor(service, "sync", "Sync") {
    if (auto s = open(); !s.ok()) {
      stream_->request_finish(to_grpc(s));
      return;
    }
    read_next();
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      // The client closed its side (or went away): the stream is over.
      stream_->request_finish(::grpc::Status::OK);
      return;
    }
    const absl::Status s = handle(messages_++);
    if (!s.ok()) {
      stream_->request_finish(to_grpc(s));
      return;
    }
    read_next();
  }

 private:
  void read_next() {
    if (!stream_->begin_op()) return;  // finishing: no more reads
    StartRead(&in_);
    stream_->end_op();
  }

  absl::Status handle(std::uint64_t index) {
    v1::SyncRequest req;
    if (auto s = parse_raw(in_, &req); !s.ok()) return in_message(s, index);
    if (index == 0) {
      if (!req.has_subscribe()) {
        return in_message(absl::InvalidArgumentError("the first message must carry subscribe"),
                          index);
      }
      const config::ServerConfig& config = service_.deps().config;
      auto options = codec::parse_subscribe(req.subscribe(), config.max_id_bytes,
                                            config.max_objects_per_room, "subscribe");
      if (!options.ok()) return in_message(options.status(), index);
      if (auto s = subscription_.begin(stream_, *options); !s.ok()) return in_message(s, index);
      room_id_ = options->room_id;
      return absl::OkStatus();
    }
    if (req.has_subscribe()) {
      return in_message(codec::invalid_argument("subscribe", "only the first message may carry it"),
                        index);
    }
    const absl::Status s =
        service_.apply_targets(room_id_, req.targets().targets(), "targets.targets");
    return s.ok() ? s : in_message(s, index);
  }

  std::uint64_t messages_ = 0;  // read so far (reactions are serialised)
  std::string room_id_;
  ::grpc::ByteBuffer in_;  // the read in flight
};

}  // namespace

::grpc::ServerBidiReactor<::grpc::ByteBuffer, ::grpc::ByteBuffer>* RotsyncService::Sync(
    ::grpc::CallbackServerContext* /*context*/) {
  return new SyncReactor(*this);
}

}  // namespace rotsync::grpc_service
