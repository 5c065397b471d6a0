// The state a rotsync-load run shares between its threads: the pushes in
// flight per turning object (a seqlock per object), the rooms, the
// per-subscriber measurement intervals, error counts and open streams.
// Internal to load/ (runner.cc, streams.cc).
//
// Units: *_us fields are microseconds; steady_us() values are
// std::chrono::steady_clock, wall_now_us() values system_clock (the clock
// of a frame's server_time on the same host).
// Thread-safety: stated per type below.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "load/histogram.h"
#include "rotsync/client/credentials.h"

namespace rotsync::load::internal {

using SteadyClock = std::chrono::steady_clock;

inline std::int64_t steady_us(SteadyClock::time_point t) {
  return std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
}
inline std::int64_t wall_now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
inline std::uint64_t positive_us(std::int64_t us) { return us > 0 ? static_cast<std::uint64_t>(us) : 0; }

inline const char* code_name(int code) {
  static constexpr const char* kNames[] = {
      "OK",        "CANCELLED",          "UNKNOWN",           "INVALID_ARGUMENT",
      "DEADLINE_EXCEEDED", "NOT_FOUND",   "ALREADY_EXISTS",    "PERMISSION_DENIED",
      "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION", "ABORTED",  "OUT_OF_RANGE",
      "UNIMPLEMENTED", "INTERNAL",       "UNAVAILABLE",       "DATA_LOSS",
      "UNAUTHENTICATED"};
  return code >= 0 && code <= 16 ? kNames[code] : "UNKNOWN";
}

struct Quat {
  double x = 0, y = 0, z = 0, w = 1;
};

inline double abs_dot(const Quat& a, const Quat& b) {
  return std::abs(a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w);
}

// Uniformly distributed unit quaternion (Shoemake, "Uniform random
// rotations", Graphics Gems III, 1992).
inline Quat random_quat(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = u(rng), u3 = u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double t2 = 2 * std::numbers::pi * u2, t3 = 2 * std::numbers::pi * u3;
  return {a * std::sin(t2), a * std::cos(t2), b * std::sin(t3), b * std::cos(t3)};
}

// Errors by status code name, from any thread.
class ErrorCounts {
 public:
  void add(const std::string& code, std::uint64_t n = 1) {
    if (n == 0) return;
    std::lock_guard lock(mu_);
    counts_[code] += n;
    total_.fetch_add(n, std::memory_order_relaxed);
  }
  std::uint64_t total() const { return total_.load(std::memory_order_relaxed); }
  std::map<std::string, std::uint64_t> snapshot() const {
    std::lock_guard lock(mu_);
    return counts_;
  }

