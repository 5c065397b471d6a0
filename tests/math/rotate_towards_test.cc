#include "rotsync/math/rotate_towards.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "random.h"
#include "rotsync/math/quaternion.h"
#include "tutorial_reference.h"

namespace rotsync::math {
namespace {

using testing::kPropertyCases;
using testing::random_quat;
using testing::Rng;
using testing::uniform;
namespace tutorial = testing::tutorial;

bool bit_equal(const Quat& a, const Quat& b) {
  return std::memcmp(&a, &b, sizeof(Quat)) == 0;
}

bool finite(const Quat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) &&
         std::isfinite(q.w);
}

Quat from_float(const glm::quat& q) { return Quat(q); }
glm::quat to_float(const Quat& q) { return glm::quat(q); }

// Rounding slack for "never exceeds the limit": relative to the limit, plus
// an absolute floor for limits near zero.
double slack(double max_angle) { return max_angle * 1e-12 + 1e-15; }

// Counts steps whose 3D angle exceeds the limit, over random current/target
// pairs and limits between 0.01 and 60 degrees.
template <typename Step>
int count_overlong_steps(Step step, int cases, double tolerance_rel) {
  Rng rng(7);
  int bad = 0;
  for (int n = 0; n < cases; ++n) {
    const Quat a = random_quat(rng), b = random_quat(rng);
    const double max = testing::radians(uniform(rng, 0.01, 60));
    const Quat next = step(a, b, max);
    if (!(angle_between(a, next) <= max * (1 + tolerance_rel) + 1e-15)) ++bad;
  }
  return bad;
}

TEST(RotateTowards, KnownStepAboutOneAxis) {
  const Quat start = identity();
  const Quat target = *from_axis_angle(Vec3(0, 0, 1), testing::radians(90));
  const Quat step = rotate_towards(start, target, testing::radians(10));
  const AxisAngle aa = to_axis_angle(step);
  EXPECT_NEAR(testing::degrees(aa.angle_rad), 10.0, 1e-12);
  EXPECT_NEAR(aa.axis.z, 1.0, 1e-12);
}

TEST(RotateTowards, StepNeverExceedsLimit) {
  EXPECT_EQ(count_overlong_steps(rotate_towards, kPropertyCases, 1e-12), 0);
}

// MATH_NOTES: the tutorial compares the limit with the half-angle and turns
// 1.3-2x too fast.
TEST(RotateTowards, TutorialStepsTooFar) {
  auto tutorial = [](const Quat& a, const Quat& b, double max) {
    return from_float(tutorial::RotateTowards(to_float(a), to_float(b),
                                              static_cast<float>(max)));
  };
  EXPECT_GT(count_overlong_steps(tutorial, 1000, 1e-3), 500);
  // From rest toward a 90-degree turn, 1 degree per step: the tutorial turns
  // about 1.8 degrees.
  const Quat target = *from_axis_angle(Vec3(0, 1, 0), testing::radians(90));
  const double tutorial_step = angle_between(
      identity(), tutorial(identity(), target, testing::radians(1)));
  EXPECT_GT(testing::degrees(tutorial_step), 1.7);
  EXPECT_NEAR(testing::degrees(angle_between(
                  identity(), rotate_towards(identity(), target,
                                             testing::radians(1)))),
              1.0, 1e-12);
}

// MATH_NOTES: cos > 0.9999 makes the tutorial snap up to 1.62 degrees.
TEST(RotateTowards, NoSnapNearTarget) {
  const double limit = testing::radians(0.1);
  const Quat target = *from_axis_angle(Vec3(1, 0, 0), testing::radians(1.5));
  const Quat ours = rotate_towards(identity(), target, limit);
  EXPECT_LE(angle_between(identity(), ours), limit + slack(limit));
  const Quat theirs = from_float(tutorial::RotateTowards(
      to_float(identity()), to_float(target), static_cast<float>(limit)));
  EXPECT_GT(angle_between(identity(), theirs), 10 * limit);
}

// The distance to the target falls every step, arrival takes exactly
// ceil(angle / max) steps, and the arrived value is the (sign-aligned)
// target bit for bit and stays.
TEST(RotateTowards, ArrivesInCeilStepsExactlyAndStays) {
  Rng rng(11);
  int checked = 0;
  while (checked < kPropertyCases) {
    const Quat start = random_quat(rng), target = random_quat(rng);
    const double angle = angle_between(start, target);
    const double max = angle / uniform(rng, 0.5, 40.0);
    const double ratio = angle / max;
    // Where angle / max is within rounding of an integer, the count is
    // legitimately either neighbour.
    if (std::abs(ratio - std::round(ratio)) < 1e-6) continue;
    ++checked;
    const std::uint64_t expected = steps_to_arrive(angle, max);
    const Quat aligned =
        glm::dot(start, target) < 0 ? -target : target;
    Quat q = start;
    double remaining = angle;
    std::uint64_t steps = 0;
    while (!bit_equal(q, aligned)) {
      q = rotate_towards(q, target, max);
      ++steps;
      const double r = angle_between(q, target);
      ASSERT_LT(r, remaining) << "step " << steps;
      remaining = r;
      ASSERT_LE(steps, expected);
    }
    ASSERT_EQ(steps, expected) << "angle " << angle << " max " << max;
    ASSERT_TRUE(bit_equal(rotate_towards(q, target, max), aligned));
  }
}

TEST(RotateTowards, NegatedTargetGivesIdenticalBits) {
  Rng rng(13);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat a = random_quat(rng), b = random_quat(rng);
    const double max = testing::radians(uniform(rng, 0.001, 200));
    ASSERT_TRUE(bit_equal(rotate_towards(a, b, max), rotate_towards(a, -b, max)));
  }
}

