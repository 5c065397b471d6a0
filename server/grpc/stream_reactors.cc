// The streaming methods: Subscribe, Sync and PushTargets. Each reactor owns
// a FrameStream that decides when it may write and finish (frame_stream.h);
// the reactors only translate gRPC's reactions into it.
#include <memory>
#include <string>
#include <utility>

#include <grpcpp/support/proto_buffer_reader.h>

#include "server/codec/ids.h"
#include "server/codec/model_codec.h"
#include "server/grpc/frame_stream.h"
#include "server/grpc/room_streams.h"
#include "server/grpc/rotsync_service.h"

namespace rotsync::grpc_service {
namespace {

const ::grpc::Status kCancelled(::grpc::StatusCode::CANCELLED, "the client cancelled the stream");

// A request message from raw bytes. INVALID_ARGUMENT when they are not one.
template <typename Message>
absl::Status parse_raw(const ::grpc::ByteBuffer& raw, Message* out) {
  ::grpc::ByteBuffer copy(raw);  // shares the slices
  ::grpc::ProtoBufferReader reader(&copy);
  if (!out->ParseFromZeroCopyStream(&reader)) {
    return absl::InvalidArgumentError("the request is not a valid " + out->GetTypeName());
  }
  return absl::OkStatus();
}

// "message 3: <the status's message>", same code.
absl::Status in_message(const absl::Status& status, std::uint64_t index) {
  return codec::with_field(status, codec::FieldPath("message " + std::to_string(index)));
}

std::size_t max_subscribe_ids(const config::ServerConfig& c) { return c.max_objects_per_room; }

// Subscribe and Sync share the subscription: the room's streams and the
// registration with the service.
class Subscription {
 public:
  explicit Subscription(RotsyncService& service) : service_(service) {}

  // Registers `stream` for `options`; errors are the RPC's status.
  absl::Status begin(const std::shared_ptr<FrameStream>& stream,
                     const codec::SubscribeOptions& options) {
    auto hub = service_.subscribe_target(options);
    if (!hub.ok()) return hub.status();
    // The service creates every room's publisher: a RoomStreams.
    auto* streams = static_cast<RoomStreams*>((*hub)->publisher.get());
    if (!streams->add(stream, options)) {
      return absl::NotFoundError("room '" + options.room_id + "' was deleted");
    }
    hub_ = std::move(*hub);
    streams_ = streams;
    return absl::OkStatus();
  }

  void end(const FrameStream* stream) {
    if (streams_) streams_->remove(stream);
    streams_ = nullptr;
    hub_.reset();
  }

 private:
  RotsyncService& service_;
  std::shared_ptr<runtime::RoomHub> hub_;  // keeps the room's streams alive
  RoomStreams* streams_ = nullptr;
};

// What Subscribe's and Sync's reactors share: the frame writes, cancel and
// done. `Reactor` is ServerWriteReactor<ByteBuffer> or
// ServerBidiReactor<ByteBuffer, ByteBuffer>.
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
  void OnCancel() override { stream_->request_finish(kCancelled); }
  void OnDone() override {
    stream_->detach();
    subscription_.end(stream_.get());
    if (counted_) service_.close_stream(kind_, stream_.get());
    service_.rpc_finished(method_, status_);
    delete this;
  }

 protected:
  FrameReactor(RotsyncService& service, const char* kind, const char* method)
      : service_(service),
        stream_(std::make_shared<FrameStream>(this, service.deps().config.max_queued_frames,
                                              service.deps().metrics)),
        subscription_(service),
        kind_(kind),
        method_(method) {}

  // Counts the stream against --max-streams (until OnDone).
  absl::Status open() {
    if (auto s = service_.open_stream(kind_, stream_); !s.ok()) return s;
    counted_ = true;
    return absl::OkStatus();
  }

  RotsyncService& service_;
  std::shared_ptr<FrameStream> stream_;
  Subscription subscription_;

 private:
  const char* const kind_;
  const char* const method_;
  bool counted_ = false;
  ::grpc::ByteBuffer out_;  // the write in flight
  ::grpc::Status status_;
};

class SubscribeReactor final : public FrameReactor<::grpc::ServerWriteReactor<::grpc::ByteBuffer>> {
 public:
  SubscribeReactor(RotsyncService& service, const ::grpc::ByteBuffer* request)
      : FrameReactor(service, "subscribe", "Subscribe") {
    const absl::Status s = start(request);
    if (!s.ok()) stream_->request_finish(to_grpc(s));
  }

