// rotsync::wire's COMPACT pieces. The error bound is checked, for every
// precision, against 100,000 random unit quaternions (fixed seed) and the
// worst case the proof names; the measured maximum must stay under the
// bound and come close to it (a bound far above the truth would waste bits).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rotsync/math/quaternion.h"
#include "rotsync/wire/compact.h"

namespace rotsync::wire {
namespace {

glm::quat random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  for (;;) {
    const double x = n(rng), y = n(rng), z = n(rng), w = n(rng);
    const double len = std::sqrt(x * x + y * y + z * z + w * w);
    if (len > 1e-6) {
      return glm::quat(static_cast<float>(w / len), static_cast<float>(x / len),
                       static_cast<float>(y / len), static_cast<float>(z / len));
    }
  }
}

double round_trip_error(const glm::quat& q, int bits) {
  std::string bytes;
  BitWriter out(bytes);
  put_orientation(out, q, bits);
  out.finish();
  EXPECT_EQ(bytes.size(), static_cast<std::size_t>((orientation_bits(bits) + 7) / 8));
  BitReader in(bytes);
  const auto decoded = get_orientation(in, bits);
  EXPECT_TRUE(decoded.has_value());
  return math::angle_between(math::Quat(q), *decoded);
}

class BoundTest : public ::testing::TestWithParam<int> {};

TEST_P(BoundTest, HoldsOverRandomOrientationsAndIsTight) {
  const int bits = GetParam();
  std::mt19937_64 rng(20261221 + static_cast<unsigned>(bits));
  double worst = 0;
  for (int i = 0; i < 100'000; ++i) worst = std::max(worst, round_trip_error(random_unit(rng), bits));
  const double bound = max_error_rad(bits);
  EXPECT_LE(worst, bound) << bits << " bits";
  EXPECT_GE(worst, 0.6 * bound) << bits << " bits: the bound is loose";
  RecordProperty("max_error_deg_measured", std::to_string(worst * 180 / math::kPi));
}

TEST_P(BoundTest, HoldsAtTheWorstCaseOfTheProof) {
  // Largest component 1/2 (all four equal), nudged around.
  const int bits = GetParam();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> nudge(-1e-3, 1e-3);
  for (int i = 0; i < 2000; ++i) {
    glm::dquat q(0.5 + nudge(rng), 0.5 + nudge(rng), 0.5 + nudge(rng), 0.5 + nudge(rng));
    q = glm::normalize(q);
    EXPECT_LE(round_trip_error(glm::quat(q), bits), max_error_rad(bits));
  }
}

INSTANTIATE_TEST_SUITE_P(EveryPrecision, BoundTest,
                         ::testing::Range(kMinComponentBits, kMaxComponentBits + 1));

TEST(ComponentBits, TheFewestBitsThatKeepThePromise) {
  EXPECT_EQ(component_bits_for(kDefaultMaxErrorDeg), 10);
  EXPECT_EQ(orientation_bits(10), 32);  // 4 bytes at the default
  for (int bits = kMinComponentBits; bits <= kMaxComponentBits; ++bits) {
    EXPECT_EQ(component_bits_for(max_error_deg(bits)), bits);
    if (bits > kMinComponentBits) {
      EXPECT_LT(max_error_rad(bits), max_error_rad(bits - 1));
      EXPECT_EQ(component_bits_for(max_error_deg(bits) * 1.0001), bits);
      EXPECT_EQ(component_bits_for(max_error_deg(bits - 1) * 0.9999), bits);
    }
  }
  EXPECT_EQ(component_bits_for(90), kMinComponentBits);
  EXPECT_FALSE(component_bits_for(max_error_deg(kMaxComponentBits) * 0.999).has_value());
  EXPECT_FALSE(component_bits_for(0).has_value());
  EXPECT_FALSE(component_bits_for(-1).has_value());
  EXPECT_FALSE(component_bits_for(std::numeric_limits<double>::quiet_NaN()).has_value());
}

TEST(Bits, WhatIsWrittenIsReadBackAndThenTheReaderStops) {
  std::mt19937_64 rng(3);
  std::vector<std::pair<std::uint32_t, int>> values;
  std::string bytes;
  BitWriter out(bytes);
  std::size_t total = 0;
  for (int i = 0; i < 1000; ++i) {
    const int bits = static_cast<int>(rng() % 33);
    const std::uint32_t v =
        bits == 0 ? 0 : static_cast<std::uint32_t>(rng() & ((std::uint64_t{1} << bits) - 1));
    values.emplace_back(v, bits);
    out.put(v, bits);
    total += static_cast<std::size_t>(bits);
  }
  out.finish();
  EXPECT_EQ(bytes.size(), (total + 7) / 8);
  BitReader in(bytes);
  for (const auto& [v, bits] : values) {
    std::uint32_t got = 0;
    ASSERT_TRUE(in.get(bits, got));
    EXPECT_EQ(got, v);
  }
  std::uint32_t extra = 0;
  EXPECT_FALSE(in.get(8 + (total % 8 == 0 ? 0 : 1) * 8, extra));
}

TEST(Bits, LeastSignificantBitFirst) {
  std::string bytes;
  BitWriter out(bytes);
  out.put(0b01, 2);
  out.put(0x3ff, 10);
  out.finish();
  ASSERT_EQ(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0xfdu);  // 01, then six 1s
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x0fu);  // four 1s, padding
}

std::string index_list(const std::vector<std::uint32_t>& indexes) {
  std::string out;
  IndexListWriter w(out);
  for (const std::uint32_t i : indexes) w.add(i);
  w.finish();
  return out;
}

TEST(IndexList, TheProtosExamples) {
  EXPECT_EQ(index_list({3, 4, 5, 9}), std::string("\x03\x02\x03\x00", 4));
  std::vector<std::uint32_t> all(1000);
  for (std::uint32_t i = 0; i < 1000; ++i) all[i] = i;
  EXPECT_EQ(index_list(all), std::string("\x00\xe7\x07", 3));  // (0, 999)
  EXPECT_EQ(index_list({}), "");
}

TEST(IndexList, RandomSetsRoundTrip) {
  std::mt19937_64 rng(11);
  for (int round = 0; round < 200; ++round) {
    std::vector<std::uint32_t> set;
    std::uint32_t at = static_cast<std::uint32_t>(rng() % 5);
    const int n = static_cast<int>(rng() % 300);
    for (int i = 0; i < n; ++i) {
      set.push_back(at);
      at += 1 + static_cast<std::uint32_t>(rng() % (round % 2 == 0 ? 2 : 100'000));
    }
    std::vector<std::uint32_t> back;
    std::string error;
    ASSERT_TRUE(read_index_list(index_list(set), 1000, back, &error)) << error;
    EXPECT_EQ(back, set);
  }
}

TEST(IndexList, RefusesMalformedAndHostileLists) {
  std::vector<std::uint32_t> out;
  std::string error;
  EXPECT_FALSE(read_index_list(std::string("\x03", 1), 100, out, &error));  // no run
  EXPECT_NE(error.find("truncated"), std::string::npos);
  EXPECT_FALSE(read_index_list(std::string("\x80", 1), 100, out, &error));  // cut varint
  EXPECT_FALSE(read_index_list(std::string(11, '\xff'), 100, out, &error));  // over-long
  // A run of 2^31 indexes: refused by the bound before anything is built.
  EXPECT_FALSE(read_index_list(std::string("\x00\xff\xff\xff\xff\x07", 6), 1000, out, &error));
  EXPECT_NE(error.find("more than 1000"), std::string::npos);
  EXPECT_LT(out.size(), 1000u);
  // Beyond 2^32 - 1.
  EXPECT_FALSE(read_index_list(std::string("\xff\xff\xff\xff\x0f\x00\x00\x00", 8), 1000, out,
                               &error));
  EXPECT_NE(error.find("2^32"), std::string::npos);
  // Exactly the bound is fine.
  EXPECT_TRUE(read_index_list(std::string("\x00\x09", 2), 10, out, &error)) << error;
  EXPECT_EQ(out.size(), 10u);
  EXPECT_FALSE(read_index_list(std::string("\x00\x0a", 2), 10, out, &error));
}

}  // namespace
}  // namespace rotsync::wire
