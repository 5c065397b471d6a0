// The streams of a rotsync-load run, as gRPC callback reactors (no thread
// per stream): subscribers that read frames (Subscribe, or Sync which also
// carries pushes) and the per-room PushTargets writer. Internal to load/.
//
// Lifetime: each reactor is owned by the run, started once, and must stay
// alive until its OnDone has run (Shared::streams counts them down).
// Thread-safety: gRPC runs one reactor's callbacks one at a time; push(),
// cancel() and close() may be called from the run's threads as stated.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/rpc_method.h>
#include <grpcpp/support/byte_buffer.h>
#include <grpcpp/support/client_callback.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "load/frame_wire.h"
#include "load/run_state.h"
#include "rotsync/v1/rotsync.grpc.pb.h"
#include "rotsync/wire/segments.h"

namespace rotsync::load::internal {

namespace v1 = ::rotsync::v1;

// One subscriber stream's measurements. Its reactor thread records into an
// Interval under mu_; the run's collector drains it once a second. The
// per-object view (last orientation seen, last push credited) is touched by
// the reactor thread only.
class Subscriber {
 public:
  enum class Depth {
    kPushes,  // also times pushes: decodes the turning objects of every frame
    kFrames,  // frames, gaps, staleness, bytes, object counts only
  };
  Subscriber(Shared& shared, Room& room, Depth depth)
      : shared_(shared), room_(room), depth_(depth) {
    if (depth == Depth::kPushes) objects_.resize(room.slots.size());
  }
  virtual ~Subscriber() = default;
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  virtual void cancel() = 0;
  // Sync streams only.
  virtual void push(const PendingTarget&) {}
  // --resume (Subscribe streams): reconnect, resuming from the last frame.
  virtual void resume() {}

  // --reference: every turning object's orientation as this stream knows
  // it at one of its frames' ticks (x NaN: not known yet); kPushes only.
  struct TickState {
    std::uint64_t tick = 0;
    std::vector<WireQuat> q;  // by slot
    double max_error_deg = 0;  // the frame's bound (COMPACT, SEGMENTS)
  };
  // Before start(): keep the states of the last `keep` frames, and (a
  // reference) ask for PROTO frames whatever the run's encoding.
  void keep_states(std::size_t keep, bool proto) {
    keep_states_ = keep;
    proto_ = proto;
  }
  // The collector thread: the states kept since the last call.
  std::deque<TickState> take_states() {
    std::lock_guard lock(states_mu_);
    std::deque<TickState> out;
    out.swap(states_);
    return out;
  }

  // The collector thread: adds what arrived since the last drain to `into`.
  std::uint64_t drain(Interval& into) {
    std::lock_guard lock(mu_);
    const std::uint64_t frames = interval_.frames;
    into.merge_and_reset(interval_);
    return frames;
  }

 protected:
  // Reactor thread (gRPC runs one reactor's callbacks one at a time): reads
  // the raw response (SubscribeResponse or SyncResponse) with the wire
  // reader, then counts the frame, its gap and staleness, and the pushes it
  // shows. A malformed response counts as error MALFORMED_FRAME (not as a
  // frame).
  void on_frame(const grpc::ByteBuffer& buffer);

  // The server ended the frames (OnReadDone(false)) before teardown.
  void read_ended() {
    if (!shared_.stopping.load()) {
      ended_early_ = true;
      shared_.streams_ended_early.fetch_add(1);
    }
  }

  // The last frame's tick, server time and kind (0 before any).
  bool has_frame() {
    std::lock_guard lock(mu_);
    return have_last_;
  }
  void last_frame(std::uint64_t& tick, std::int64_t& seconds, std::int32_t& nanos) {
    std::lock_guard lock(mu_);
    tick = last_tick_;
    seconds = last_seconds_;
    nanos = last_nanos_;
  }
  std::int32_t last_kind() {
    std::lock_guard lock(mu_);
    return last_kind_;
  }
  // A resumed call's first frame: COALESCED (a catch-up) or not (a SNAPSHOT).
  void count_resume(std::int32_t kind) {
    (kind == v1::FRAME_KIND_COALESCED ? shared_.resumes_coalesced : shared_.resumes_snapshot)
        .fetch_add(1, std::memory_order_relaxed);
  }

