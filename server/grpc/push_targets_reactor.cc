// PushTargets: a client stream of targets from a high-rate producer. Each
// message is checked (as a BatchSetTargets) and applied as it arrives,
// paced by the caller's target rate (stream_pacer.h); a bad one ends the
// stream with its status, naming the message's index, and the targets
// accepted before it stay. The response, when the client closes its side,
// counts the targets accepted.
//
// It writes nothing, so it needs only the finish rules (CallLifecycle),
// not a FrameStream.
#include <memory>

#include "server/codec/ids.h"
#include "server/grpc/call_lifecycle.h"
#include "server/grpc/frame_reactor.h"
#include "server/grpc/raw_message.h"
#include "server/grpc/stream_caller.h"
#include "server/grpc/resume_timer.h"
#include "server/grpc/stream_pacer.h"

namespace rotsync::grpc_service {
namespace {

class PushTargetsReactor final : public ::grpc::ServerReadReactor<::grpc::ByteBuffer>,
                                 public CallLifecycle::Finisher {
 public:
  PushTargetsReactor(RotsyncService& service, const ::grpc::CallbackServerContext& context,
                     ::grpc::ByteBuffer* response)
      : service_(service),
        call_(std::make_shared<CallLifecycle>(this)),
        caller_(service, "push_targets"),
        pacer_(service.deps().config.limit_stream_throttle),
        response_(response) {
    if (auto s = caller_.open(context, auth::Action::kSetTargets, "PushTargets", call_); !s.ok()) {
      call_->request_finish(to_grpc(s));
      return;
    }
    read_next();
  }

  void finish(const ::grpc::Status& status) override {
    status_ = status;
    v1::PushTargetsResponse response;
    response.set_accepted_count(accepted_);
    if (status.ok()) {
      if (absl::Status s = serialize_raw(response, response_); !s.ok()) status_ = to_grpc(s);
    }
    Finish(status_);
  }
  void OnReadDone(bool ok) override {
    if (!ok) {
      call_->request_finish(::grpc::Status::OK);  // the client is done
      return;
    }
    index_ = messages_++;
    if (absl::Status s = parse(); !s.ok()) return fail(s);
    push();
  }
  void OnCancel() override { call_->request_finish(kClientCancelled); }
  void OnDone() override {
    call_->detach();
    service_.rpc_finished("PushTargets", status_);
    delete this;
  }

 private:
  void fail(const absl::Status& s) { call_->request_finish(to_grpc(in_message(s, index_))); }

  absl::Status parse() {
    if (auto s = parse_raw(in_, &request_); !s.ok()) return s;
    if (auto s = service_.check_id(request_.room_id(), "room_id"); !s.ok()) return s;
    return service_.gate().authorize_room(caller_.caller(), request_.room_id());
  }

  // The targets of request_, once the caller's rate allows them.
  void push(bool retry = false) {
    const StreamPacer::Decision d =
        pacer_.admit(service_.gate(), caller_.caller(),
                     static_cast<std::size_t>(request_.targets_size()), retry);
    if (d.what == StreamPacer::Decision::What::kEnd) return fail(d.status);
    if (d.what == StreamPacer::Decision::What::kWait) return wait_until(d.resume_at);
    if (auto s = service_.apply_targets(caller_.caller(), request_.room_id(), request_.targets(),
                                        "targets");
        !s.ok()) {
      return fail(s);
    }
    accepted_ += static_cast<std::uint64_t>(request_.targets_size());
    read_next();
  }

  // No read is pending while the stream waits: the client's writes back up
  // (HTTP/2 flow control) until the timer tries the message again.
  void wait_until(std::chrono::system_clock::time_point at) {
    resume_.arm(at, call_, [this] { push(/*retry=*/true); });
  }

  void read_next() {
    if (!call_->begin_op()) return;
    StartRead(&in_);
    call_->end_op();
  }

  RotsyncService& service_;
  std::shared_ptr<CallLifecycle> call_;
  StreamCaller caller_;  // declared after call_: destroyed before it
  StreamPacer pacer_;
  ::grpc::ByteBuffer* response_;
  std::uint64_t messages_ = 0;
  std::uint64_t index_ = 0;
  std::uint64_t accepted_ = 0;
  ::grpc::ByteBuffer in_;  // the read in flight
  v1::PushTargetsRequest request_;  // the message being handled (kept while it waits)
  ::grpc::Status status_;
  ResumeTimer resume_;
};

}  // namespace

::grpc::ServerReadReactor<::grpc::ByteBuffer>* RotsyncService::PushTargets(
    ::grpc::CallbackServerContext* context, ::grpc::ByteBuffer* response) {
  return new PushTargetsReactor(*this, *context, response);
}

}  // namespace rotsync::grpc_service
