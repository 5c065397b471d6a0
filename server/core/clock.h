// Time for the simulation core. The core never reads a clock: it is handed
// the time. Whoever drives it (rotsyncd's tick thread, a test) asks a Clock.
//
// Time is a monotonic count of nanoseconds from an arbitrary origin (a
// steady clock), never wall-clock time: it does not jump when the system
// clock is set.
#pragma once

#include <chrono>
#include <cstdint>

namespace rotsync::core {

using Nanos = std::chrono::nanoseconds;

class Clock {
 public:
  virtual ~Clock() = default;
  // Monotonic: never decreases between calls. Thread-safe.
  virtual Nanos now() const = 0;
};

// A clock that moves only when told to, for tests and simulations.
// Not thread-safe: one thread sets it.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(Nanos start = Nanos(0)) : now_(start) {}
  Nanos now() const override { return now_; }
  void advance(Nanos by) { now_ += by; }
  void set(Nanos to) { now_ = to; }

 private:
  Nanos now_;
};

}  // namespace rotsync::core
