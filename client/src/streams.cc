#include "rotsync/client/streams.h"

#include <string.h>

#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>

#include <grpcpp/client_context.h>
#include <grpcpp/support/sync_stream.h>

#include "compact_decoder.h"
#include "segments_decoder.h"
#include "connection.h"
#include "convert.h"
#include "rotsync/client/client.h"

namespace rotsync::client {
namespace {

using internal::Connection;
using internal::from_proto;
using internal::to_absl;

v1::SubscribeRequest subscribe_request(std::string room_id,
                                       SubscribeOptions options) {
  v1::SubscribeRequest request;
  request.set_room_id(std::move(room_id));
  for (std::string& id : options.object_ids) {
    request.add_object_ids(std::move(id));
  }
  request.set_euler_sequence(std::move(options.euler_sequence));
  request.set_frame_interval_ticks(options.frame_interval_ticks);
  switch (options.encoding) {
    case FrameEncoding::kProto:
      break;  // the default: unspecified
    case FrameEncoding::kCompact:
      request.set_encoding(v1::FRAME_ENCODING_COMPACT);
      request.set_max_error_deg(options.max_error_deg);
      break;
    case FrameEncoding::kSegments:
      request.set_encoding(v1::FRAME_ENCODING_SEGMENTS);
      request.set_max_error_deg(options.max_error_deg);
      break;
  }
  if (options.resume_from_tick != 0) {
    request.set_resume_from_tick(options.resume_from_tick);
    internal::to_proto(options.resume_tick_time, request.mutable_resume_tick_time());
  }
  return request;
}

// What the library refuses before any call: a COMPACT or SEGMENTS resume
// without the index table that its first frame needs.
absl::Status check(const SubscribeOptions& options) {
  const bool indexed = options.encoding == FrameEncoding::kCompact ||
                       options.encoding == FrameEncoding::kSegments;
  if (indexed && options.resume_from_tick != 0 && !options.resume_compact_table) {
    return absl::InvalidArgumentError(
        "resume_compact_table: required to resume a COMPACT or SEGMENTS stream (the previous "
        "stream's compact_table()), got none");
  }
  if (options.resume_compact_table && (!indexed || options.resume_from_tick == 0)) {
    return absl::InvalidArgumentError(
        "resume_compact_table: only for a COMPACT or SEGMENTS stream that resumes "
        "(resume_from_tick)");
  }
  return absl::OkStatus();
}

}  // namespace

namespace internal {

// A stream's decoder: the index table of its encoding (COMPACT or
// SEGMENTS; PROTO frames need none).
struct StreamDecoder {
  bool segments = false;
  internal::CompactDecoder compact;
  internal::SegmentsDecoder segmented;

  explicit StreamDecoder(const SubscribeOptions& options)
      : segments(options.encoding == FrameEncoding::kSegments) {
    if (!options.resume_compact_table) return;
    if (segments) {
      segmented = internal::SegmentsDecoder(options.resume_compact_table->ids);
    } else {
      compact = internal::CompactDecoder(options.resume_compact_table->ids);
    }
  }
  CompactIndexTable table() const { return {segments ? segmented.table() : compact.table()}; }

  // A frame as the caller sees it: COMPACT and SEGMENTS frames decoded by
  // the stream's table. A frame that cannot be decoded ends the stream
  // (`error`).
  std::optional<Frame> decode(const v1::Frame& message, absl::Status& error) {
    Frame frame = from_proto(message);
    absl::Status s;
    if (message.has_compact()) {
      frame.encoding = FrameEncoding::kCompact;
      s = compact.apply(message, frame);
    } else if (message.has_segments()) {
      frame.encoding = FrameEncoding::kSegments;
      s = segmented.apply(message, frame);
    }
    if (!s.ok()) {
      error = std::move(s);
      return std::nullopt;
    }
    return frame;
  }
};


}  // namespace internal

// --- Subscription ---------------------------------------------------------

// Member order matters: the reader goes before the context it uses, and
// both before the channel (connection) they were made on.
struct Subscription::Impl {
  std::shared_ptr<const Connection> connection;
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReader<v1::SubscribeResponse>> reader;
  internal::StreamDecoder compact;
  bool ended = false;
  absl::Status status;

  Impl(std::shared_ptr<const Connection> c, const v1::SubscribeRequest& request,
       absl::Status precheck, internal::StreamDecoder decoder)
      : connection(std::move(c)), compact(std::move(decoder)) {
    if (!precheck.ok()) {
      ended = true;
      status = std::move(precheck);
      return;
    }
    if (absl::Status s = connection->prepare_stream(context); !s.ok()) {
      // No call: the stream is over before it began.
      ended = true;
      status = std::move(s);
      return;
    }
    reader = connection->stub->Subscribe(&context, request);
  }

