// rotsync::wire's SEGMENTS pieces. The bound is checked, for every
// precision and for floats, against 100,000 random turns (fixed seed; a
// third of them within a degree of 180, where the interpolation's error is
// largest and the sign of the target matters) evaluated at a random point
// of the arc from quantised endpoints, against the same point of the exact
// arc.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "rotsync/math/quaternion.h"
#include "rotsync/wire/segments.h"

namespace rotsync::wire {
namespace segments_test {
namespace {

glm::dquat random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  for (;;) {
    const glm::dquat q(n(rng), n(rng), n(rng), n(rng));
    const double len = glm::length(q);
    if (len > 1e-6) return q / len;
  }
}

glm::quat to_float(const glm::dquat& q) { return glm::quat(q); }

// A target `deg_3d` degrees of 3D angle from `s`, about a random axis.
glm::dquat turned(const glm::dquat& s, double deg_3d, std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  glm::dvec3 axis(n(rng), n(rng), n(rng));
  axis /= glm::length(axis);
  const double half = deg_3d * math::kPi / 360;
  const glm::dquat r(std::cos(half), std::sin(half) * axis.x, std::sin(half) * axis.y,
                     std::sin(half) * axis.z);
  return r * s;
}

double angle_3d(const glm::dquat& a, const glm::dquat& b) {
  return math::angle_between(math::Quat(a), math::Quat(b));
}

// The exact point of the arc s -> t (float endpoints, as the server stores
// them; t sign-aligned) at fraction x.
glm::dquat exact_at(const glm::quat& s, const glm::quat& t, double x) {
  Turn exact;
  exact.start = glm::dquat(s);
  exact.target = glm::dquat(t);
  exact.fraction = x;
  exact.steps = 2;
  return turn_at_tick(exact, 1);
}

// What a client evaluates from the wire: the endpoints quantised and read
// back, the target negated as the encoder's rule says.
glm::dquat client_at(const glm::quat& s, const glm::quat& t, double x, int bits) {
  std::string bytes;
  BitWriter out(bytes);
  put_segment_orientation(out, s, bits);
  put_segment_orientation(out, t, bits);
  out.finish();
  BitReader in(bytes);
  Turn turn;
  turn.start = *get_segment_orientation(in, bits);
  turn.target = *get_segment_orientation(in, bits);
  if (bits != kFloatComponentBits && smallest_three_sign(s) != smallest_three_sign(t)) {
    turn.target = -turn.target;
  }
  turn.fraction = x;
  turn.steps = 2;
  return turn_at_tick(turn, 1);
}

class SegmentsBoundTest : public ::testing::TestWithParam<int> {};

TEST_P(SegmentsBoundTest, HoldsAtEveryPointOfRandomTurns) {
  const int bits = GetParam();
  std::mt19937_64 rng(20261221 + static_cast<unsigned>(bits));
  std::uniform_real_distribution<double> unit(0, 1);
  double worst = 0, worst_near_180 = 0;
  for (int i = 0; i < 100'000; ++i) {
    const glm::dquat s = random_unit(rng);
    const bool near_180 = i % 3 == 0;
    const double deg = near_180 ? 179 + unit(rng) : 180 * unit(rng);
    glm::dquat t = turned(s, deg, rng);
    if (glm::dot(s, t) < 0) t = -t;  // the server's sign alignment
    const glm::quat sf = to_float(s), tf = to_float(t);
    const double x = unit(rng);
    const double e = angle_3d(exact_at(sf, tf, x), client_at(sf, tf, x, bits));
    worst = std::max(worst, e);
    if (near_180) worst_near_180 = std::max(worst_near_180, e);
  }
  const double bound = segments_max_error_rad(bits);
  EXPECT_LE(worst, bound) << bits << " bits";
  if (bits != kFloatComponentBits) {
    // Not far above the truth: the endpoints' own bound is reached.
    EXPECT_GE(worst, max_error_rad(bits) * 0.6) << bits << " bits: the bound is loose";
    // Without the negate bit a turn near 180 degrees may go the other way
    // round: errors near 180 degrees would then be huge.
    EXPECT_LE(worst_near_180, bound) << bits << " bits";
  }
  RecordProperty("max_error_deg_measured", std::to_string(worst * 180 / math::kPi));
}

INSTANTIATE_TEST_SUITE_P(EveryPrecision, SegmentsBoundTest,
                         ::testing::Values(4, 5, 6, 8, 10, 11, 12, 14, 16, kFloatComponentBits));

TEST(SegmentsBits, PicksTheFewestBitsWithinTheAskedError) {
  EXPECT_EQ(segments_bits_for(0.3), 11);  // sqrt(2) x 0.1375 + margin: 0.1946
  for (int bits = kMinComponentBits; bits <= kMaxComponentBits; ++bits) {
    EXPECT_EQ(segments_bits_for(segments_max_error_deg(bits)), bits);
    if (bits > kMinComponentBits) {
      EXPECT_LT(segments_max_error_rad(bits), segments_max_error_rad(bits - 1));
    }
  }
  EXPECT_EQ(segments_bits_for(0.001), kFloatComponentBits);
  EXPECT_EQ(segments_bits_for(segments_max_error_deg(kFloatComponentBits)), kFloatComponentBits);
  EXPECT_FALSE(segments_bits_for(0.0005).has_value());
  EXPECT_FALSE(segments_bits_for(0).has_value());
  EXPECT_FALSE(segments_bits_for(-1).has_value());
  EXPECT_FALSE(segments_bits_for(std::numeric_limits<double>::quiet_NaN()).has_value());
}

TEST(TurnAtTick, StartsAtItsOriginAndLandsExactlyOnItsTarget) {
  std::mt19937_64 rng(3);
  Turn turn;
  turn.origin = 100;
  turn.start = random_unit(rng);
  turn.target = turned(turn.start, 90, rng);
  turn.steps = 7;
  turn.fraction = 1.0 / 6.5;
  EXPECT_EQ(turn_at_tick(turn, 50), turn.start);
  EXPECT_EQ(turn_at_tick(turn, 100), turn.start);
  EXPECT_EQ(turn_at_tick(turn, 107), turn.target);
  EXPECT_EQ(turn_at_tick(turn, 1'000'000), turn.target);
  // Constant speed: every step the same angle.
  for (double tick = 101; tick < 107; ++tick) {
    EXPECT_NEAR(angle_3d(turn_at_tick(turn, tick - 1), turn_at_tick(turn, tick)),
                angle_3d(turn.start, turn.target) / 6.5, 1e-12);
  }
}

TEST(TurnAtTick, AZeroArcIsNeverNaN) {
  Turn turn;
  turn.start = turn.target = glm::dquat(0.5, 0.5, 0.5, 0.5);
  turn.steps = 3;
  turn.fraction = 0.4;
  const glm::dquat q = turn_at_tick(turn, 1);
  EXPECT_NEAR(glm::length(q), 1, 1e-15);
  EXPECT_LT(angle_3d(q, turn.start), 1e-12);
}

TEST(TurnRecord, RoundTripsEveryField) {
  std::string bytes;
  put_turn_record(bytes, {1, 189, false, 0.005291f});
  put_turn_record(bytes, {123456789, 0x7fffffff, true, 3.5f});
  std::size_t at = 0;
  TurnRecord a, b;
  std::string error;
  ASSERT_TRUE(get_turn_record(bytes, at, a, &error)) << error;
  ASSERT_TRUE(get_turn_record(bytes, at, b, &error)) << error;
  EXPECT_EQ(at, bytes.size());
  EXPECT_EQ(a.step_now, 1u);
  EXPECT_EQ(a.steps, 189u);
  EXPECT_FALSE(a.negate);
  EXPECT_EQ(a.fraction, 0.005291f);
  EXPECT_EQ(b.step_now, 123456789u);
  EXPECT_EQ(b.steps, 0x7fffffffu);
  EXPECT_TRUE(b.negate);
  EXPECT_EQ(b.fraction, 3.5f);
}

TEST(TurnRecord, RefusesWhatNoEncoderWrites) {
  const auto refused = [](const std::string& bytes, const std::string& reason) {
    std::size_t at = 0;
    TurnRecord r;
    std::string error;
    EXPECT_FALSE(get_turn_record(bytes, at, r, &error)) << reason;
    EXPECT_NE(error.find(reason), std::string::npos) << error;
  };
  std::string zero_steps;
  put_turn_record(zero_steps, {1, 0, true, 0.5f});
  refused(zero_steps, "steps");
  std::string nan;
  put_turn_record(nan, {1, 5, false, std::numeric_limits<float>::quiet_NaN()});
  refused(nan, "fraction");
  std::string negative;
  put_turn_record(negative, {1, 5, false, -0.25f});
  refused(negative, "fraction");
  std::string whole;
  put_turn_record(whole, {1, 5, false, 0.25f});
  refused(whole.substr(0, whole.size() - 1), "truncated fraction");
  refused(whole.substr(0, 1), "varint");
  refused(std::string(11, '\xff'), "varint");
  // Steps past 2^31 - 1 (the server's most).
  std::string big;
  put_turn_record(big, {1, 0, false, 0.5f});
  big[1] = '\x80';
  big.insert(2, "\x80\x80\x80\x10");  // 2 steps + negate = 2^32
  refused(big, "steps");
}

TEST(SegmentOrientation, FloatsKeepTheirSignAndHostileOnesDecodeToUnit) {
  std::string bytes;
  BitWriter out(bytes);
  const glm::quat q(-0.5f, 0.5f, -0.5f, 0.5f);  // (w, x, y, z)
  put_segment_orientation(out, q, kFloatComponentBits);
  put_segment_orientation(out, glm::quat(0, 0, 0, 0), kFloatComponentBits);
  out.finish();
  ASSERT_EQ(bytes.size(), 32u);
  BitReader in(bytes);
  EXPECT_EQ(*get_segment_orientation(in, kFloatComponentBits), glm::dquat(q));
  EXPECT_EQ(*get_segment_orientation(in, kFloatComponentBits), glm::dquat(1, 0, 0, 0));
  EXPECT_FALSE(get_segment_orientation(in, kFloatComponentBits).has_value());
}

TEST(SmallestThreeSign, IsTheSignTheEncoderSends) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 1000; ++i) {
    const glm::quat q = to_float(random_unit(rng));
    std::string bytes;
    BitWriter out(bytes);
    put_orientation(out, q, 16);
    out.finish();
    BitReader in(bytes);
    const glm::dquat decoded = *get_orientation(in, 16);
    EXPECT_GT(glm::dot(decoded, glm::dquat(q)) * smallest_three_sign(q), 0.99);
  }
}

}  // namespace
}  // namespace segments_test
}  // namespace rotsync::wire
