#include "server/codec/geometry_codec.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::codec {
namespace {

using testing::kInf;
using testing::kNaN;
using testing::quat_near;

v1::Quaternion quat(float x, float y, float z, float w) {
  v1::Quaternion q;
  q.set_x(x);
  q.set_y(y);
  q.set_z(z);
  q.set_w(w);
  return q;
}

v1::Vector3 vec(double x, double y, double z) {
  v1::Vector3 v;
  v.set_x(x);
  v.set_y(y);
  v.set_z(z);
  return v;
}


TEST(ParseQuaternion, NormalisesWithinToleranceAndCanonicalises) {
  auto q = parse_quaternion(quat(0.7f, 0, 0, 0.7f), "q");
  ASSERT_TRUE(q.ok()) << q.status();
  const double h = std::sqrt(0.5);
  EXPECT_TRUE(quat_near(*q, math::quat_xyzw(h, 0, 0, h), 1e-7));

  auto negative = parse_quaternion(quat(0, 0, 0, -1), "q");
  ASSERT_TRUE(negative.ok());
  EXPECT_TRUE(quat_near(*negative, math::identity()));
}

// What the server sends (single-precision orientations) comes back with the
// same bits: a snap to an orientation read from a frame is no change.
TEST(ParseQuaternion, AQuaternionUnitToSinglePrecisionKeepsItsBits) {
  std::mt19937 rng(11);
  std::normal_distribution<float> g;
  int kept = 0;
  for (int i = 0; i < 100000; ++i) {
    float c[4] = {g(rng), g(rng), g(rng), g(rng)};
    const float n = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
    for (float& v : c) v /= n;  // unit, as far as float goes
    v1::Quaternion q;
    q.set_x(c[0]);
    q.set_y(c[1]);
    q.set_z(c[2]);
    q.set_w(c[3]);
    auto r = parse_quaternion(q, "q");
    ASSERT_TRUE(r.ok());
    const float sign = c[3] < 0 ? -1.0f : 1.0f;  // canonical: w >= 0
    ASSERT_EQ(static_cast<float>(r->x), sign * c[0]);
    ASSERT_EQ(static_cast<float>(r->y), sign * c[1]);
    ASSERT_EQ(static_cast<float>(r->z), sign * c[2]);
    ASSERT_EQ(static_cast<float>(r->w), sign * c[3]);
    ++kept;
  }
  EXPECT_EQ(kept, 100000);
}

TEST(ParseQuaternion, RejectsFarFromUnit) {
  EXPECT_INVALID(parse_quaternion(quat(1, 2, 3, 4), FieldPath("target").child("quaternion")),
                 "target.quaternion: quaternion must be unit length (norm "
                 "within 1 +- 0.05), got norm 5.477225575051661 for (x=1, y=2, "
                 "z=3, w=4)");
  // Floats are quoted as written, not as their double expansion.
  EXPECT_INVALID(parse_quaternion(quat(0.1f, 0, 0, 0.1f), "orientation"),
                 "orientation: quaternion must be unit length (norm within 1 "
                 "+- 0.05), got norm 0.14142135623730953 for (x=0.1, y=0, "
                 "z=0, w=0.1)");
  EXPECT_INVALID(parse_quaternion(quat(0, 0, 0, 0), "orientation"),
                 "orientation: quaternion must not be zero, got (x=0, y=0, "
                 "z=0, w=0)");
  EXPECT_INVALID(parse_quaternion(quat(std::numeric_limits<float>::quiet_NaN(), 0, 0, 1),
                                  "orientation"),
                 "orientation: quaternion must have finite components, got "
                 "(x=NaN, y=0, z=0, w=1)");
}

TEST(ParseVectors, PointsMustBeFinite) {
  auto p = parse_point(vec(1, -2, 3.5), "position");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(*p, math::Vec3(1, -2, 3.5));
  EXPECT_INVALID(parse_point(vec(1, kNaN, 0), "position"),
                 "position: must have finite components, got (1, NaN, 0)");
}

TEST(ParseVectors, DirectionsAreNormalisedAndNonZero) {
  auto d = parse_direction(vec(0, 0, 5), "axis");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(*d, math::Vec3(0, 0, 1));
  EXPECT_INVALID(parse_direction(vec(0, 0, 0), "axis"),
                 "axis: must not be a zero vector, got (0, 0, 0) (every "
                 "|component| below 1e-12)");
  EXPECT_INVALID(parse_direction(vec(kInf, 0, 0), "up"),
                 "up: must have finite components, got (inf, 0, 0)");
}

TEST(ParseScalars, FiniteAndUnits) {
  EXPECT_EQ(*parse_finite(-3.25, "angle"), -3.25);
  EXPECT_INVALID(parse_finite(-kInf, "angle"), "angle: must be a finite number, got -inf");
  EXPECT_EQ(*parse_angle_unit(v1::ANGLE_UNIT_RADIANS, "unit"), math::AngleUnit::kRadians);
  EXPECT_EQ(*parse_angle_unit(v1::ANGLE_UNIT_DEGREES, "unit"), math::AngleUnit::kDegrees);
  EXPECT_INVALID(parse_angle_unit(v1::ANGLE_UNIT_UNSPECIFIED, "unit"),
                 "unit: must be ANGLE_UNIT_RADIANS or ANGLE_UNIT_DEGREES (there "
                 "is no default unit), got ANGLE_UNIT_UNSPECIFIED (0)");
  EXPECT_INVALID(parse_angle_unit(7, "unit"),
                 "unit: must be ANGLE_UNIT_RADIANS or ANGLE_UNIT_DEGREES (there "
                 "is no default unit), got 7");
}

TEST(ParseScalars, ForwardAxes) {
  EXPECT_EQ(*parse_forward_axis(v1::FORWARD_AXIS_UNSPECIFIED, "f"), math::Forward::kPlusZ);
  EXPECT_EQ(*parse_forward_axis(v1::FORWARD_AXIS_PLUS_Z, "f"), math::Forward::kPlusZ);
  EXPECT_EQ(*parse_forward_axis(v1::FORWARD_AXIS_MINUS_Z, "f"), math::Forward::kMinusZ);
  EXPECT_INVALID(parse_forward_axis(3, "forward"),
                 "forward: must be FORWARD_AXIS_UNSPECIFIED, FORWARD_AXIS_PLUS_Z "
                 "or FORWARD_AXIS_MINUS_Z, got 3");
}

TEST(ToProto, QuaternionsInXyzwOrder) {
  v1::Quaternion out;
  to_proto(math::quat_xyzw(0.1, 0.2, 0.3, 0.9), &out);
  EXPECT_EQ(out.x(), 0.1f);
  EXPECT_EQ(out.y(), 0.2f);
  EXPECT_EQ(out.z(), 0.3f);
  EXPECT_EQ(out.w(), 0.9f);
  to_proto(glm::quat(0.5f, 0.25f, -0.125f, 1.0f), &out);  // GLM: w first
  EXPECT_EQ(out.w(), 0.5f);
  EXPECT_EQ(out.x(), 0.25f);
  EXPECT_EQ(out.y(), -0.125f);
  EXPECT_EQ(out.z(), 1.0f);
}

TEST(ToProto, VectorsRoundTrip) {
  v1::Vector3 out;
  to_proto(math::Vec3(1e300, -0.5, 3), &out);
  EXPECT_EQ(from_proto(out), math::Vec3(1e300, -0.5, 3));
}

}  // namespace
}  // namespace rotsync::codec