  void on_done(const grpc::Status& status) {
    // Every stream ends with some status at teardown (CANCELLED, or OK for
    // a half-closed Sync); before it, any end is an error. A Sync stream's
    // OnDone waits for its hold (released at teardown), hence ended_early_.
    if (ended_early_ || !shared_.stopping.load()) {
      shared_.errors.add(status.ok() ? std::string("OK (stream ended early)")
                                     : std::string(code_name(status.error_code())));
    }
  }

  // What this stream subscribes with (the run's shape, PROTO for a
  // reference).
  Shared::Subscription shape() const {
    Shared::Subscription s = shared_.subscription;
    if (proto_) {
      s.compact = s.segments = false;
      s.max_error_deg = 0;
    }
    return s;
  }

  Shared& shared_;
  Room& room_;

 private:
  // Kept small (32 bytes): a subscriber walks all its views every frame,
  // and hundreds of subscribers' views do not stay in cache. The wire's
  // floats are kept as they came (widened to double when compared).
  struct ObjectView {
    WireQuat q;
    bool known = false;
    std::uint64_t credited = 0;  // push already measured
  };
  // The turning object (index in room_.slots) an id names, -1 for none:
  // the one at the same position of the previous frame when its id matches
  // (a room's frames list objects in a stable order), else from
  // room_.slot_of.
  std::int32_t slot_at(std::size_t position, std::string_view id);
  struct Arrival {
    SteadyClock::time_point steady;
    std::int64_t wall_us;
  };
  // kPushes, COMPACT frames: the turning object each index names (-1: none
  // or unknown), from the frames' index tables.
  std::vector<std::int32_t> slot_by_index_;
  std::vector<std::uint32_t> indexes_;  // scratch
  // kPushes: decodes the frame's objects and times the pushes it shows.
  bool on_frame_bytes(const Arrival& at, const std::uint8_t* data, std::size_t size,
                      std::size_t bytes);
  // Times the push `slot_index` shows by moving to `wq`, if any.
  void credit(std::int32_t slot_index, const WireQuat& wq, std::int64_t now_us,
              std::int64_t server_us);
  // kPushes, a COMPACT (or SEGMENTS) frame in reader_: decodes it,
  // credits pushes.
  bool on_compact(const WireCompact& c, std::int64_t now_us, std::int64_t server_us);
  bool on_segments(const WireCompact& c, std::int64_t now_us, std::int64_t server_us);
  // Counts the frame reader_ holds (and latencies_) into interval_.
  void record(const Arrival& at, std::size_t bytes);
  // --reference: keeps the state at reader_'s tick.
  void keep_state();

  // Reactor thread only:
  std::vector<ObjectView> objects_;         // by slot
  std::vector<std::int32_t> hint_slot_;     // by position in the last frame
  std::vector<std::string> hint_other_id_;  // by position, where hint_slot_ is -1
  FrameReader reader_;
  std::vector<grpc::Slice> slices_;
  std::vector<FrameReader::Piece> pieces_;
  std::string contiguous_;  // a frame of several slices, copied (kPushes)
  std::vector<std::uint64_t> latencies_;
  const Depth depth_;
  bool ended_early_ = false;  // reactor thread only
  // --reference (reactor thread): SEGMENTS motions by slot, the frames'
  // bound; the kept states, guarded by states_mu_.
  std::size_t keep_states_ = 0;
  bool proto_ = false;
  std::vector<wire::Turn> motions_;
  std::vector<bool> has_motion_;
  double max_error_deg_ = 0;
  std::mutex states_mu_;
  std::deque<TickState> states_;
  std::mutex mu_;
  Interval interval_;
  bool have_last_ = false;
  SteadyClock::time_point last_;
  std::uint64_t last_tick_ = 0;
  std::int64_t last_seconds_ = 0;
  std::int32_t last_nanos_ = 0;
  std::int32_t last_kind_ = 0;
};

// The raw methods the subscribers read (frames as grpc::ByteBuffer, for the
// wire reader); the requests are still protobuf messages. gRPC 1.51's
// generic callback stub offers only unary and bidirectional calls, so the generated
// stubs' own building blocks (grpc::internal::RpcMethod and the
// ClientCallback*Factory templates, what rotsync.grpc.pb.cc calls) are
// used directly: check them when moving to a newer gRPC.
inline const grpc::internal::RpcMethod& subscribe_method() {
  static const grpc::internal::RpcMethod m("/rotsync.v1.RotsyncService/Subscribe",
                                           grpc::internal::RpcMethod::SERVER_STREAMING);
  return m;
}
inline const grpc::internal::RpcMethod& sync_method() {
  static const grpc::internal::RpcMethod m("/rotsync.v1.RotsyncService/Sync",
                                           grpc::internal::RpcMethod::BIDI_STREAMING);
  return m;
}

// Adds the run's bearer token, if any, to a call's context
// ("authorization: Bearer ..."). A failing token source is counted as
// TOKEN_SOURCE and the call goes without, so the server refuses it and the
// run reports that as well.
inline void authorize(Shared& shared, grpc::ClientContext& context) {
  if (!shared.token) return;
  absl::StatusOr<std::string> token = shared.token();
  if (!token.ok()) {
    shared.errors.add("TOKEN_SOURCE");
    return;
  }
  context.AddMetadata("authorization", "Bearer " + *token);
}

// The subscription every subscriber of the run asks for.
void fill_subscribe(v1::SubscribeRequest& out, const Shared::Subscription& shape,
                    const std::string& room_id);

// A Subscribe stream. With resume() (--resume), the call is ended and a new
// one opened that resumes from the last frame received (resume_from_tick
// and that frame's server_time): the measurements go on across calls.
class SubscribeReader final : public Subscriber {
 public:
  SubscribeReader(Shared& shared, Room& room, Depth depth) : Subscriber(shared, room, depth) {}

