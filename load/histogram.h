// rotsync::load::Histogram: an HDR-style log-bucketed histogram of
// non-negative integer values, in MICROSECONDS wherever the harness uses it
// (the type itself is unit-agnostic).
//
// Layout: values 0..127 each have their own bucket (exact); above that,
// every power of two [2^k, 2^(k+1)) is split into 128 equal linear
// sub-buckets. A bucket's width is therefore at most 1/128 of its lower
// bound, and a value read back (a percentile, a bucket's midpoint) is within
// 0.4% of every value recorded into that bucket (< 1% as the harness needs).
// The whole uint64 range is covered (7,424 buckets at most); the bucket
// array grows only as far as the largest value recorded, so a histogram of
// sub-second latencies costs about 14 KiB.
//
// count(), min(), max() and mean() are exact (mean to double precision);
// percentile() is exact up to the bucket resolution above.
//
// Thread-safety: none. A Histogram is a value (copyable, movable); callers
// that record from one thread and read from another must lock.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rotsync::load {

class Histogram {
 public:
  // Linear sub-buckets per power of two: 2^kSubBucketBits.
  static constexpr int kSubBucketBits = 7;
  static constexpr std::uint64_t kSubBuckets = std::uint64_t{1} << kSubBucketBits;

  // One bucket: every value in [low, high] (inclusive) counts here.
  struct Bucket {
    std::uint64_t low = 0;
    std::uint64_t high = 0;
    std::uint64_t count = 0;
  };

  // Adds `value` `times` times (times 0 is a no-op).
  void record(std::uint64_t value, std::uint64_t times = 1);
  // Adds every value of `other`, exactly as if recorded here.
  void merge(const Histogram& other);
  // Empties it.
  void reset();

  std::uint64_t count() const noexcept { return count_; }
  bool empty() const noexcept { return count_ == 0; }
  // 0 when empty.
  std::uint64_t min() const noexcept { return count_ == 0 ? 0 : min_; }
  std::uint64_t max() const noexcept { return max_; }
  // Arithmetic mean; 0 when empty.
  double mean() const noexcept;

  // The value at percentile p (0 <= p <= 100; clamped outside): the
  // smallest recorded value v such that at least p% of the values are <= v,
  // as its bucket's midpoint clamped to [min(), max()]. So percentile(0) is
  // min(), percentile(100) is max(), and one-value histograms are exact.
  // 0 when empty.
  std::uint64_t percentile(double p) const noexcept;

  // The non-empty buckets, lowest first.
  std::vector<Bucket> buckets() const;

  // The bucket layout, exposed for tests and charts.
  static std::size_t index_of(std::uint64_t value) noexcept;
  static std::uint64_t bucket_low(std::size_t index) noexcept;
  static std::uint64_t bucket_high(std::size_t index) noexcept;

 private:
  std::vector<std::uint64_t> counts_;
  std::uint64_t count_ = 0;
  std::uint64_t min_ = 0;  // meaningful only when count_ > 0
  std::uint64_t max_ = 0;
  long double sum_ = 0;    // long double: sums of uint64 values overflow
};

}  // namespace rotsync::load
