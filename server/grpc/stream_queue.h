// StreamQueue: what one subscriber stream still has to send, bounded.
//
// A stream has at most one write in flight (gRPC's rule for a reactor) and
// at most `max_queued` frames waiting behind it. Frames arrive from the
// tick thread in tick order; each covers the changes of the ticks after
// `prev_tick` through `tick`, and chains onto the stream when `prev_tick` is
// at or before the last tick the stream covers (the publisher sets
// `prev_tick` to the last tick before `tick` that changed anything the
// stream watches, so a stream that skipped empty ticks still chains).
// When the stream cannot keep up, the queue stops taking frames and marks
// itself lagging; once its writes drain, the owner offers one catch-up
// frame that covers everything since covered_through() (a COALESCED frame
// built by Room::changes_since, or a snapshot), and the stream is
// contiguous again. Memory per stream is thus bounded by max_queued + 1
// frames, which are shared with every other stream of the room
// (reference-counted payloads).
//
// The queue decides; it does not write. Methods return the payload to start
// writing now, if any. Thread-safety: none; the stream's owner serialises
// calls (the tick thread's offers and gRPC's write completions) with a
// mutex of its own, held only for these calls.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <utility>

#include "server/core/tick_schedule.h"

namespace rotsync::grpc_service {

template <typename Payload>
class StreamQueue {
 public:
  struct Frame {
    core::Tick prev_tick;  // the frame covers changes after this tick...
    core::Tick tick;       // ...through this one
    Payload payload;
  };

  // `first` is the snapshot the stream starts with (it covers everything
  // through first.tick); it is written at once.
  StreamQueue(std::size_t max_queued, core::Tick snapshot_tick)
      : max_queued_(max_queued), covered_through_(snapshot_tick), in_flight_(true) {}

  // A frame from the tick thread. Returns the payload to write now when the
  // stream was idle. The payload is copied only when it is kept.
  std::optional<Payload> offer(core::Tick prev_tick, core::Tick tick, const Payload& payload) {
    if (tick <= covered_through_) return std::nullopt;  // already covered
    if (lagging_ || prev_tick > covered_through_ || queued_.size() >= max_queued_) {
      // Dropped: the catch-up frame will cover it.
      lagging_ = true;
      ++dropped_;
      return std::nullopt;
    }
    covered_through_ = tick;
    return push(payload);
  }
  std::optional<Payload> offer(const Frame& frame) {
    return offer(frame.prev_tick, frame.tick, frame.payload);
  }

  // Whether offer(prev_tick, tick, ...) would take the frame now.
  bool accepts(core::Tick prev_tick, core::Tick tick) const noexcept {
    return tick > covered_through_ && !lagging_ && prev_tick <= covered_through_ &&
           queued_.size() < max_queued_;
  }
  // A frame the stream would take is held back by its owner (a budget):
  // not sent, and the stream lags as if it had been dropped; the catch-up
  // covers it.
  void hold_back() noexcept {
    lagging_ = true;
    ++held_back_;
  }

  // The lagging stream's catch-up, covering (covered_through(), frame.tick].
  // Precondition: needs_catch_up() and frame.prev_tick == covered_through().
  std::optional<Payload> offer_catch_up(Frame frame) {
    lagging_ = false;
    covered_through_ = frame.tick;
    ++coalesced_;
    return push(std::move(frame.payload));
  }

  // The write in flight completed. Returns the next payload to write.
  std::optional<Payload> write_done() {
    in_flight_ = false;
    if (queued_.empty()) return std::nullopt;
    Payload next = std::move(queued_.front());
    queued_.pop_front();
    in_flight_ = true;
    return next;
  }

  // Lagging and drained: time for offer_catch_up().
  bool needs_catch_up() const noexcept { return lagging_ && !in_flight_ && queued_.empty(); }
  bool lagging() const noexcept { return lagging_; }
  bool idle() const noexcept { return !in_flight_ && queued_.empty(); }
  core::Tick covered_through() const noexcept { return covered_through_; }
  std::size_t queued() const noexcept { return queued_.size(); }
  std::uint64_t dropped() const noexcept { return dropped_; }
  std::uint64_t coalesced() const noexcept { return coalesced_; }
  std::uint64_t held_back() const noexcept { return held_back_; }

 private:
  std::optional<Payload> push(const Payload& payload) {
    if (!in_flight_) {
      in_flight_ = true;
      return payload;
    }
    queued_.push_back(payload);
    return std::nullopt;
  }

  const std::size_t max_queued_;
  core::Tick covered_through_;
  bool in_flight_;
  bool lagging_ = false;
  std::deque<Payload> queued_;
  std::uint64_t dropped_ = 0;
  std::uint64_t coalesced_ = 0;
  std::uint64_t held_back_ = 0;
};

}  // namespace rotsync::grpc_service
