// What the Subscribe and Sync reactors share: their subscription to a
// room's frames, and the frame writes, cancel and done of a reactor whose
// FrameStream decides when it may write and finish (frame_stream.h).
// Internal to server/grpc.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "server/codec/field_path.h"
#include "server/codec/model_codec.h"
#include "server/grpc/frame_stream.h"
#include "server/grpc/rooms.h"
#include "server/grpc/rotsync_service.h"
#include "server/grpc/stream_caller.h"

namespace rotsync::grpc_service {

inline const ::grpc::Status kClientCancelled(::grpc::StatusCode::CANCELLED,
                                             "the client cancelled the stream");

// "message 3: <the status's message>", same code: a stream message's fault.
absl::Status in_message(const absl::Status& status, std::uint64_t index);

// A stream's subscription to one room's frames.
class Subscription {
 public:
  explicit Subscription(RotsyncService& service) : service_(service) {}

  // Registers `stream` for `options` (already parsed), its frames charged
  // to `caller`'s update budget; errors are the RPC's status.
  absl::Status begin(const std::shared_ptr<FrameStream>& stream,
                     const codec::SubscribeOptions& options, const Caller& caller);
  void end(const FrameStream* stream);

 private:
  RotsyncService& service_;
  Rooms::Room room_;  // keeps the room's streams alive while subscribed
};

// `Reactor` is ServerWriteReactor<ByteBuffer> (Subscribe) or
// ServerBidiReactor<ByteBuffer, ByteBuffer> (Sync).
template <typename Reactor>
class FrameReactor : public Reactor, public FrameStream::Writer {
 public:
  void start_write(const ::grpc::ByteBuffer& bytes) override {
    out_ = bytes;
    this->StartWrite(&out_);
  }
  void finish(const ::grpc::Status& status) override {
    status_ = status;
    this->Finish(status);
  }
  void OnWriteDone(bool ok) override { stream_->on_write_done(ok); }
  void OnCancel() override { stream_->request_finish(kClientCancelled); }
  void OnDone() override {
    stream_->detach();
    subscription_.end(stream_.get());
    service_.rpc_finished(method_, status_);
    delete this;  // the caller's counts go with it (StreamCaller)
  }

 protected:
  FrameReactor(RotsyncService& service, const char* kind, const char* method)
      : service_(service),
        stream_(std::make_shared<FrameStream>(this, service.deps().config.max_queued_frames,
                                              service.deps().metrics)),
        subscription_(service),
        caller_(service, kind),
        method_(method) {}

  // Admits the caller for `action` and counts the stream (until OnDone).
  absl::Status open(const ::grpc::ServerContextBase& context, auth::Action action) {
    return caller_.open(context, action, method_, stream_);
  }

  RotsyncService& service_;
  std::shared_ptr<FrameStream> stream_;
  Subscription subscription_;
  StreamCaller caller_;  // declared after stream_: destroyed before it

 private:
  const char* const method_;
  ::grpc::ByteBuffer out_;  // the write in flight
  ::grpc::Status status_;
};

}  // namespace rotsync::grpc_service
