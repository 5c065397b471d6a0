// TokenBucket: a rate limit with bursts, in tokens and tokens per second.
//
// The bucket holds at most `burst` tokens and starts full. It refills
// continuously at `rate_per_s` tokens per second of the monotonic clock
// whose readings (core::Nanos) the caller passes in; it never reads a clock.
// A take of n tokens succeeds whole or takes nothing.
//
// Exactness: the level is kept as an integer count of 1 / (1e9 * 2^32)
// token, and the rate as an integer count of those units per nanosecond
// (rate_per_s rounded to a multiple of 2^-32 tokens per second, which is
// exact for every rate with a fraction of up to 32 binary digits: integers,
// halves, quarters...). Refilling is an integer product, so the level at a
// time is the same however many calls came in between, and hours of takes
// at a high rate do not drift (tests/server/limits/token_bucket_test.cc).
//
// Time going backwards (a reading earlier than one already seen, as when
// threads read one clock and reach the bucket out of order) counts as no
// time passed: it never adds tokens, and the bucket keeps refilling from the
// latest reading it has seen.
//
// Thread-safety: none; one owner, or a lock around it (limits::Client).
#pragma once

#include <cstdint>
#include <optional>

#include "server/core/clock.h"

namespace rotsync::limits {

class TokenBucket {
 public:
  // Preconditions: 0 <= rate_per_s <= 1e15, 0 <= burst <= 1e15, both finite.
  // A rate of 0 never refills.
  TokenBucket(double rate_per_s, double burst, core::Nanos now);

  // Takes n tokens (n >= 0, finite) if the bucket holds them at `now`;
  // otherwise takes nothing and returns false.
  bool try_take(double n, core::Nanos now);

  // The earliest time at which n tokens will be there if nothing else is
  // taken: `now` if they already are, std::nullopt if never (n > burst, a
  // rate of 0, or beyond the clock's range). try_take(n, *available_at(n,
  // now)) succeeds; one nanosecond earlier it fails (when the wait is not 0).
  std::optional<core::Nanos> available_at(double n, core::Nanos now) const;

  // The tokens held at `now` (the exact level, rounded to a double).
  double tokens(core::Nanos now) const;
  // Whether the bucket holds `burst` tokens at `now`.
  bool full(core::Nanos now) const;
  // The latest time the bucket has seen (its construction or any call's
  // `now`): it refills from there.
  core::Nanos latest() const noexcept { return last_; }

 private:
  // 128 bits: a level of up to 1e15 tokens in units of 1 / (1e9 * 2^32)
  // token is about 4.3e33 units, a rate of 1e15 per second 4.3e24 units per
  // nanosecond; refills are computed only below fill_ns_, so no product
  // exceeds twice the capacity (the 128-bit limit is 1.7e38).
  __extension__ using Units = __int128;

  static Units to_units(double n);
  Units level_at(core::Nanos now) const;

  Units rate_;            // units per nanosecond
  Units capacity_;        // burst, in units
  std::int64_t fill_ns_;  // nanoseconds from empty to full (saturated); past it, full
  Units level_;           // at last_
  core::Nanos last_;      // the latest time seen
};

}  // namespace rotsync::limits
