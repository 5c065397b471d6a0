// PushTargets: a client stream of targets from a high-rate producer. Each
// message is checked and applied as it arrives; a bad one ends the stream
// with its status, naming the message's index, and the targets accepted
// before it stay. The response, when the client closes its side, counts
// the targets accepted.
//
// It writes nothing, so it needs only the finish rules (CallLifecycle),
// not a FrameStream.
#include <memory>

#include "server/codec/ids.h"
#include "server/grpc/call_lifecycle.h"
#include "server/grpc/frame_reactor.h"
#include "server/grpc/raw_message.h"

namespace rotsync::grpc_service {
namespace {

class PushTargetsReactor final : public ::grpc::ServerReadReactor<::grpc::ByteBuffer>,
                                 public CallLifecycle::Finisher {
 public:
  PushTargetsReactor(RotsyncService& service, ::grpc::ByteBuffer* response)
      : service_(service), call_(std::make_shared<CallLifecycle>(this)), response_(response) {
    if (auto s = service_.open_stream("push_targets", call_); !s.ok()) {
      call_->request_finish(to_grpc(s));
      return;
    }
    counted_ = true;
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
    const std::uint64_t index = messages_++;
    const absl::Status s = handle();
    if (!s.ok()) {
      call_->request_finish(to_grpc(in_message(s, index)));
      return;
    }
    read_next();
  }
  void OnCancel() override { call_->request_finish(kClientCancelled); }
  void OnDone() override {
    call_->detach();
    if (counted_) service_.close_stream("push_targets", call_.get());
    service_.rpc_finished("PushTargets", status_);
    delete this;
  }

 private:
  absl::Status handle() {
    v1::PushTargetsRequest request;
    if (auto s = parse_raw(in_, &request); !s.ok()) return s;
    if (auto s = service_.check_id(request.room_id(), "room_id"); !s.ok()) return s;
    if (auto s = service_.apply_targets(request.room_id(), request.targets(), "targets");
        !s.ok()) {
      return s;
    }
    accepted_ += static_cast<std::uint64_t>(request.targets_size());
    return absl::OkStatus();
  }

  void read_next() {
    if (!call_->begin_op()) return;
    StartRead(&in_);
    call_->end_op();
  }

  RotsyncService& service_;
  std::shared_ptr<CallLifecycle> call_;
  ::grpc::ByteBuffer* response_;
  bool counted_ = false;
  std::uint64_t messages_ = 0;
  std::uint64_t accepted_ = 0;
  ::grpc::ByteBuffer in_;  // the read in flight
  ::grpc::Status status_;
};

}  // namespace

::grpc::ServerReadReactor<::grpc::ByteBuffer>* RotsyncService::PushTargets(
    ::grpc::CallbackServerContext* /*context*/, ::grpc::ByteBuffer* response) {
  return new PushTargetsReactor(*this, response);
}

}  // namespace rotsync::grpc_service