  ~Impl() {
    if (ended) return;
    // gRPC requires Finish() before the reader goes away, and Finish()
    // requires the messages to be read; cancelling makes that quick.
    context.TryCancel();
    v1::SubscribeResponse ignored;
    while (reader->Read(&ignored)) {
    }
    reader->Finish();
  }

  std::optional<Frame> next() {
    if (ended) return std::nullopt;
    v1::SubscribeResponse response;
    if (reader->Read(&response)) {
      absl::Status error;
      if (auto frame = compact.decode(response.frame(), error)) return frame;
      // Undecodable: end the call, and say why rather than how it ended.
      context.TryCancel();
      while (reader->Read(&response)) {
      }
      reader->Finish();
      ended = true;
      status = std::move(error);
      return std::nullopt;
    }
    ended = true;
    status = to_absl(reader->Finish());
    return std::nullopt;
  }
};

Subscription::Subscription(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
Subscription::Subscription(Subscription&&) noexcept = default;
Subscription& Subscription::operator=(Subscription&&) noexcept = default;
Subscription::~Subscription() = default;

std::optional<Frame> Subscription::next() { return impl_->next(); }
absl::Status Subscription::status() const { return impl_->status; }
void Subscription::cancel() { impl_->context.TryCancel(); }
CompactIndexTable Subscription::compact_table() const { return impl_->compact.table(); }

// --- CallbackSubscription -------------------------------------------------

struct CallbackSubscription::State {
  explicit State(Subscription s) : subscription(std::move(s)) {}

  Subscription subscription;
  std::thread thread;
  mutable std::mutex mutex;
  std::condition_variable cv;
  bool done = false;  // guarded by mutex
};

CallbackSubscription::CallbackSubscription(std::shared_ptr<State> state)
    : state_(std::move(state)) {}

CallbackSubscription::~CallbackSubscription() {
  cancel();
  if (state_->thread.get_id() == std::this_thread::get_id()) {
    // Destroyed from its own callback: joining would deadlock. The thread
    // holds its own reference to the state and ends by itself.
    state_->thread.detach();
  } else if (state_->thread.joinable()) {
    state_->thread.join();
  }
}

void CallbackSubscription::cancel() { state_->subscription.cancel(); }

void CallbackSubscription::wait() {
  std::unique_lock lock(state_->mutex);
  state_->cv.wait(lock, [this] { return state_->done; });
}

bool CallbackSubscription::done() const {
  std::lock_guard lock(state_->mutex);
  return state_->done;
}

// --- TargetPusher -----------------------------------------------------------

struct TargetPusher::Impl {
  std::shared_ptr<const Connection> connection;
  std::string room_id;
  grpc::ClientContext context;
  v1::PushTargetsResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::PushTargetsRequest>> writer;
  bool finished = false;
  absl::Status not_started;  // the token source's failure: no call was made

  Impl(std::shared_ptr<const Connection> c, std::string room)
      : connection(std::move(c)), room_id(std::move(room)) {
    if (absl::Status s = connection->prepare_stream(context); !s.ok()) {
      not_started = std::move(s);
      return;
    }
    writer = connection->stub->PushTargets(&context, &response);
  }

  ~Impl() {
    if (finished || writer == nullptr) return;
    context.TryCancel();
    writer->Finish();
  }
};

TargetPusher::TargetPusher(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
TargetPusher::TargetPusher(TargetPusher&&) noexcept = default;
TargetPusher& TargetPusher::operator=(TargetPusher&&) noexcept = default;
TargetPusher::~TargetPusher() = default;

bool TargetPusher::write(const TargetList& targets) {
  if (impl_->finished || impl_->writer == nullptr) return false;
  v1::PushTargetsRequest request;
  request.set_room_id(impl_->room_id);
  internal::to_proto(targets, request.mutable_targets());
  return impl_->writer->Write(request);
}

bool TargetPusher::write(std::string_view object_id, const Target& target) {
  return write(TargetList{{std::string(object_id), target}});
}

absl::StatusOr<std::uint64_t> TargetPusher::finish() {
  if (impl_->finished) {
    return absl::FailedPreconditionError("finish() was already called");
  }
  impl_->finished = true;
  if (impl_->writer == nullptr) return impl_->not_started;
  // WritesDone fails when the stream has already ended; Finish then
  // carries the reason.
  impl_->writer->WritesDone();
  absl::Status status = to_absl(impl_->writer->Finish());
  if (!status.ok()) return status;
  return impl_->response.accepted_count();
}

void TargetPusher::cancel() { impl_->context.TryCancel(); }

// --- SyncStream -------------------------------------------------------------

struct SyncStream::Impl {
  std::shared_ptr<const Connection> connection;
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReaderWriter<v1::SyncRequest, v1::SyncResponse>>
      stream;
  // The writing side (push, close) and the reading side (next) may be on
  // two threads; each side has its own state.
  std::mutex write_mutex;
  bool closed = false;  // guarded by write_mutex
  bool ended = false;   // reading side only
  absl::Status status;  // reading side only
  internal::StreamDecoder compact;  // reading side only

  Impl(std::shared_ptr<const Connection> c, v1::SubscribeRequest request,
       absl::Status precheck, internal::StreamDecoder decoder)
      : connection(std::move(c)), compact(std::move(decoder)) {
    if (!precheck.ok()) {
      closed = true;
      ended = true;
      status = std::move(precheck);
      return;
    }
    if (absl::Status s = connection->prepare_stream(context); !s.ok()) {
      closed = true;
      ended = true;
      status = std::move(s);
      return;
    }
    stream = connection->stub->Sync(&context);
    v1::SyncRequest first;
    *first.mutable_subscribe() = std::move(request);
    // A failed first write means the call is already over; next() reports
    // how it ended.
    if (!stream->Write(first)) closed = true;
  }

  // One message on the writing side; false once it has ended.
  bool write(const v1::SyncRequest& request) {
    std::lock_guard lock(write_mutex);
    if (closed) return false;
    if (stream->Write(request)) return true;
    closed = true;
    return false;
  }

  ~Impl() {
    if (ended) return;
    context.TryCancel();
    v1::SyncResponse ignored;
    while (stream->Read(&ignored)) {
    }
    stream->Finish();
  }
};

SyncStream::SyncStream(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SyncStream::SyncStream(SyncStream&&) noexcept = default;
SyncStream& SyncStream::operator=(SyncStream&&) noexcept = default;
SyncStream::~SyncStream() = default;

bool SyncStream::push(const TargetList& targets) {
  v1::SyncRequest request;
  internal::to_proto(targets, request.mutable_targets()->mutable_targets());
  return impl_->write(request);
}

bool SyncStream::refresh_token(std::string token) {
  v1::SyncRequest request;
  request.set_bearer_token(std::move(token));
  const bool ok = impl_->write(request);
  // The message held a secret: overwrite it before it is freed.
  std::string* held = request.mutable_bearer_token();
  if (!held->empty()) explicit_bzero(held->data(), held->size());
  return ok;
}

std::optional<Frame> SyncStream::next() {
  if (impl_->ended) return std::nullopt;
  v1::SyncResponse response;
  if (impl_->stream->Read(&response)) {
    absl::Status error;
    if (auto frame = impl_->compact.decode(response.frame(), error)) return frame;
    impl_->context.TryCancel();
    while (impl_->stream->Read(&response)) {
    }
    impl_->stream->Finish();
    impl_->ended = true;
    impl_->status = std::move(error);
    return std::nullopt;
  }
  impl_->ended = true;
  impl_->status = to_absl(impl_->stream->Finish());
  return std::nullopt;
}

void SyncStream::close() {
  std::lock_guard lock(impl_->write_mutex);
  if (impl_->closed) return;
  impl_->closed = true;
  impl_->stream->WritesDone();
}

absl::Status SyncStream::status() const { return impl_->status; }
void SyncStream::cancel() { impl_->context.TryCancel(); }
CompactIndexTable SyncStream::compact_table() const { return impl_->compact.table(); }

// --- Client's stream factories ----------------------------------------------

Subscription Client::subscribe(std::string room_id,
                               SubscribeOptions options) const {
  absl::Status precheck = check(options);
  internal::StreamDecoder decoder(options);
  return Subscription(std::make_unique<Subscription::Impl>(
      connection_, subscribe_request(std::move(room_id), std::move(options)),
      std::move(precheck), std::move(decoder)));
}

std::unique_ptr<CallbackSubscription> Client::subscribe(
    std::string room_id, SubscribeOptions options, FrameCallback on_frame,
    DoneCallback on_done) const {
  auto state = std::make_shared<CallbackSubscription::State>(
      subscribe(std::move(room_id), std::move(options)));
  state->thread = std::thread([state, on_frame = std::move(on_frame),
                               on_done = std::move(on_done)] {
    while (std::optional<Frame> frame = state->subscription.next()) {
      if (on_frame) on_frame(std::move(*frame));
    }
    if (on_done) on_done(state->subscription.status());
    {
      std::lock_guard lock(state->mutex);
      state->done = true;
    }
    state->cv.notify_all();
  });
  return std::unique_ptr<CallbackSubscription>(
      new CallbackSubscription(std::move(state)));
}

TargetPusher Client::push_targets(std::string room_id) const {
  return TargetPusher(
      std::make_unique<TargetPusher::Impl>(connection_, std::move(room_id)));
}

SyncStream Client::sync(std::string room_id, SubscribeOptions options) const {
  absl::Status precheck = check(options);
  internal::StreamDecoder decoder(options);
  return SyncStream(std::make_unique<SyncStream::Impl>(
      connection_, subscribe_request(std::move(room_id), std::move(options)),
      std::move(precheck), std::move(decoder)));
}

}  // namespace rotsync::client