 private:
  mutable std::mutex mu_;
  std::map<std::string, std::uint64_t> counts_;
  std::atomic<std::uint64_t> total_{0};
};

// Streams still open; OnDone of each reactor calls done().
class StreamTracker {
 public:
  void add() {
    std::lock_guard lock(mu_);
    ++open_;
  }
  void done() {
    std::lock_guard lock(mu_);
    --open_;
    cv_.notify_all();
  }
  bool wait_all(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, timeout, [&] { return open_ == 0; });
  }
  int open() const {
    std::lock_guard lock(mu_);
    return open_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int open_ = 0;
};

// The latest push to one turning object, written under its room's
// push_mu and read lock-free by every subscriber (a seqlock: frames are
// far more frequent than pushes to one object).
struct PushSlot {
  std::string object_id;
  std::atomic<std::uint32_t> seq{0};
  std::atomic<std::uint64_t> push_id{0};  // 0: never pushed
  std::atomic<double> x{0}, y{0}, z{0}, w{1};
  std::atomic<std::int64_t> intended_us{0};   // steady clock
  std::atomic<std::int64_t> sent_wall_us{0};  // system clock; 0: not sent yet
  // The newest push some subscriber saw moving (counts each push once).
  std::atomic<std::uint64_t> seen_push_id{0};
};

struct PushView {
  std::uint64_t push_id = 0;
  Quat target;
  std::int64_t intended_us = 0;
  std::int64_t sent_wall_us = 0;
};

inline bool read_slot(const PushSlot& s, PushView& v) {
  const std::uint32_t before = s.seq.load(std::memory_order_acquire);
  if (before & 1u) return false;
  v.push_id = s.push_id.load(std::memory_order_relaxed);
  v.target = {s.x.load(std::memory_order_relaxed), s.y.load(std::memory_order_relaxed),
              s.z.load(std::memory_order_relaxed), s.w.load(std::memory_order_relaxed)};
  v.intended_us = s.intended_us.load(std::memory_order_relaxed);
  v.sent_wall_us = s.sent_wall_us.load(std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_acquire);
  return s.seq.load(std::memory_order_relaxed) == before;
}

class Subscriber;

struct PendingTarget {
  PushSlot* slot = nullptr;
  std::uint64_t push_id = 0;
  Quat target;
};

// Pushes waiting for a stream's one write in flight; a write takes what
// queued meanwhile (so a stream batches by itself under load), at most
// kMaxBatch targets a message (well under rotsyncd's --max-batch-targets,
// message size and target burst, whose excess would end the stream). When
// the server holds a stream back (a principal over its target rate) and
// the open-loop pusher keeps going, the queue is bounded: beyond
// kMaxQueued, pushes are dropped and counted (dropped()), which the run
// reports as error CLIENT_QUEUE_FULL.
class WriteQueue {
 public:
  static constexpr std::size_t kMaxBatch = 10'000;
  static constexpr std::size_t kMaxQueued = 1'000'000;

  // True: the caller must start a write with `batch` now.
  bool enqueue(PendingTarget t, std::vector<PendingTarget>& batch) {
    std::lock_guard lock(mu_);
    if (dead_) return false;
    if (queue_.size() >= kMaxQueued) {
      ++dropped_;
      return false;
    }
    queue_.push_back(t);
    if (writing_) return false;
    writing_ = true;
    take(batch);
    return true;
  }
  enum class Next { kWrite, kIdle, kWritesDone };
  // After a write completed.
  Next next(std::vector<PendingTarget>& batch) {
    std::lock_guard lock(mu_);
    if (!queue_.empty() && !dead_) {
      take(batch);
      return Next::kWrite;
    }
    writing_ = false;
    if (closing_ && !done_sent_) {
      done_sent_ = true;
      return Next::kWritesDone;
    }
    return Next::kIdle;
  }
  // True: the caller must call StartWritesDone now.
  bool close() {
    std::lock_guard lock(mu_);
    closing_ = true;
    if (writing_ || done_sent_) return false;
    done_sent_ = true;
    return true;
  }
  // The stream failed: drop what is queued and refuse more.
  void kill() {
    std::lock_guard lock(mu_);
    dead_ = true;
    queue_.clear();
  }
  // Pushes refused because the queue was full.
  std::uint64_t dropped() const {
    std::lock_guard lock(mu_);
    return dropped_;
  }
  // Write in flight before the first enqueue (Sync's subscribe message).
  void mark_writing() {
    std::lock_guard lock(mu_);
    writing_ = true;
  }

 private:
  // The first kMaxBatch queued, in order (mu_ held).
  void take(std::vector<PendingTarget>& batch) {
    const std::size_t n = std::min(queue_.size(), kMaxBatch);
    batch.assign(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(n));
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(n));
  }

  mutable std::mutex mu_;
  std::deque<PendingTarget> queue_;
  std::uint64_t dropped_ = 0;
  bool writing_ = false;
  bool closing_ = false;
  bool done_sent_ = false;
  bool dead_ = false;
};