 private:
  absl::Status start(const ::grpc::ByteBuffer* request) {
    v1::SubscribeRequest req;
    if (auto s = parse_raw(*request, &req); !s.ok()) return s;
    auto options = codec::parse_subscribe(req, service_.deps().config.max_id_bytes,
                                          max_subscribe_ids(service_.deps().config));
    if (!options.ok()) return options.status();
    if (auto s = open(); !s.ok()) return s;
    return subscription_.begin(stream_, *options);
  }
};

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
      auto options = codec::parse_subscribe(req.subscribe(), service_.deps().config.max_id_bytes,
                                            max_subscribe_ids(service_.deps().config),
                                            "subscribe");
      if (!options.ok()) return in_message(options.status(), index);
      if (auto s = subscription_.begin(stream_, *options); !s.ok()) return in_message(s, index);
      room_id_ = options->room_id;
      return absl::OkStatus();
    }
    if (req.has_subscribe()) {
      return in_message(codec::invalid_argument("subscribe", "only the first message may carry it"),
                        index);
    }
    std::size_t accepted = 0;
    const absl::Status s =
        service_.apply_targets(room_id_, req.targets().targets(), "targets.targets", &accepted);
    return s.ok() ? s : in_message(s, index);
  }

  std::uint64_t messages_ = 0;  // read so far (reactions are serialised)
  std::string room_id_;
  ::grpc::ByteBuffer in_;  // the read in flight
};

class PushTargetsReactor final : public ::grpc::ServerReadReactor<v1::PushTargetsRequest>,
                                 public FrameStream::Writer {
 public:
  PushTargetsReactor(RotsyncService& service, v1::PushTargetsResponse* response)
      : service_(service),
        stream_(std::make_shared<FrameStream>(this, 1, nullptr)),
        response_(response) {
    if (auto s = service_.open_stream("push_targets", stream_); !s.ok()) {
      stream_->request_finish(to_grpc(s));
      return;
    }
    counted_ = true;
    read_next();
  }

  void start_write(const ::grpc::ByteBuffer&) override {}  // never: no frames
  void finish(const ::grpc::Status& status) override {
    status_ = status;
    response_->set_accepted_count(accepted_);
    Finish(status);
  }
  void OnReadDone(bool ok) override {
    if (!ok) {
      stream_->request_finish(::grpc::Status::OK);  // the client is done
      return;
    }
    const std::uint64_t index = messages_++;
    absl::Status s = codec::check_id(request_.room_id(), "room_id",
                                     service_.deps().config.max_id_bytes);
    std::size_t n = 0;
    if (s.ok()) s = service_.apply_targets(request_.room_id(), request_.targets(), "targets", &n);
    if (!s.ok()) {
      stream_->request_finish(to_grpc(in_message(s, index)));
      return;
    }
    accepted_ += n;
    read_next();
  }
  void OnCancel() override { stream_->request_finish(kCancelled); }
  void OnDone() override {
    stream_->detach();
    if (counted_) service_.close_stream("push_targets", stream_.get());
    service_.rpc_finished("PushTargets", status_);
    delete this;
  }

 private:
  void read_next() {
    if (!stream_->begin_op()) return;
    StartRead(&request_);
    stream_->end_op();
  }

  RotsyncService& service_;
  std::shared_ptr<FrameStream> stream_;
  v1::PushTargetsResponse* response_;
  bool counted_ = false;
  std::uint64_t messages_ = 0;
  std::uint64_t accepted_ = 0;
  v1::PushTargetsRequest request_;
  ::grpc::Status status_;
};

}  // namespace

::grpc::ServerWriteReactor<::grpc::ByteBuffer>* RotsyncService::Subscribe(
    ::grpc::CallbackServerContext* /*context*/, const ::grpc::ByteBuffer* request) {
  return new SubscribeReactor(*this, request);
}

::grpc::ServerBidiReactor<::grpc::ByteBuffer, ::grpc::ByteBuffer>* RotsyncService::Sync(
    ::grpc::CallbackServerContext* /*context*/) {
  return new SyncReactor(*this);
}

::grpc::ServerReadReactor<v1::PushTargetsRequest>* RotsyncService::PushTargets(
    ::grpc::CallbackServerContext* /*context*/, v1::PushTargetsResponse* response) {
  return new PushTargetsReactor(*this, response);
}

}  // namespace rotsync::grpc_service
