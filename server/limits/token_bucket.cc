#include "server/limits/token_bucket.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace rotsync::limits {
namespace {

// Units per token: 1e9 (nanoseconds per second) times 2^32 (the rate's
// binary fraction), so that a rate in tokens per second becomes an integer
// number of units per nanosecond.
constexpr double kRateScale = 4294967296.0;          // 2^32
constexpr double kUnitsPerToken = 1e9 * kRateScale;  // exact in a double

constexpr std::int64_t kMaxNs = std::numeric_limits<std::int64_t>::max();

}  // namespace

// n tokens in units, rounded to the nearest unit; one token (every RPC)
// without the floating-point conversion. Beyond the largest burst (1e15) n
// is clamped, so that the conversion cannot overflow and the take still
// fails.
TokenBucket::Units TokenBucket::to_units(double n) {
  assert(std::isfinite(n) && n >= 0);
  if (n == 1.0) return static_cast<Units>(1'000'000'000) << 32;
  return static_cast<Units>(std::round(std::min(n, 2e15) * kUnitsPerToken));
}

TokenBucket::TokenBucket(double rate_per_s, double burst, core::Nanos now)
    : rate_(static_cast<Units>(std::round(rate_per_s * kRateScale))),
      capacity_(static_cast<Units>(std::round(burst * kUnitsPerToken))),
      fill_ns_(kMaxNs),
      level_(capacity_),
      last_(now) {
  assert(std::isfinite(rate_per_s) && rate_per_s >= 0 && rate_per_s <= 1e15);
  assert(std::isfinite(burst) && burst >= 0 && burst <= 1e15);
  if (rate_ > 0) {
    // Computed once so that level_at() can tell "full" without a 128-bit
    // division on every call, and never multiplies beyond the capacity.
    const Units fill = (capacity_ + rate_ - 1) / rate_;
    if (fill < static_cast<Units>(kMaxNs)) fill_ns_ = static_cast<std::int64_t>(fill);
  }
}

TokenBucket::Units TokenBucket::level_at(core::Nanos now) const {
  // Earlier than a time already seen: no time passed.
  if (now <= last_ || rate_ == 0) return level_;
  // In 128 bits: readings far apart (any origin) cannot overflow.
  const Units dt = static_cast<Units>(now.count()) - last_.count();
  // From any level, fill_ns_ refills the whole capacity.
  if (dt >= fill_ns_) return capacity_;
  // dt < ceil(capacity / rate), so dt * rate < capacity + rate: no overflow.
  const Units level = level_ + dt * rate_;
  return level < capacity_ ? level : capacity_;
}

bool TokenBucket::try_take(double n, core::Nanos now) {
  const Units need = to_units(n);
  const Units level = level_at(now);
  // Refill up to now even when the take fails: the level at a time does not
  // depend on the calls in between (integer arithmetic), so this only
  // moves the reference point forward.
  level_ = level;
  if (now > last_) last_ = now;
  if (need > level) return false;
  level_ = level - need;
  return true;
}

std::optional<core::Nanos> TokenBucket::available_at(double n, core::Nanos now) const {
  const Units need = to_units(n);
  if (need > capacity_) return std::nullopt;
  const Units level = level_at(now);
  if (need <= level) return now;
  if (rate_ == 0) return std::nullopt;
  // The refill runs from the latest time seen, which is later than `now`
  // when time went backwards.
  const core::Nanos from = now > last_ ? now : last_;
  const Units wait = (need - level + rate_ - 1) / rate_;  // ceil: enough, and 1 ns less is not
  if (wait > static_cast<Units>(kMaxNs) - from.count()) return std::nullopt;
  return from + core::Nanos(static_cast<std::int64_t>(wait));
}

double TokenBucket::tokens(core::Nanos now) const {
  return static_cast<double>(level_at(now)) / kUnitsPerToken;
}

bool TokenBucket::full(core::Nanos now) const { return level_at(now) == capacity_; }

}  // namespace rotsync::limits