// MATH_NOTES: for q2 close to -q1 the tutorial takes acos of a number above
// 1 and returns NaN (here in about 4% of float pairs (q, -q)).
TEST(RotateTowards, OppositeSignNeverNaN) {
  Rng rng(17);
  int tutorial_nans = 0;
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat q = random_quat(rng);
    const double max = testing::radians(uniform(rng, 0.01, 10));
    const Quat r = rotate_towards(q, -q, max);
    ASSERT_TRUE(finite(r));
    ASSERT_TRUE(bit_equal(r, q));  // already there: -(-q) is q exactly
    if (n < 1000) {
      const glm::quat f = to_float(q);
      const glm::quat t = tutorial::RotateTowards(f, -f, static_cast<float>(max));
      if (std::isnan(t.w)) ++tutorial_nans;
    }
  }
  EXPECT_GT(tutorial_nans, 10);
}

TEST(RotateTowards, NeverNaNForFiniteUnitInputs) {
  Rng rng(19);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat a = random_quat(rng);
    // Targets at every distance, including a hair from a and from -a.
    const double eps = std::pow(10.0, -uniform(rng, 1, 15));
    const Quat near = normalized(a + eps * random_quat(rng));
    const Quat b = n % 3 == 0 ? near : n % 3 == 1 ? -near : random_quat(rng);
    const double max = std::pow(10.0, -uniform(rng, 0, 12));
    ASSERT_TRUE(finite(rotate_towards(a, b, max)));
  }
}

// MATH_NOTES: maxAngle < 0.001 makes the tutorial return q1, so slow objects
// never move.
TEST(RotateTowards, TinyLimitsStillMove) {
  Rng rng(23);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat a = random_quat(rng), b = random_quat(rng);
    const double max = std::pow(10.0, -uniform(rng, 3, 10));  // 1e-10..1e-3
    if (angle_between(a, b) <= max) continue;
    const double step = angle_between(a, rotate_towards(a, b, max));
    ASSERT_NEAR(step, max, max * 1e-6 + 1e-15);
  }
  // 3 degrees per second at 60 Hz.
  const double slow = testing::radians(3.0) / 60;
  const Quat target = *from_axis_angle(Vec3(0, 1, 0), 1.0);
  EXPECT_GT(angle_between(identity(), rotate_towards(identity(), target, slow)),
            0.99 * slow);
  const glm::quat t = tutorial::RotateTowards(
      to_float(identity()), to_float(target), static_cast<float>(slow));
  EXPECT_EQ(angle_between(identity(), from_float(t)), 0.0);
}

TEST(RotateTowards, ZeroOrNaNLimitDoesNotMoveInfiniteArrives) {
  const Quat a = *from_axis_angle(Vec3(1, 2, 3), 0.3);
  const Quat b = *from_axis_angle(Vec3(-1, 0, 2), 2.0);
  EXPECT_TRUE(bit_equal(rotate_towards(a, b, 0.0), a));
  EXPECT_TRUE(bit_equal(rotate_towards(a, b, -1.0), a));
  EXPECT_TRUE(bit_equal(rotate_towards(a, b, std::nan("")), a));
  EXPECT_TRUE(bit_equal(rotate_towards(a, b, INFINITY), b));
  EXPECT_EQ(steps_to_arrive(1.0, 0.0), UINT64_MAX);
  EXPECT_EQ(steps_to_arrive(0.0, 0.1), 0u);
  EXPECT_EQ(steps_to_arrive(1.0, 0.3), 4u);
  EXPECT_EQ(steps_to_arrive(1.0, 1e-300), UINT64_MAX);
}

TEST(RotateTowards, ChangingTargetMidTurnRespectsLimit) {
  Rng rng(29);
  Quat q = random_quat(rng);
  Quat target = random_quat(rng);
  const double max = testing::radians(2);
  for (int n = 0; n < kPropertyCases; ++n) {
    if (n % 7 == 0) target = random_quat(rng);
    const Quat next = rotate_towards(q, target, max);
    ASSERT_LE(angle_between(q, next), max + slack(max));
    q = next;
  }
}

TEST(RotateTowards, ClosedFormMatchesIteratedSteps) {
  Rng rng(31);
  for (int n = 0; n < 2000; ++n) {
    const Quat start = random_quat(rng), target = random_quat(rng);
    const double hz = 60, speed = uniform(rng, 0.05, 6.0);
    Quat q = start;
    for (int k = 1; k <= 240; ++k) {
      q = rotate_towards(q, target, speed / hz);
      ASSERT_LE(angle_between(q, turn_at(start, target, speed, k / hz)), 1e-9)
          << "tick " << k;
    }
  }
}

// 1e7 steps of a chained turn with targets changing every 1000 steps: the
// norm stays within 1e-6 of 1 (raw float composition drifts 3.3e-2).
TEST(RotateTowards, TenMillionStepsKeepUnitNorm) {
  Rng rng(37);
  Quat q = random_quat(rng);
  Quat target = random_quat(rng);
  double worst = 0;
  for (int n = 0; n < 10'000'000; ++n) {
    if (n % 1000 == 0) target = random_quat(rng);
    q = rotate_towards(q, target, 1e-3);
    worst = std::max(worst, std::abs(testing::norm4(q) - 1));
  }
  EXPECT_LE(worst, 1e-6);
}

}  // namespace
}  // namespace rotsync::math
