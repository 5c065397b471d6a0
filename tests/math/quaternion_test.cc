#include "rotsync/math/quaternion.h"

#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "random.h"
#include "rotsync/math/matrix.h"

namespace rotsync::math {
namespace {

using testing::kPropertyCases;
using testing::radians;
using testing::random_direction;
using testing::random_quat;
using testing::Rng;
using testing::uniform;

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

TEST(Quaternion, FieldOrderIsXYZW) {
  const Quat q = quat_xyzw(1, 2, 3, 4);
  EXPECT_EQ(q.x, 1);
  EXPECT_EQ(q.y, 2);
  EXPECT_EQ(q.z, 3);
  EXPECT_EQ(q.w, 4);
  EXPECT_EQ(identity().w, 1);
}

TEST(Quaternion, FromAxisAngleKnownValues) {
  const Quat q = *from_axis_angle(Vec3(2, 0, 0), radians(90));
  EXPECT_NEAR(q.x, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q.w, std::sqrt(0.5), 1e-15);
  EXPECT_EQ(q.y, 0);
  EXPECT_EQ(q.z, 0);
  // Beyond a half turn the canonical form flips the axis, not the angle.
  const Quat r = *from_axis_angle(Vec3(0, 0, 1), radians(270));
  EXPECT_GE(r.w, 0);
  const AxisAngle aa = to_axis_angle(r);
  EXPECT_NEAR(aa.angle_rad, radians(90), 1e-14);
  expect_vec_near(aa.axis, Vec3(0, 0, -1), 1e-14);
}

TEST(Quaternion, FromAxisAngleRejectsBadAxisAndAngle) {
  auto zero = from_axis_angle(Vec3(0, 0, 0), 1.0);
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().field, "axis");
  EXPECT_NE(zero.error().message.find("zero"), std::string::npos);
  EXPECT_FALSE(from_axis_angle(Vec3(NAN, 0, 1), 1.0).ok());
  auto inf = from_axis_angle(Vec3(0, 0, 1), INFINITY);
  ASSERT_FALSE(inf.ok());
  EXPECT_EQ(inf.error().field, "angle");
}

TEST(Quaternion, AxisAngleRoundTrip) {
  Rng rng(101);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Vec3 axis = random_direction(rng);
    const double angle = uniform(rng, 0, kPi);
    const AxisAngle aa = to_axis_angle(*from_axis_angle(axis, angle));
    ASSERT_NEAR(aa.angle_rad, angle, 1e-12);
    if (angle > 1e-6 && angle < kPi - 1e-6) {
      ASSERT_LT(testing::vector_angle(aa.axis, axis), 1e-9);
    }
  }
}

TEST(Quaternion, ToAxisAngleExactForTinyAngles) {
  for (double angle : {1e-3, 1e-8, 1e-12, 1e-15}) {
    const AxisAngle aa = to_axis_angle(*from_axis_angle(Vec3(0, 1, 0), angle));
    EXPECT_NEAR(aa.angle_rad, angle, angle * 1e-12);
  }
  const AxisAngle id = to_axis_angle(identity());
  EXPECT_EQ(id.angle_rad, 0);
  EXPECT_EQ(id.axis, Vec3(1, 0, 0));
}

TEST(Quaternion, ComposeAppliesFirstThenSecond) {
  const Quat first = *from_axis_angle(Vec3(0, 0, 1), radians(90));   // x -> y
  const Quat second = *from_axis_angle(Vec3(1, 0, 0), radians(90));  // y -> z
  const Vec3 p = rotate(compose(first, second), Vec3(1, 0, 0));
  expect_vec_near(p, Vec3(0, 0, 1), 1e-15);
  // The opposite order lands elsewhere.
  expect_vec_near(rotate(compose(second, first), Vec3(1, 0, 0)), Vec3(0, 1, 0),
                  1e-15);
}

TEST(Quaternion, ComposeMatchesMatrixProduct) {
  Rng rng(103);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat a = random_quat(rng), b = random_quat(rng);
    const Vec3 p = random_direction(rng);
    const Vec3 via_matrices = to_mat3(b) * (to_mat3(a) * p);
    const Vec3 via_quat = rotate(compose(a, b), p);
    ASSERT_LT(glm::length(via_matrices - via_quat), 1e-14);
  }
}

TEST(Quaternion, InverseUndoes) {
  Rng rng(107);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat q = random_quat(rng);
    ASSERT_LT(angle_between(compose(q, inverse(q)), identity()), 1e-14);
  }
}

TEST(Quaternion, RotatePointKnownValuesAndPivot) {
  const Quat q = *from_axis_angle(Vec3(0, 0, 1), radians(90));
  expect_vec_near(rotate(q, Vec3(1, 0, 0)), Vec3(0, 1, 0), 1e-15);
  // About a pivot at (1, 1, 0): (2, 1, 0) -> (1, 2, 0).
  expect_vec_near(rotate_about(q, Vec3(2, 1, 0), Vec3(1, 1, 0)), Vec3(1, 2, 0),
                  1e-15);
  // The pivot itself does not move.
  expect_vec_near(rotate_about(q, Vec3(5, -3, 2), Vec3(5, -3, 2)),
                  Vec3(5, -3, 2), 1e-15);
}

TEST(Quaternion, RotateMatchesMatrixAndKeepsLength) {
  Rng rng(109);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat q = random_quat(rng);
    const Vec3 p = random_direction(rng) * uniform(rng, 0.1, 100);
    const Vec3 r = rotate(q, p);
    ASSERT_NEAR(glm::length(r), glm::length(p), 1e-12 * glm::length(p));
    ASSERT_LT(glm::length(r - to_mat3(q) * p), 1e-12 * glm::length(p));
  }
}

