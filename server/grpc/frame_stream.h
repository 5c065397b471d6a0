// FrameStream: the sending side of one stream (Subscribe, Sync): at most
// one write in flight (StartWrite ... OnWriteDone), and Finish only once it
// has completed (CallLifecycle, the rules shared with every stream).
//
// Frames come from the room's publisher (the tick thread): the stream's
// snapshot first (start()), then offer()ed frames in tick order, bounded by
// a StreamQueue; a stream that falls behind is handed a catch-up frame once
// its writes drain (need() tells the publisher from which tick).
//
// Thread-safety: every method is thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>

#include <grpcpp/grpcpp.h>

#include "server/core/tick_schedule.h"
#include "server/grpc/call_lifecycle.h"
#include "server/grpc/stream_queue.h"
#include "server/limits/client_limits.h"

namespace rotsync::metrics {
class Metrics;
}

namespace rotsync::grpc_service {

class FrameStream final : public CallLifecycle {
 public:
  // The stream's reactor. Called without any lock held, never concurrently
  // for the same stream's writes.
  class Writer : public CallLifecycle::Finisher {
   public:
    // StartWrite(bytes): the bytes must stay alive until OnWriteDone.
    virtual void start_write(const ::grpc::ByteBuffer& bytes) = 0;
  };

  enum class FrameType { kSnapshot, kDelta, kCoalesced };

  // `writer` outlives the stream's use of it: the reactor calls detach() in
  // OnDone before it is deleted. `metrics` may be null.
  FrameStream(Writer* writer, std::size_t max_queued, metrics::Metrics* metrics);

  // --- from the room's publisher (tick thread) ---

  // Not yet started: waiting for its snapshot.
  bool waiting_for_snapshot() const;
  // What the publisher must build for this stream, in one look.
  struct Need {
    enum class What {
      kNothing,   // started and contiguous, or finishing
      kSnapshot,  // not started: build its snapshot
      kDraining,  // lagging, writes still draining: look again next tick
      kCatchUp,   // lagging and drained: build its catch-up
    } what = What::kNothing;
    core::Tick since = 0;  // kCatchUp: lagging and drained; the catch-up covers (since, now]
  };
  Need need() const;
  // The first frame, covering everything through `tick`: a snapshot, or
  // (kCoalesced) a resumed stream's catch-up.
  void start(core::Tick tick, const ::grpc::ByteBuffer& first,
             FrameType type = FrameType::kSnapshot);
  // What a frame costs its stream's principal (RoomStreams' update budgets).
  struct Charge {
    limits::Client* budget;
    std::size_t entries;  // updates to take (limits::Client::take_updates)
    core::Nanos now;
    bool refused = false;  // set by offer(): the budget could not pay
  };
  // A tick's frame covering (prev_tick, tick] (stream_queue.h). Dropped, and
  // the stream marked lagging, when the stream cannot take it, or when
  // `charge` is given and its budget cannot pay for a frame the stream
  // would take (charged only then, under the stream's lock: a frame the
  // stream drops anyway costs nothing). Returns true when the stream is
  // lagging: the publisher must look at it (need()) on the following ticks
  // until it is caught up.
  bool offer(core::Tick prev_tick, core::Tick tick, const ::grpc::ByteBuffer& frame,
             Charge* charge = nullptr);
  // The catch-up covering (need().since, tick]: a coalesced frame or,
  // when the room no longer remembers that far back, a snapshot.
  void offer_catch_up(core::Tick tick, const ::grpc::ByteBuffer& frame, FrameType type);

  // --- from the reactor (gRPC threads) and the service ---
  // (request_finish, begin_op/end_op, finishing, detach: CallLifecycle.)

  void on_write_done(bool ok);

  // Counters, for tests and logs.
  std::uint64_t frames_dropped() const;
  std::uint64_t catch_ups() const;
  std::uint64_t frames_held_back() const;  // by the update budget

 private:
  using Queue = StreamQueue<::grpc::ByteBuffer>;

  bool busy_locked() const override { return write_in_flight_; }
  void write(const ::grpc::ByteBuffer& bytes, FrameType type);

  Writer* const writer_;  // used only while a write is in flight (never detached then)
  const std::size_t max_queued_;
  metrics::Metrics* const metrics_;

  std::optional<Queue> queue_;    // guarded by mu_; set by start()
  bool write_in_flight_ = false;  // guarded by mu_
};

}  // namespace rotsync::grpc_service
