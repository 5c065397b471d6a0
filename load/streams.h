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

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <google/protobuf/arena.h>

#include "load/run_state.h"
#include "rotsync/v1/rotsync.grpc.pb.h"

namespace rotsync::load::internal {

namespace v1 = ::rotsync::v1;

// One subscriber stream's measurements. Its reactor thread records into an
// Interval under mu_; the run's collector drains it once a second. The
// per-object view (last orientation seen, last push credited) is touched by
// the reactor thread only.
class Subscriber {
 public:
  Subscriber(Shared& shared, Room& room) : shared_(shared), room_(room) {
    objects_.resize(room.slots.size());
  }
  virtual ~Subscriber() = default;
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  virtual void cancel() = 0;
  // Sync streams only.
  virtual void push(const PendingTarget&) {}

  // The collector thread: adds what arrived since the last drain to `into`.
  std::uint64_t drain(Interval& into) {
    std::lock_guard lock(mu_);
    const std::uint64_t frames = interval_.frames;
    into.merge_and_reset(interval_);
    return frames;
  }

 protected:
  // Reactor thread (gRPC runs one reactor's callbacks one at a time):
  // counts the frame, its gap and staleness, and the pushes it shows.
  void on_frame(const v1::Frame& frame, std::size_t bytes);

  // The server ended the frames (OnReadDone(false)) before teardown.
  void read_ended() {
    if (!shared_.stopping.load()) {
      ended_early_ = true;
      shared_.streams_ended_early.fetch_add(1);
    }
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

  Shared& shared_;
  Room& room_;

 private:
  struct ObjectView {
    Quat q;
    bool known = false;
    std::uint64_t credited = 0;  // push already measured
  };
  std::vector<ObjectView> objects_;  // reactor thread only
  std::vector<std::uint64_t> latencies_;
  bool ended_early_ = false;  // reactor thread only
  std::mutex mu_;
  Interval interval_;
  bool have_last_ = false;
  SteadyClock::time_point last_;
};

// The message a stream reads into, on an arena that is reset after every
// frame. Parsing into a reused heap message frees and reallocates every
// object's sub-messages each frame (protobuf's Clear() deletes them), which
// made malloc the harness's top cost; an arena turns that into a bump
// pointer and, for frames that fit the first block, no allocation at all.
template <typename Message>
class ArenaMessage {
 public:
  ArenaMessage() : arena_(options(initial_, sizeof initial_)) {
    message_ = google::protobuf::Arena::CreateMessage<Message>(&arena_);
  }
  ArenaMessage(const ArenaMessage&) = delete;
  ArenaMessage& operator=(const ArenaMessage&) = delete;

  Message* get() const { return message_; }
  // Frees the previous message and returns a fresh one.
  Message* renew() {
    arena_.Reset();
    message_ = google::protobuf::Arena::CreateMessage<Message>(&arena_);
    return message_;
  }

 private:
  static google::protobuf::ArenaOptions options(char* block, std::size_t size) {
    google::protobuf::ArenaOptions o;
    o.initial_block = block;
    o.initial_block_size = size;
    o.start_block_size = 16 * 1024;
    o.max_block_size = 256 * 1024;
    return o;
  }

  alignas(16) char initial_[8 * 1024];  // kept across Reset(): no malloc for small frames
  google::protobuf::Arena arena_;
  Message* message_ = nullptr;
};

class SubscribeReader final : public Subscriber,
                              public grpc::ClientReadReactor<v1::SubscribeResponse> {
 public:
  SubscribeReader(Shared& shared, Room& room) : Subscriber(shared, room) {}

  void start(v1::RotsyncService::Stub& stub) {
    request_.set_room_id(room_.id);
    shared_.streams.add();
    stub.async()->Subscribe(&context_, &request_, this);
    StartRead(response_.get());
    StartCall();
  }
  void cancel() override { context_.TryCancel(); }

  void OnReadDone(bool ok) override {
    if (!ok) {
      read_ended();  // OnDone follows with the status
      return;
    }
    on_frame(response_.get()->frame(), response_.get()->ByteSizeLong());
    StartRead(response_.renew());
  }
  void OnDone(const grpc::Status& status) override {
    on_done(status);
    shared_.streams.done();  // last: the run may destroy this once all are done
  }

 private:
  grpc::ClientContext context_;
  v1::SubscribeRequest request_;
  ArenaMessage<v1::SubscribeResponse> response_;
};

// One target as the wire carries it (a quaternion, rounded to float).
void fill_target(v1::ObjectTarget& out, const PendingTarget& t);

class SyncStreamer final : public Subscriber,
                           public grpc::ClientBidiReactor<v1::SyncRequest, v1::SyncResponse> {
 public:
  SyncStreamer(Shared& shared, Room& room) : Subscriber(shared, room) {}

  void start(v1::RotsyncService::Stub& stub) {
    out_.mutable_subscribe()->set_room_id(room_.id);
    shared_.streams.add();
    stub.async()->Sync(&context_, this);
    queue_.mark_writing();
    // The pusher thread starts writes from outside the reactions: the hold
    // keeps OnDone (after which no write may start) until teardown.
    AddHold();
    StartWrite(&out_);
    StartRead(response_.get());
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
    on_frame(response_.get()->frame(), response_.get()->ByteSizeLong());
    StartRead(response_.renew());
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
  ArenaMessage<v1::SyncResponse> response_;
  WriteQueue queue_;
};

// One PushTargets stream per room (--push-mode push).
class TargetStreamer final : public grpc::ClientWriteReactor<v1::PushTargetsRequest> {
 public:
  TargetStreamer(Shared& shared, Room& room) : shared_(shared), room_(room) {}

  void start(v1::RotsyncService::Stub& stub) {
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
