#include "rotsync/math/validate.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rotsync::math {
namespace {

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Validate, FiniteNamesFieldAndValue) {
  EXPECT_TRUE(check_finite(1.5, "speed").ok());
  auto r = check_finite(NAN, "speed");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().field, "speed");
  EXPECT_TRUE(contains(r.error().message, "NaN"));
  EXPECT_TRUE(contains(check_finite(-INFINITY, "x").error().message, "-inf"));
  EXPECT_EQ(r.error().to_string(), "speed: " + r.error().message);
}

TEST(Validate, NonNegative) {
  EXPECT_EQ(*check_non_negative(0.0, "max_speed"), 0.0);
  auto r = check_non_negative(-0.25, "max_speed");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "-0.25"));
  EXPECT_FALSE(check_non_negative(INFINITY, "max_speed").ok());
}

TEST(Validate, DirectionNormalisesAndRejectsZero) {
  const Vec3 d = *check_direction(Vec3(0, 3, 4), "up");
  EXPECT_NEAR(d.y, 0.6, 1e-16);
  EXPECT_NEAR(d.z, 0.8, 1e-16);
  // Huge and tiny vectors keep their direction (no overflow in length()).
  EXPECT_NEAR(check_direction(Vec3(1e200, 1e200, 0), "v")->x, std::sqrt(0.5), 3e-16);
  EXPECT_NEAR(check_direction(Vec3(0, 1e-11, 0), "v")->y, 1, 1e-16);
  auto zero = check_direction(Vec3(0, 0, 0), "up");
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().field, "up");
  EXPECT_TRUE(contains(zero.error().message, "zero vector"));
  EXPECT_FALSE(check_direction(Vec3(1e-13, 0, 0), "up").ok());
  EXPECT_FALSE(check_direction(Vec3(1, NAN, 0), "up").ok());
}

TEST(Validate, UnitQuatToleranceBoundaries) {
  // The tutorial's [0.7, 0, 0, 0.7] (norm 0.98995) is accepted and normalised.
  const Quat q = *check_unit_quat(quat_xyzw(0.7, 0, 0, 0.7), "orientation");
  EXPECT_NEAR(q.x, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q.w, std::sqrt(0.5), 1e-15);
  EXPECT_TRUE(check_unit_quat(quat_xyzw(0, 0, 0, 1 + 0.9 * kUnitNormTolerance), "q").ok());
  EXPECT_TRUE(check_unit_quat(quat_xyzw(0, 0, 0, 1 - 0.9 * kUnitNormTolerance), "q").ok());
  auto far = check_unit_quat(quat_xyzw(0, 0, 0, 1 + 1.1 * kUnitNormTolerance), "target");
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.error().field, "target");
  EXPECT_TRUE(contains(far.error().message, "norm 1.055")) << far.error().message;
  EXPECT_TRUE(contains(far.error().message, "w=1.055"));
  EXPECT_FALSE(check_unit_quat(quat_xyzw(0, 0, 0, 1.01), "q", 1e-3).ok());
}

TEST(Validate, UnitQuatRejectsZeroAndNonFinite) {
  auto zero = check_unit_quat(quat_xyzw(0, 0, 0, 0), "q");
  ASSERT_FALSE(zero.ok());
  EXPECT_TRUE(contains(zero.error().message, "zero"));
  auto nan = check_unit_quat(quat_xyzw(0, NAN, 0, 1), "q");
  ASSERT_FALSE(nan.ok());
  EXPECT_TRUE(contains(nan.error().message, "y=NaN"));
  EXPECT_FALSE(check_unit_quat(quat_xyzw(INFINITY, 0, 0, 1), "q").ok());
}

TEST(Validate, TinyQuaternionReportsItsNormNotZero) {
  auto tiny = check_unit_quat(quat_xyzw(1e-170, 0, 0, 1e-170), "q");
  ASSERT_FALSE(tiny.ok());
  EXPECT_TRUE(contains(tiny.error().message, "norm 1.41")) << tiny.error().message;
  EXPECT_NEAR(norm(quat_xyzw(1e200, 0, 0, 1e200)) / 1e200, std::sqrt(2.0), 1e-15);
  EXPECT_EQ(norm(quat_xyzw(0, 0, 0, 0)), 0);
}

TEST(Validate, CanonicalSign) {
  EXPECT_EQ(canonical(quat_xyzw(0.6, 0, 0, -0.8)), quat_xyzw(-0.6, 0, 0, 0.8));
  EXPECT_EQ(canonical(quat_xyzw(-1, 0, 0, 0)), quat_xyzw(1, 0, 0, 0));
  EXPECT_EQ(canonical(quat_xyzw(0, -0.6, 0.8, 0)), quat_xyzw(0, 0.6, -0.8, 0));
  EXPECT_EQ(canonical(quat_xyzw(0, 0, -1, 0)), quat_xyzw(0, 0, 1, 0));
  const Quat q = quat_xyzw(0.1, 0.2, 0.3, 0.9);
  EXPECT_EQ(canonical(q), q);
  const Quat checked = *check_unit_quat(-q / glm::length(q), "q");
  EXPECT_GT(checked.w, 0);
  EXPECT_LT(glm::length(checked - q / glm::length(q)), 1e-15);
}

TEST(Validate, WithFieldRelabelsOnlyErrors) {
  auto bad = check_finite(NAN, "x").with_field("target.axis_angle.angle");
  EXPECT_EQ(bad.error().field, "target.axis_angle.angle");
  auto good = check_finite(2.0, "x").with_field("y");
  EXPECT_EQ(*good, 2.0);
}

TEST(Validate, FormatNumberRoundTrips) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(-0.0), "0");
  EXPECT_EQ(format_number(1e-300), "1e-300");
  EXPECT_EQ(std::stod(format_number(1.0 / 3.0)), 1.0 / 3.0);
}

}  // namespace
}  // namespace rotsync::math