  void start(grpc::ChannelInterface& channel) {
    channel_ = &channel;
    Call* call = nullptr;
    {
      std::lock_guard lock(calls_mu_);
      call = add_call(false);
    }
    begin(*call);
  }
  // Teardown: the current call ends; no more are opened.
  void cancel() override {
    std::lock_guard lock(calls_mu_);
    ending_ = true;
    if (!calls_.empty()) calls_.back()->context.TryCancel();
  }
  // Ends the current call to open one that resumes (when it has had a
  // frame; else nothing). Any thread.
  void resume() override {
    std::lock_guard lock(calls_mu_);
    if (ending_ || calls_.empty() || calls_.back()->resuming || !has_frame()) return;
    calls_.back()->resuming = true;
    calls_.back()->context.TryCancel();
  }

 private:
  // One Subscribe call; kept until the reader goes (gRPC may touch a
  // reactor until its OnDone has returned).
  struct Call final : grpc::ClientReadReactor<grpc::ByteBuffer> {
    Call(SubscribeReader& r, bool resumed) : reader(r), resumed_call(resumed) {}
    void OnReadDone(bool ok) override {
      if (!ok) {
        if (!resuming) reader.read_ended();  // OnDone follows with the status
        return;
      }
      reader.on_frame(response);
      if (first && resumed_call) reader.count_resume(reader.last_kind());
      first = false;
      response.Clear();
      StartRead(&response);
    }
    void OnDone(const grpc::Status& status) override { reader.call_done(*this, status); }

    SubscribeReader& reader;
    const bool resumed_call;
    bool first = true;
    std::atomic<bool> resuming{false};  // set by resume(), read by the reactions
    bool finished = false;              // OnDone ran (guarded by calls_mu_)
    grpc::ClientContext context;
    v1::SubscribeRequest request;
    grpc::ByteBuffer response;
  };

  // A new call (resumed: from the last frame), kept in calls_. Holds
  // calls_mu_. begin() then starts it, without the lock: a reaction may
  // need it.
  Call* add_call(bool resumed);
  void begin(Call& call);
  void call_done(Call& call, const grpc::Status& status);

