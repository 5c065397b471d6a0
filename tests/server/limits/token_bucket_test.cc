#include "server/limits/token_bucket.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>

namespace rotsync::limits {
namespace {

using core::Nanos;
using std::chrono::milliseconds;
using std::chrono::seconds;

TEST(TokenBucket, StartsFullAndNeverHoldsMoreThanTheBurst) {
  TokenBucket b(10, 5, Nanos(0));
  EXPECT_TRUE(b.full(Nanos(0)));
  EXPECT_EQ(b.tokens(Nanos(0)), 5);
  EXPECT_EQ(b.tokens(seconds(3600)), 5);  // an hour of refill is capped
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(b.try_take(1, seconds(3600))) << i;
  EXPECT_FALSE(b.try_take(1, seconds(3600)));
  EXPECT_FALSE(b.full(seconds(3600)));
}

TEST(TokenBucket, RefillsContinuouslyAtTheRate) {
  TokenBucket b(10, 100, Nanos(0));
  ASSERT_TRUE(b.try_take(100, Nanos(0)));
  EXPECT_EQ(b.tokens(Nanos(0)), 0);
  EXPECT_EQ(b.tokens(milliseconds(50)), 0.5);  // partial refill
  EXPECT_FALSE(b.try_take(1, milliseconds(50)));
  EXPECT_EQ(b.tokens(milliseconds(50)), 0.5);  // the refused take took nothing
  EXPECT_FALSE(b.try_take(1, milliseconds(100) - Nanos(1)));
  EXPECT_TRUE(b.try_take(1, milliseconds(100)));
  EXPECT_FALSE(b.try_take(1, milliseconds(100)));
  EXPECT_EQ(b.tokens(seconds(10)), 99);
  EXPECT_TRUE(b.full(seconds(10) + milliseconds(100)));
}

TEST(TokenBucket, ARefusedTakeTakesNothing) {
  TokenBucket b(1, 5, Nanos(0));
  ASSERT_TRUE(b.try_take(3, Nanos(0)));
  EXPECT_FALSE(b.try_take(3, Nanos(0)));
  EXPECT_EQ(b.tokens(Nanos(0)), 2);
  EXPECT_TRUE(b.try_take(2, Nanos(0)));
  EXPECT_TRUE(b.try_take(0, Nanos(0)));  // nothing is always there
}

TEST(TokenBucket, FractionalRatesAndTakes) {
  TokenBucket b(0.5, 2, Nanos(0));
  ASSERT_TRUE(b.try_take(2, Nanos(0)));
  EXPECT_FALSE(b.try_take(1, seconds(2) - Nanos(1)));
  EXPECT_TRUE(b.try_take(1, seconds(2)));
  EXPECT_TRUE(b.try_take(0.25, seconds(2) + milliseconds(500)));
  EXPECT_EQ(b.tokens(seconds(2) + milliseconds(500)), 0);
}

TEST(TokenBucket, MoreThanTheBurstIsNeverAvailable) {
  TokenBucket b(1000, 10, Nanos(0));
  EXPECT_FALSE(b.try_take(10.5, seconds(100)));
  EXPECT_EQ(b.available_at(10.5, seconds(100)), std::nullopt);
  EXPECT_EQ(b.tokens(seconds(100)), 10);                      // the refused take took nothing
  EXPECT_EQ(b.available_at(10, seconds(100)), seconds(100));  // the whole burst is
}

TEST(TokenBucket, AZeroRateNeverRefills) {
  TokenBucket b(0, 3, Nanos(0));
  EXPECT_EQ(b.available_at(3, Nanos(0)), Nanos(0));
  ASSERT_TRUE(b.try_take(3, Nanos(0)));
  EXPECT_EQ(b.tokens(seconds(1'000'000)), 0);
  EXPECT_EQ(b.available_at(1, Nanos(0)), std::nullopt);
  EXPECT_FALSE(b.try_take(1, seconds(1'000'000)));
}

TEST(TokenBucket, AvailableAtIsNowWhenTheTokensAreThere) {
  TokenBucket b(1, 5, Nanos(0));
  EXPECT_EQ(b.available_at(5, seconds(7)), seconds(7));
  ASSERT_TRUE(b.try_take(4, seconds(7)));
  EXPECT_EQ(b.available_at(1, seconds(7)), seconds(7));
  EXPECT_EQ(b.available_at(2, seconds(7)), seconds(8));
}

// available_at is the exact nanosecond: a take then succeeds, one
// nanosecond earlier it fails, for rates whose token interval is not a
// whole number of nanoseconds.
TEST(TokenBucket, AvailableAtIsTheFirstNanosecondATakeSucceeds) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> fraction(0, 1);
  for (const double rate : {3.0, 7.0, 1000.0, 1e6 + 0.5, 123456.789, 3e9}) {
    const double burst = 50;
    for (int trial = 0; trial < 200; ++trial) {
      const Nanos start(static_cast<std::int64_t>(fraction(rng) * 1e12));
      TokenBucket a(rate, burst, start);
      ASSERT_TRUE(a.try_take(fraction(rng) * burst, start));
      const double n = 1 + fraction(rng) * (burst - 1);
      const auto at = a.available_at(n, start);
      ASSERT_TRUE(at.has_value());
      if (*at == start) continue;  // already there
      ASSERT_GT(*at, start);
      TokenBucket b = a;  // the same state, for the "one nanosecond earlier" take
      EXPECT_FALSE(b.try_take(n, *at - Nanos(1))) << rate << " " << n;
      EXPECT_TRUE(a.try_take(n, *at)) << rate << " " << n;
    }
  }
}

// A time earlier than one already seen is no time passed: it adds nothing,
// and refilling resumes from the latest time, so nothing is counted twice.
TEST(TokenBucket, TimeGoingBackwardsAddsNothing) {
  TokenBucket b(10, 10, seconds(10));
  ASSERT_TRUE(b.try_take(10, seconds(10)));
  EXPECT_EQ(b.tokens(seconds(5)), 0);
  EXPECT_FALSE(b.try_take(1, seconds(5)));
  EXPECT_EQ(b.latest(), seconds(10));
  // From 10 s, not from 5 s.
  EXPECT_EQ(b.available_at(1, seconds(5)), seconds(10) + milliseconds(100));
  EXPECT_EQ(b.tokens(seconds(10) + milliseconds(100)), 1);
  ASSERT_TRUE(b.try_take(1, seconds(11)));  // 10 tokens refilled, 9 left
  EXPECT_EQ(b.tokens(seconds(10)), 9);      // back again: still 9
  ASSERT_TRUE(b.try_take(9, seconds(10)));  // taken at a stale time
  EXPECT_EQ(b.tokens(seconds(11)), 0);      // ...still counted against 11 s
  EXPECT_EQ(b.tokens(seconds(11) + milliseconds(500)), 5);
  // A stale time before the bucket was made is harmless too.
  TokenBucket c(1, 1, seconds(100));
  EXPECT_TRUE(c.full(Nanos(0)));
  EXPECT_TRUE(c.try_take(1, Nanos(0)));
  EXPECT_FALSE(c.try_take(1, Nanos(0)));
  EXPECT_EQ(c.available_at(1, Nanos(0)), seconds(101));
}

// The level at a time does not depend on how often the bucket was asked in
// between (integer arithmetic: no rounding accumulates per call).
TEST(TokenBucket, TheLevelDoesNotDependOnHowOftenItIsRead) {
  const double rate = 123456.789;
  TokenBucket often(rate, 1e6, Nanos(0));
  TokenBucket once(rate, 1e6, Nanos(0));
  ASSERT_TRUE(often.try_take(1e6, Nanos(0)));
  ASSERT_TRUE(once.try_take(1e6, Nanos(0)));
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::int64_t> step(1, 997);
  Nanos now(0);
  for (int i = 0; i < 1'000'000; ++i) {
    now += Nanos(step(rng));
    EXPECT_FALSE(often.try_take(1e6, now));  // refills up to now, takes nothing
  }
  EXPECT_EQ(often.tokens(now), once.tokens(now));
  EXPECT_EQ(often.available_at(1e6, now), once.available_at(1e6, now));
}

// 1e8 tokens taken one by one, each at the first nanosecond at which it is
// there, over 12.8 simulated minutes at 130,000.5 tokens per second (a
// token every 7692.278 ns: not a whole number of nanoseconds). Every take
// succeeds (the bucket is never slow) and at the end what was granted plus
// what is left is burst + rate * elapsed to within a thousandth of a token
// (it is never fast). Rounding the interval to whole nanoseconds would be
// 0.278 ns per token, about 3,600 tokens off by the end.
TEST(TokenBucket, HundredMillionTakesAtTheRateDoNotDrift) {
  const double rate = 130000.5;  // = 260001 / 2 per second
  const double burst = 10;
  TokenBucket b(rate, burst, Nanos(0));
  ASSERT_TRUE(b.try_take(burst, Nanos(0)));  // empty: no refill is lost to the cap
  constexpr std::uint64_t kTakes = 100'000'000;
  // Token k is there at k / rate = k * 2e9 / 260001 ns; t = ceil of that,
  // kept as a quotient and remainder so that the loop needs no division.
  constexpr std::uint64_t kNum = 2'000'000'000, kDen = 260'001;
  std::uint64_t q = 0, r = 0;
  std::uint64_t refused = 0;
  Nanos t(0);
  for (std::uint64_t k = 1; k <= kTakes; ++k) {
    q += kNum / kDen;
    r += kNum % kDen;
    if (r >= kDen) {
      ++q;
      r -= kDen;
    }
    t = Nanos(static_cast<std::int64_t>(q + (r > 0 ? 1 : 0)));
    if (!b.try_take(1, t)) ++refused;
  }
  EXPECT_EQ(refused, 0u);
  EXPECT_GT(t, seconds(769));  // over twelve minutes
  const double supplied = burst + rate * (static_cast<double>(t.count()) * 1e-9);
  const double granted = burst + static_cast<double>(kTakes - refused);
  EXPECT_NEAR(granted + b.tokens(t), supplied, 1e-3);
  EXPECT_LT(b.tokens(t), 1);
  EXPECT_FALSE(b.try_take(1, t));
}

// More than one token per nanosecond: 2.5e9 per second for ten simulated
// hours, 1e6 at a time every 400 us, all granted, exactly nothing left.
TEST(TokenBucket, HighRatesOverHoursDoNotDrift) {
  TokenBucket b(2.5e9, 1e6, Nanos(0));
  ASSERT_TRUE(b.try_take(1e6, Nanos(0)));
  constexpr std::int64_t kEvery = 400'000;                            // ns
  constexpr std::int64_t kTakes = 36'000LL * 1'000'000'000 / kEvery;  // 10 h
  std::uint64_t refused = 0;
  for (std::int64_t k = 1; k <= kTakes; ++k) {
    if (!b.try_take(1e6, Nanos(k * kEvery))) ++refused;
  }
  const Nanos end(kTakes * kEvery);
  EXPECT_EQ(refused, 0u);
  EXPECT_EQ(b.tokens(end), 0);
  EXPECT_FALSE(b.try_take(1, end));
  EXPECT_FALSE(b.try_take(3, end + Nanos(1)));
  EXPECT_TRUE(b.try_take(2.5, end + Nanos(1)));  // 2.5 tokens a nanosecond
}

}  // namespace
}  // namespace rotsync::limits
