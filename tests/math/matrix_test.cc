#include "rotsync/math/matrix.h"

#include <gtest/gtest.h>

#include <glm/gtc/quaternion.hpp>

#include "random.h"
#include "rotsync/math/quaternion.h"

namespace rotsync::math {
namespace {

using testing::kPropertyCases;
using testing::radians;
using testing::random_direction;
using testing::random_quat;
using testing::Rng;
using testing::uniform;

TEST(Matrix, KnownRotationAboutZ) {
  const Mat3 m = to_mat3(*from_axis_angle(Vec3(0, 0, 1), radians(90)));
  // Row-major reading: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]; GLM is m[col][row].
  EXPECT_NEAR(m[0][0], 0, 1e-15);
  EXPECT_NEAR(m[1][0], -1, 1e-15);
  EXPECT_NEAR(m[0][1], 1, 1e-15);
  EXPECT_NEAR(m[2][2], 1, 1e-15);
}

TEST(Matrix, MatchesGlmMat3Cast) {
  Rng rng(301);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Quat q = random_quat(rng);
    const Mat3 ours = to_mat3(q), glms = glm::mat3_cast(q);
    for (int c = 0; c < 3; ++c) {
      ASSERT_LT(glm::length(ours[c] - glms[c]), 1e-14);
    }
  }
}

TEST(Matrix, RoundTripEveryRotation) {
  Rng rng(303);
  for (int n = 0; n < kPropertyCases; ++n) {
    Quat q = random_quat(rng);
    // Every Shepperd branch: include half turns about each axis and near them.
    if (n % 5 == 1) q = *from_axis_angle(Vec3(n % 3 == 0, n % 3 == 1, n % 3 == 2),
                                         kPi - uniform(rng, 0, 1e-3));
    const auto back = from_mat3(to_mat3(q));
    ASSERT_TRUE(back.ok());
    ASSERT_GE(back->w, 0);
    ASSERT_LT(angle_between(*back, q), 1e-14);
  }
}

TEST(Matrix, Mat4IsRotationWithoutTranslation) {
  const Quat q = *from_axis_angle(Vec3(1, 2, 3), 0.7);
  const Mat4 m = to_mat4(q);
  const glm::dvec4 p = m * glm::dvec4(1, -2, 0.5, 1);
  const Vec3 r = rotate(q, Vec3(1, -2, 0.5));
  EXPECT_LT(glm::length(Vec3(p) - r), 1e-15);
  EXPECT_EQ(p.w, 1);
  EXPECT_EQ(m[3], glm::dvec4(0, 0, 0, 1));
}

// Model = T * R * S: scale first, then rotate, then translate.
TEST(Matrix, ModelMatrixScalesRotatesTranslates) {
  Rng rng(305);
  for (int n = 0; n < 10'000; ++n) {
    const Quat q = random_quat(rng);
    const Vec3 t = random_direction(rng) * 10.0;
    const Vec3 s(uniform(rng, 0.1, 3), uniform(rng, 0.1, 3), uniform(rng, 0.1, 3));
    const Vec3 p = random_direction(rng);
    const glm::dvec4 got = model_matrix(t, q, s) * glm::dvec4(p, 1);
    const Vec3 want = t + rotate(q, s * p);
    ASSERT_LT(glm::length(Vec3(got) - want), 1e-13);
  }
}

TEST(Matrix, RejectsReflectionsAndNonRotations) {
  Mat3 reflect(1.0);
  reflect[0][0] = -1;
  auto r = from_mat3(reflect);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().field, "matrix");
  EXPECT_NE(r.error().message.find("reflection"), std::string::npos);

  Mat3 scaled = to_mat3(*from_axis_angle(Vec3(0, 1, 0), 0.3)) * 2.0;
  auto s = from_mat3(scaled);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("orthonormal"), std::string::npos);

  Mat3 nan(1.0);
  nan[1][2] = NAN;
  auto n = from_mat3(nan);
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.error().message.find("[2][1]"), std::string::npos) << n.error().message;

  EXPECT_FALSE(from_mat3(Mat3(0.0)).ok());
}

TEST(Matrix, AcceptsRoundedRotations) {
  // Four decimals, as a person copies a matrix from a debugger.
  const Mat3 m = to_mat3(*from_axis_angle(Vec3(1, 1, 0), 1.0));
  Mat3 rounded;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) rounded[c][r] = std::round(m[c][r] * 1e4) / 1e4;
  }
  auto q = from_mat3(rounded);
  ASSERT_TRUE(q.ok());
  EXPECT_LT(angle_between(*q, *from_axis_angle(Vec3(1, 1, 0), 1.0)), 2e-4);
}

}  // namespace
}  // namespace rotsync::math