TEST(Quaternion, AngleBetweenKnownSignInvariantAndTiny) {
  const Quat a = *from_axis_angle(Vec3(0, 1, 0), radians(10));
  EXPECT_NEAR(angle_between(identity(), a), radians(10), 1e-15);
  // MATH_NOTES: glm::angle(q) is no distance: for -q60deg it says 300
  // degrees. A distance must say 60.
  EXPECT_NEAR(angle_between(identity(), -a), radians(10), 1e-15);
  const Quat sixty = *from_axis_angle(Vec3(0, 1, 0), radians(60));
  EXPECT_NEAR(angle_between(identity(), -sixty), radians(60), 1e-15);
  EXPECT_NEAR(glm::degrees(glm::angle(-glm::quat(sixty))), 300.0f, 1e-3f);
  EXPECT_EQ(angle_between(a, -a), 0);
  // 2 acos(|dot|) gives 0 below about 1e-8 rad in double; atan2 does not.
  for (double tiny : {1e-7, 1e-9, 1e-12}) {
    const Quat b = *from_axis_angle(Vec3(1, 1, 0), tiny);
    EXPECT_NEAR(angle_between(identity(), b), tiny, tiny * 1e-9);
    const double acos_form = 2 * std::acos(std::min(1.0, std::abs(glm::dot(identity(), b))));
    if (tiny <= 1e-9) {
      EXPECT_GT(std::abs(acos_form - tiny), 0.5 * tiny);
    }
  }
  EXPECT_NEAR(angle_between(identity(), *from_axis_angle(Vec3(0, 0, 1), kPi)),
              kPi, 1e-15);
}

TEST(Quaternion, AngleBetweenIsAMetric) {
  Rng rng(113);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat a = random_quat(rng), b = random_quat(rng), c = random_quat(rng);
    const double ab = angle_between(a, b);
    ASSERT_GE(ab, 0);
    ASSERT_LE(ab, kPi + 1e-15);
    ASSERT_NEAR(ab, angle_between(b, a), 1e-14);
    ASSERT_LE(angle_between(a, c), ab + angle_between(b, c) + 1e-13);
  }
}

TEST(Quaternion, SimilarUsesRadiansTolerance) {
  const Quat a = *from_axis_angle(Vec3(0, 1, 0), radians(1));
  EXPECT_TRUE(similar(identity(), a, radians(1.0001)));
  EXPECT_FALSE(similar(identity(), a, radians(0.9999)));
  EXPECT_TRUE(similar(a, -a, 0));
  // The tutorial's test |dot - 1| < 0.001 calls 5 degrees apart similar and
  // q, -q different.
  const Quat five = *from_axis_angle(Vec3(0, 1, 0), radians(5));
  EXPECT_LT(std::abs(glm::dot(identity(), five) - 1), 0.001);
  EXPECT_FALSE(similar(identity(), five, radians(1)));
}

TEST(Quaternion, SlerpKnownValues) {
  const Quat b = *from_axis_angle(Vec3(0, 0, 1), radians(90));
  const Quat mid = slerp(identity(), b, 0.5);
  EXPECT_NEAR(angle_between(mid, *from_axis_angle(Vec3(0, 0, 1), radians(45))),
              0, 1e-15);
  EXPECT_LT(angle_between(slerp(identity(), b, 0), identity()), 1e-15);
  EXPECT_LT(angle_between(slerp(identity(), b, 1), b), 1e-15);
}

// MATH_NOTES: glm::mix(I, -q10deg, .5) is a 175-degree rotation and
// mix(q, -q, t) the zero quaternion; slerp must take the short way.
TEST(Quaternion, SlerpTakesShortWayAndNeverZero) {
  const Quat ten = *from_axis_angle(Vec3(0, 1, 0), radians(10));
  const Quat ours = slerp(identity(), -ten, 0.5);
  EXPECT_NEAR(testing::degrees(angle_between(identity(), ours)), 5, 1e-12);
  const glm::quat mixed = glm::mix(glm::quat(identity()), -glm::quat(ten), 0.5f);
  EXPECT_GT(testing::degrees(angle_between(identity(), Quat(mixed))), 170);
  Rng rng(127);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat q = random_quat(rng);
    const double t = uniform(rng, 0, 1);
    const Quat s = slerp(q, -q, t);
    ASSERT_NEAR(testing::norm4(s), 1, 1e-15);
    ASSERT_LT(angle_between(s, q), 1e-15);
  }
}

TEST(Quaternion, SlerpConstantSpeedOnShortArc) {
  Rng rng(131);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat a = random_quat(rng);
    // Include pairs a hair apart, where acos-based slerp degrades.
    const double gap = n % 2 ? uniform(rng, 0, kPi) : std::pow(10.0, -uniform(rng, 4, 12));
    const Quat b = compose(a, *from_axis_angle(random_direction(rng), gap));
    const double total = angle_between(a, b);
    const double t = uniform(rng, 0, 1);
    const Quat s = slerp(a, n % 3 ? b : -b, t);
    ASSERT_NEAR(testing::norm4(s), 1, 1e-15);
    ASSERT_NEAR(angle_between(a, s), t * total, 1e-12 + 1e-9 * total);
    ASSERT_NEAR(angle_between(s, b), (1 - t) * total, 1e-12 + 1e-9 * total);
  }
}

TEST(Quaternion, ComposeChainStaysUnit) {
  Rng rng(137);
  Quat q = identity();
  const Quat step = *from_axis_angle(random_direction(rng), 1e-3);
  for (int n = 0; n < 1'000'000; ++n) q = compose(q, step);
  EXPECT_NEAR(testing::norm4(q), 1, 1e-15);
}

}  // namespace
}  // namespace rotsync::math
