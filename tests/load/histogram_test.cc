#include "load/histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace rotsync::load {
namespace {

// The exact nearest-rank percentile of a sorted vector, the definition
// Histogram::percentile approximates.
std::uint64_t exact_percentile(const std::vector<std::uint64_t>& sorted, double p) {
  if (p <= 0) return sorted.front();
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size()) / 100.0 - 1e-7));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

void expect_within_relative(std::uint64_t got, std::uint64_t want, double tolerance) {
  const double diff = std::abs(static_cast<double>(got) - static_cast<double>(want));
  EXPECT_LE(diff, tolerance * static_cast<double>(want)) << "got " << got << ", want " << want;
}

TEST(Histogram, EmptyReadsZero) {
  Histogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_TRUE(h.empty());
  EXPECT_EQ(h.min(), 0u);
  EXPECT_EQ(h.max(), 0u);
  EXPECT_EQ(h.mean(), 0.0);
  EXPECT_EQ(h.percentile(50), 0u);
  EXPECT_EQ(h.percentile(99.9), 0u);
  EXPECT_TRUE(h.buckets().empty());
}

TEST(Histogram, OneValueIsExactAtEveryPercentile) {
  for (std::uint64_t v : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{127},
                          std::uint64_t{128}, std::uint64_t{16'667}, std::uint64_t{1'000'003}}) {
    Histogram h;
    h.record(v);
    EXPECT_EQ(h.count(), 1u);
    EXPECT_EQ(h.min(), v);
    EXPECT_EQ(h.max(), v);
    EXPECT_EQ(h.mean(), static_cast<double>(v));
    for (double p : {0.0, 1.0, 50.0, 90.0, 99.0, 99.9, 100.0}) {
      EXPECT_EQ(h.percentile(p), v) << "value " << v << " p" << p;
    }
  }
}

TEST(Histogram, SmallValuesAreExact) {
  Histogram h;
  for (std::uint64_t v = 0; v < 128; ++v) h.record(v);
  EXPECT_EQ(h.percentile(50), 63u);  // rank 64 of 0..127
  EXPECT_EQ(h.percentile(100), 127u);
  EXPECT_EQ(h.buckets().size(), 128u);
}

TEST(Histogram, UniformStreamPercentilesWithinOnePercent) {
  Histogram h;
  for (std::uint64_t v = 1; v <= 100'000; ++v) h.record(v);
  EXPECT_EQ(h.count(), 100'000u);
  EXPECT_EQ(h.min(), 1u);
  EXPECT_EQ(h.max(), 100'000u);
  EXPECT_DOUBLE_EQ(h.mean(), 50'000.5);
  expect_within_relative(h.percentile(50), 50'000, 0.01);
  expect_within_relative(h.percentile(90), 90'000, 0.01);
  expect_within_relative(h.percentile(99), 99'000, 0.01);
  expect_within_relative(h.percentile(99.9), 99'900, 0.01);
  EXPECT_EQ(h.percentile(100), 100'000u);
}

TEST(Histogram, KnownOutliersShowInTheTail) {
  // 9,990 samples of 1 ms and 10 of 2 s: p99 is still 1 ms, p99.9 is not.
  Histogram h;
  h.record(1'000, 9'990);
  for (int i = 0; i < 10; ++i) h.record(2'000'000);
  EXPECT_EQ(h.count(), 10'000u);
  expect_within_relative(h.percentile(50), 1'000, 0.01);
  expect_within_relative(h.percentile(99), 1'000, 0.01);
  expect_within_relative(h.percentile(99.9), 1'000, 0.01);  // rank 9,990: the last 1 ms
  expect_within_relative(h.percentile(99.91), 2'000'000, 0.01);
  EXPECT_EQ(h.max(), 2'000'000u);
  EXPECT_NEAR(h.mean(), (9'990.0 * 1'000 + 10 * 2'000'000.0) / 10'000, 1e-6);
}

TEST(Histogram, RandomStreamMatchesExactPercentiles) {
  std::mt19937_64 rng(42);
  std::lognormal_distribution<double> dist(9.0, 1.5);  // long tail around 8 ms
  std::vector<std::uint64_t> values;
  Histogram h;
  for (int i = 0; i < 200'000; ++i) {
    const auto v = static_cast<std::uint64_t>(dist(rng));
    values.push_back(v);
    h.record(v);
  }
  std::sort(values.begin(), values.end());
  for (double p : {1.0, 10.0, 50.0, 90.0, 99.0, 99.9, 99.99}) {
    const std::uint64_t want = exact_percentile(values, p);
    // Bucket resolution: within half a bucket (<= 1/256 relative), plus one
    // for integer rounding of small values.
    const double diff = std::abs(static_cast<double>(h.percentile(p)) - static_cast<double>(want));
    EXPECT_LE(diff, static_cast<double>(want) / 256.0 + 1.0) << "p" << p;
  }
  EXPECT_EQ(h.min(), values.front());
  EXPECT_EQ(h.max(), values.back());
}

TEST(Histogram, MergeEqualsRecordingEverything) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::uint64_t> dist(0, 5'000'000);
  Histogram all, a, b, c;
  for (int i = 0; i < 30'000; ++i) {
    const std::uint64_t v = dist(rng);
    all.record(v);
    (i % 3 == 0 ? a : i % 3 == 1 ? b : c).record(v);
  }
  Histogram merged;
  merged.merge(a);
  merged.merge(Histogram{});  // an empty one changes nothing
  merged.merge(b);
  merged.merge(c);
  EXPECT_EQ(merged.count(), all.count());
  EXPECT_EQ(merged.min(), all.min());
  EXPECT_EQ(merged.max(), all.max());
  EXPECT_DOUBLE_EQ(merged.mean(), all.mean());
  for (double p : {0.0, 50.0, 90.0, 99.0, 99.9, 100.0}) {
    EXPECT_EQ(merged.percentile(p), all.percentile(p)) << "p" << p;
  }
  const auto mb = merged.buckets();
  const auto ab = all.buckets();
  ASSERT_EQ(mb.size(), ab.size());
  for (std::size_t i = 0; i < mb.size(); ++i) {
    EXPECT_EQ(mb[i].low, ab[i].low);
    EXPECT_EQ(mb[i].count, ab[i].count);
  }
}

TEST(Histogram, MergeIntoEmptyTakesMinAndMax) {
  Histogram src;
  src.record(500);
  src.record(70'000);
  Histogram dst;
  dst.merge(src);
  EXPECT_EQ(dst.min(), 500u);
  EXPECT_EQ(dst.max(), 70'000u);
  EXPECT_EQ(dst.count(), 2u);
}

TEST(Histogram, HugeValuesAreCovered) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  Histogram h;
  h.record(kMax);
  h.record(kMax - 1);
  h.record(std::uint64_t{1} << 63);
  h.record(1);
  EXPECT_EQ(h.count(), 4u);
  EXPECT_EQ(h.max(), kMax);
  EXPECT_EQ(h.min(), 1u);
  EXPECT_EQ(h.percentile(100), kMax);
  // The top value's bucket ends exactly at UINT64_MAX.
  const std::size_t top = Histogram::index_of(kMax);
  EXPECT_EQ(Histogram::bucket_high(top), kMax);
  const double p50 = static_cast<double>(h.percentile(50));
  EXPECT_NEAR(p50, std::ldexp(1.0, 63), std::ldexp(1.0, 63) / 128);
  EXPECT_GT(h.mean(), 0.0);
}

TEST(Histogram, BucketLayoutIsContiguousAndWithinResolution) {
  // Every bucket starts one past the previous one's end, and is no wider
  // than 1/128 of its lower bound above the exact range.
  for (std::size_t i = 1; i <= Histogram::index_of(std::numeric_limits<std::uint64_t>::max()); ++i) {
    ASSERT_EQ(Histogram::bucket_low(i), Histogram::bucket_high(i - 1) + 1) << i;
    const std::uint64_t width = Histogram::bucket_high(i) - Histogram::bucket_low(i) + 1;
    if (Histogram::bucket_low(i) >= Histogram::kSubBuckets) {
      ASSERT_LE(width * Histogram::kSubBuckets, Histogram::bucket_low(i)) << i;
    }
  }
  for (std::uint64_t v : {std::uint64_t{0}, std::uint64_t{127}, std::uint64_t{128},
                          std::uint64_t{255}, std::uint64_t{256}, std::uint64_t{999'999}}) {
    const std::size_t i = Histogram::index_of(v);
    EXPECT_LE(Histogram::bucket_low(i), v);
    EXPECT_GE(Histogram::bucket_high(i), v);
  }
}

TEST(Histogram, BucketsSumToCountAndResetEmpties) {
  Histogram h;
  for (std::uint64_t v = 0; v < 10'000; v += 7) h.record(v, 3);
  std::uint64_t total = 0;
  std::uint64_t last_high = 0;
  bool first = true;
  for (const auto& b : h.buckets()) {
    total += b.count;
    if (!first) {
      EXPECT_GT(b.low, last_high);
    }
    first = false;
    last_high = b.high;
  }
  EXPECT_EQ(total, h.count());
  h.record(5, 0);  // zero times: no-op
  EXPECT_EQ(total, h.count());
  h.reset();
  EXPECT_TRUE(h.empty());
  EXPECT_EQ(h.percentile(50), 0u);
  h.record(42);
  EXPECT_EQ(h.min(), 42u);
  EXPECT_EQ(h.percentile(50), 42u);
}

}  // namespace
}  // namespace rotsync::load