  grpc::ChannelInterface* channel_ = nullptr;
  std::mutex calls_mu_;
  bool ending_ = false;  // guarded by calls_mu_
  // Guarded by calls_mu_; the last is current. Finished calls are freed
  // at the next resume but one (by then their OnDone has long returned).
  std::vector<std::unique_ptr<Call>> calls_;
};

// One target as the wire carries it (a quaternion, rounded to float).
void fill_target(v1::ObjectTarget& out, const PendingTarget& t);

class SyncStreamer final : public Subscriber,
                           public grpc::ClientBidiReactor<v1::SyncRequest, grpc::ByteBuffer> {
 public:
  SyncStreamer(Shared& shared, Room& room, Depth depth) : Subscriber(shared, room, depth) {}

  void start(grpc::ChannelInterface& channel) {
    fill_subscribe(*out_.mutable_subscribe(), shape(), room_.id);
    authorize(shared_, context_);
    shared_.streams.add();
    grpc::internal::ClientCallbackReaderWriterFactory<v1::SyncRequest, grpc::ByteBuffer>::Create(
        &channel, sync_method(), &context_, this);
    queue_.mark_writing();
    // The pusher thread starts writes from outside the reactions: the hold
    // keeps OnDone (after which no write may start) until teardown.
    AddHold();
    StartWrite(&out_);
    StartRead(&response_);
    StartCall();
  }
  // Teardown, after the pusher has stopped.
  void cancel() override {
    queue_.kill();
    context_.TryCancel();
    RemoveHold();
  }
  void push(const PendingTarget& t) override {
    std::vector<PendingTarget> batch;
    if (queue_.enqueue(t, batch)) write(batch);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      read_ended();
      return;
    }
    on_frame(response_);
    response_.Clear();
    StartRead(&response_);
  }
  void OnWriteDone(bool ok) override {
    if (!ok) {
      queue_.kill();
      return;
    }
    std::vector<PendingTarget> batch;
    if (queue_.next(batch) == WriteQueue::Next::kWrite) write(batch);
  }
  void OnDone(const grpc::Status& status) override {
    on_done(status);
    shared_.errors.add("CLIENT_QUEUE_FULL", queue_.dropped());
    shared_.streams.done();
  }

 private:
  void write(const std::vector<PendingTarget>& batch) {
    out_.Clear();
    v1::SyncTargets* targets = out_.mutable_targets();
    const std::int64_t wall = wall_now_us();
    for (const PendingTarget& t : batch) {
      fill_target(*targets->add_targets(), t);
      room_.stamp_sent(*t.slot, t.push_id, wall);
    }
    StartWrite(&out_);
  }

  grpc::ClientContext context_;
  v1::SyncRequest out_;  // the one write in flight
  grpc::ByteBuffer response_;
  WriteQueue queue_;
};

// One PushTargets stream per room (--push-mode push).
class TargetStreamer final : public grpc::ClientWriteReactor<v1::PushTargetsRequest> {
 public:
  TargetStreamer(Shared& shared, Room& room) : shared_(shared), room_(room) {}

  void start(v1::RotsyncService::Stub& stub) {
    authorize(shared_, context_);
    shared_.streams.add();
    stub.async()->PushTargets(&context_, &response_, this);
    AddHold();  // as SyncStreamer's: writes start on the pusher thread
    StartCall();
  }
  void push(const PendingTarget& t) {
    std::vector<PendingTarget> batch;
    if (queue_.enqueue(t, batch)) write(batch);
  }
  // No more pushes: half-close once the queue is empty.
  // Teardown, after the pusher has stopped; call once.
  void close() {
    if (queue_.close()) StartWritesDone();
    RemoveHold();
  }
  void cancel() { context_.TryCancel(); }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      queue_.kill();
      return;
    }
    std::vector<PendingTarget> batch;
    switch (queue_.next(batch)) {
      case WriteQueue::Next::kWrite:
        write(batch);
        break;
      case WriteQueue::Next::kWritesDone:
        StartWritesDone();
        break;
      case WriteQueue::Next::kIdle:
        break;
    }
  }
  void OnDone(const grpc::Status& status) override {
    // A clean half-close ends with OK; anything else is an error, also at
    // teardown (the targets were meant to be accepted).
    if (!status.ok() && !(shared_.stopping.load() && status.error_code() == grpc::StatusCode::CANCELLED)) {
      shared_.errors.add(code_name(status.error_code()));
    }
    shared_.errors.add("CLIENT_QUEUE_FULL", queue_.dropped());
    shared_.streams.done();
  }

 private:
  void write(const std::vector<PendingTarget>& batch) {
    out_.Clear();
    out_.set_room_id(room_.id);
    const std::int64_t wall = wall_now_us();
    for (const PendingTarget& t : batch) {
      fill_target(*out_.add_targets(), t);
      room_.stamp_sent(*t.slot, t.push_id, wall);
    }
    StartWrite(&out_);
  }

  Shared& shared_;
  Room& room_;
  grpc::ClientContext context_;
  v1::PushTargetsRequest out_;
  v1::PushTargetsResponse response_;
  WriteQueue queue_;
};

}  // namespace rotsync::load::internal
