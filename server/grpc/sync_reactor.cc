// Sync: a game client's bidirectional stream. Its first message subscribes
// (as Subscribe); the others push targets (as PushTargets: each checked as
// a SetTarget, paced by the caller's target rate) or refresh the stream's
// token; a bad one ends the stream with its status, naming the message's
// index.
#include <memory>

#include "server/grpc/frame_reactor.h"
#include "server/grpc/raw_message.h"
#include "server/grpc/resume_timer.h"
#include "server/grpc/stream_pacer.h"

namespace rotsync::grpc_service {
namespace {

class SyncReactor final
    : public FrameReactor<::grpc::ServerBidiReactor<::grpc::ByteBuffer, ::grpc::ByteBuffer>> {
 public:
  SyncReactor(RotsyncService& service, const ::grpc::CallbackServerContext& context)
      : FrameReactor(service, "sync", "Sync"),
        pacer_(service.deps().config.limit_stream_throttle) {
    if (auto s = open(context, auth::Action::kSync); !s.ok()) {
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
    index_ = messages_++;
    handle();
  }

 private:
  void read_next() {
    if (!stream_->begin_op()) return;  // finishing: no more reads
    StartRead(&in_);
    stream_->end_op();
  }

  void fail(const absl::Status& s) { stream_->request_finish(to_grpc(in_message(s, index_))); }

  // The message in in_; reads the next one unless it waits or fails.
  void handle() {
    if (auto s = parse_raw(in_, &req_); !s.ok()) return fail(s);
    if (index_ == 0) {
      if (!req_.has_subscribe()) {
        return fail(absl::InvalidArgumentError("the first message must carry subscribe"));
      }
      const config::ServerConfig& config = service_.deps().config;
      auto options = codec::parse_subscribe(req_.subscribe(), config.max_id_bytes,
                                            config.max_objects_per_room, "subscribe");
      if (!options.ok()) return fail(options.status());
      if (auto s = service_.gate().authorize_room(caller_.caller(), options->room_id); !s.ok()) {
        return fail(s);
      }
      if (auto s = subscription_.begin(stream_, *options, caller_.caller()); !s.ok()) {
        return fail(s);
      }
      room_id_ = options->room_id;
      return read_next();
    }
    switch (req_.kind_case()) {
      case v1::SyncRequest::kSubscribe:
        return fail(codec::invalid_argument("subscribe", "only the first message may carry it"));
      case v1::SyncRequest::kBearerToken: {
        auto next = service_.gate().refresh(caller_.caller(), req_.bearer_token(), room_id_);
        if (!next.ok()) return fail(next.status());
        caller_.replace(std::move(*next));
        return read_next();
      }
      case v1::SyncRequest::kTargets:
        return push();
      case v1::SyncRequest::KIND_NOT_SET:
        return fail(codec::invalid_argument(
            "", "the message carries nothing: set subscribe, targets or bearer_token"));
    }
  }

  // The targets of req_, once the caller's rate allows them.
  void push(bool retry = false) {
    const auto& targets = req_.targets().targets();
    const StreamPacer::Decision d = pacer_.admit(service_.gate(), caller_.caller(),
                                                 static_cast<std::size_t>(targets.size()), retry);
    if (d.what == StreamPacer::Decision::What::kEnd) return fail(d.status);
    if (d.what == StreamPacer::Decision::What::kWait) return wait_until(d.resume_at);
    if (auto s = service_.apply_targets(caller_.caller(), room_id_, targets, "targets.targets");
        !s.ok()) {
      return fail(s);
    }
    read_next();
  }

  // No read is pending while the stream waits: the client's writes back up
  // (HTTP/2 flow control) until the timer tries the message again.
  void wait_until(std::chrono::system_clock::time_point at) {
    resume_.arm(at, stream_, [this] { push(/*retry=*/true); });
  }

  std::uint64_t messages_ = 0;  // read so far (reactions are serialised)
  std::uint64_t index_ = 0;     // of the message being handled
  std::string room_id_;
  ::grpc::ByteBuffer in_;  // the read in flight
  v1::SyncRequest req_;    // the message being handled (kept while it waits)
  StreamPacer pacer_;
  ResumeTimer resume_;
};

}  // namespace

::grpc::ServerBidiReactor<::grpc::ByteBuffer, ::grpc::ByteBuffer>* RotsyncService::Sync(
    ::grpc::CallbackServerContext* context) {
  return new SyncReactor(*this, *context);
}

}  // namespace rotsync::grpc_service
