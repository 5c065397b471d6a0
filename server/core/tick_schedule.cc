#include "server/core/tick_schedule.h"

#include <cassert>
#include <cmath>

namespace rotsync::core {

TickSchedule::TickSchedule(Nanos start, double tick_hz)
    : start_(start),
      period_(static_cast<std::int64_t>(std::llround(1e9 / tick_hz))) {
  assert(tick_hz >= 1 && tick_hz <= 1e6);
}

std::optional<TickSchedule::Due> TickSchedule::poll(Nanos now) {
  if (now < deadline(next_)) return std::nullopt;
  // The latest deadline at or before now; everything between next_ and it
  // is skipped rather than run in a burst.
  const auto latest = static_cast<Tick>((now - start_) / period_);
  const std::uint64_t missed = latest - next_;
  missed_total_ += missed;
  next_ = latest + 1;
  return Due{latest, deadline(latest), now - deadline(latest), missed};
}

}  // namespace rotsync::core