struct Room {
  std::string id;
  std::size_t index = 0;  // in the run's rooms
  bool created = false;
  std::vector<std::unique_ptr<PushSlot>> slots;  // the turning objects
  std::unordered_map<std::string, std::uint32_t> slot_of;
  std::mutex push_mu;  // writers of slots
  std::vector<Subscriber*> subscribers;
  std::atomic<std::uint64_t> sync_round_robin{0};

  // A new target for slots[i]; sent_wall_us 0 until stamped.
  void publish(PushSlot& s, std::uint64_t push_id, const Quat& q, std::int64_t intended_us,
               std::int64_t sent_wall_us) {
    std::lock_guard lock(push_mu);
    const std::uint32_t seq = s.seq.load(std::memory_order_relaxed);
    s.seq.store(seq + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    s.push_id.store(push_id, std::memory_order_relaxed);
    s.x.store(q.x, std::memory_order_relaxed);
    s.y.store(q.y, std::memory_order_relaxed);
    s.z.store(q.z, std::memory_order_relaxed);
    s.w.store(q.w, std::memory_order_relaxed);
    s.intended_us.store(intended_us, std::memory_order_relaxed);
    s.sent_wall_us.store(sent_wall_us, std::memory_order_relaxed);
    s.seq.store(seq + 2, std::memory_order_release);
  }
  // The push went out (if it is still the slot's latest).
  void stamp_sent(PushSlot& s, std::uint64_t push_id, std::int64_t wall_us) {
    std::lock_guard lock(push_mu);
    if (s.push_id.load(std::memory_order_relaxed) != push_id) return;
    const std::uint32_t seq = s.seq.load(std::memory_order_relaxed);
    s.seq.store(seq + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    s.sent_wall_us.store(wall_us, std::memory_order_relaxed);
    s.seq.store(seq + 2, std::memory_order_release);
  }
};

// What one subscriber measured since the collector last drained it.
struct Interval {
  std::uint64_t frames = 0;
  std::uint64_t updates = 0;
  std::uint64_t bytes = 0;       // gRPC messages
  std::uint64_t wire_bytes = 0;  // with gRPC's and HTTP/2's framing (see Report)
  Histogram gap;
  Histogram staleness;
  Histogram push_to_visible;

  void merge_and_reset(Interval& from) {
    frames += from.frames;
    updates += from.updates;
    bytes += from.bytes;
    wire_bytes += from.wire_bytes;
    gap.merge(from.gap);
    staleness.merge(from.staleness);
    push_to_visible.merge(from.push_to_visible);
    from.frames = from.updates = from.bytes = from.wire_bytes = 0;
    from.gap.reset();
    from.staleness.reset();
    from.push_to_visible.reset();
  }
};

// The state the run shares with reactors and the pusher.
struct Shared {
  ErrorCounts errors;
  StreamTracker streams;
  std::atomic<bool> stopping{false};     // teardown: stream ends are expected
  std::atomic<std::int64_t> measure_start_us{INT64_MAX};  // steady
  std::atomic<std::int64_t> measure_end_us{INT64_MAX};
  std::atomic<std::uint64_t> pushes_visible{0};
  std::atomic<int> first_frames{0};  // subscribers that got their snapshot
  // --resume: calls reopened, and their first frames by kind.
  std::atomic<std::uint64_t> resumes{0};
  std::atomic<std::uint64_t> resumes_coalesced{0};
  std::atomic<std::uint64_t> resumes_snapshot{0};
  // Subscriber streams whose frames ended before teardown. Their status is
  // counted in `errors` at OnDone, which for a Sync stream waits for its
  // hold; this shows them in the progress line at once.
  std::atomic<int> streams_ended_early{0};
  // The bearer token of every call and stream (--token, --token-file);
  // empty: none. Set before the first call; called from any thread.
  client::TokenSource token;
  // What every subscriber asks for (LoadOptions); set before the first stream.
  struct Subscription {
    bool compact = false;
    bool segments = false;
    double max_error_deg = 0;
    std::uint32_t frame_interval_ticks = 1;
  } subscription;
};

}  // namespace rotsync::load::internal
