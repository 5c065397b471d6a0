// TickSchedule: when a room ticks, on absolute deadlines.
//
// Tick k is due at start + k * period (k = 0, 1, 2, ...), computed from the
// start every time, so the schedule never drifts however long it runs and
// whatever the work costs. When a tick runs late by a period or more, the
// ticks whose deadlines have already passed are skipped and counted as
// missed: the next tick run is the latest one due, never a burst to catch
// up. Tick numbers are deadline numbers, so a skipped tick leaves a gap.
//
// The schedule does not sleep or read a clock; its owner asks it with the
// current time. Thread-safety: none (one owner).
#pragma once

#include <cstdint>
#include <optional>

#include "server/core/clock.h"

namespace rotsync::core {

using Tick = std::uint64_t;

class TickSchedule {
 public:
  // Precondition: 1 <= tick_hz <= 1e6. The period is rounded to whole
  // nanoseconds (60 Hz: 16,666,667 ns).
  TickSchedule(Nanos start, double tick_hz);

  struct Due {
    Tick tick;          // the deadline number to run now
    Nanos deadline;     // start + tick * period: the tick's server time
    Nanos lateness;     // now - deadline, >= 0
    std::uint64_t missed;  // deadlines skipped before this one
  };

  // The tick to run at `now`, if one is due; marks it as run. Ticks whose
  // deadlines passed before the latest due one are skipped and counted.
  std::optional<Due> poll(Nanos now);

  // The deadline of the next tick not yet run.
  Nanos next_deadline() const noexcept { return deadline(next_); }
  Tick next_tick() const noexcept { return next_; }
  Nanos period() const noexcept { return period_; }
  std::uint64_t missed_total() const noexcept { return missed_total_; }

  Nanos deadline(Tick k) const noexcept {
    return start_ + period_ * static_cast<std::int64_t>(k);
  }

 private:
  Nanos start_;
  Nanos period_;
  Tick next_ = 0;
  std::uint64_t missed_total_ = 0;
};

}  // namespace rotsync::core
