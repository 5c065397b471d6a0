#include "rotsync/math/euler.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtx/euler_angles.hpp>

#include "random.h"
#include "rotsync/math/matrix.h"
#include "rotsync/math/quaternion.h"

namespace rotsync::math {
namespace {

using testing::kPropertyCases;
using testing::radians;
using testing::random_quat;
using testing::Rng;
using testing::uniform;

EulerSequence seq(std::string_view name) { return *EulerSequence::parse(name); }

std::vector<EulerSequence> all_24() {
  std::vector<EulerSequence> out;
  for (std::string_view order : euler_axis_orders()) {
    std::string upper(order);
    for (char& c : upper) c = static_cast<char>(c - 'x' + 'X');
    out.push_back(seq(order));
    out.push_back(seq(upper));
  }
  return out;
}

TEST(EulerSequence, ParsesAllTwentyFourAndNamesThem) {
  const auto all = all_24();
  ASSERT_EQ(all.size(), 24u);
  EXPECT_EQ(seq("YXZ").name(), "YXZ");
  EXPECT_TRUE(seq("YXZ").intrinsic());
  EXPECT_FALSE(seq("yxz").intrinsic());
  EXPECT_TRUE(seq("zxz").proper());
  EXPECT_FALSE(seq("zxy").proper());
  EXPECT_EQ(seq("YXZ").axes(), (std::array<int, 3>{1, 0, 2}));
  EXPECT_EQ(seq("XYZ").reversed(), seq("zyx"));
}

TEST(EulerSequence, RejectsBadNamesWithTheName) {
  for (const char* bad : {"", "xy", "xyzx", "xxy", "xyy", "xYz", "abc", "x1z"}) {
    auto r = EulerSequence::parse(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().field, "sequence");
    EXPECT_NE(r.error().message.find(std::string("'") + bad + "'"),
              std::string::npos)
        << r.error().message;
  }
}

// Intrinsic YXZ is Ry * Rx * Rz, GLM's eulerAngleYXZ (Unity's and Godot's
// order), an independent implementation.
TEST(Euler, IntrinsicYXZMatchesGlmEulerAngleYXZ) {
  Rng rng(201);
  for (int n = 0; n < 10'000; ++n) {
    const Vec3 a(uniform(rng, -kPi, kPi), uniform(rng, -kPi / 2, kPi / 2),
                 uniform(rng, -kPi, kPi));
    const Quat q = *from_euler(seq("YXZ"), a, AngleUnit::kRadians);
    const Mat3 m(glm::eulerAngleYXZ(a.x, a.y, a.z));
    const Quat g = *from_mat3(m);
    ASSERT_LT(angle_between(q, g), 1e-12);
  }
}

// GLM's quat(vec3) is extrinsic xyz.
TEST(Euler, ExtrinsicXYZMatchesGlmQuatFromVec3) {
  Rng rng(203);
  for (int n = 0; n < 10'000; ++n) {
    const Vec3 a(uniform(rng, -kPi, kPi), uniform(rng, -kPi, kPi),
                 uniform(rng, -kPi, kPi));
    const Quat q = *from_euler(seq("xyz"), a, AngleUnit::kRadians);
    ASSERT_LT(angle_between(q, Quat(a)), 1e-12);
  }
}

TEST(Euler, ElementalRotationsKnownValues) {
  const Quat q = *from_euler(seq("XYZ"), Vec3(90, 0, 0), AngleUnit::kDegrees);
  EXPECT_LT(angle_between(q, *from_axis_angle(Vec3(1, 0, 0), radians(90))), 1e-15);
  // Intrinsic: the second turn is about the already turned axis. Yaw 90
  // about Y moves the body's X to world -Z; pitch about body X is then a
  // turn about world -Z.
  const Quat yx = *from_euler(seq("YXZ"), Vec3(90, 30, 0), AngleUnit::kDegrees);
  const Vec3 body_forward = rotate(yx, Vec3(0, 0, 1));
  EXPECT_NEAR(body_forward.x, std::cos(radians(30)), 1e-15);
  EXPECT_NEAR(body_forward.y, -std::sin(radians(30)), 1e-15);
  EXPECT_NEAR(body_forward.z, 0, 1e-15);
}

TEST(Euler, IntrinsicEqualsReversedExtrinsic) {
  Rng rng(205);
  for (const auto& s : all_24()) {
    for (int n = 0; n < 1000; ++n) {
      const Vec3 a(uniform(rng, -4, 4), uniform(rng, -4, 4), uniform(rng, -4, 4));
      const Quat q1 = *from_euler(s, a, AngleUnit::kRadians);
      const Quat q2 = *from_euler(s.reversed(), Vec3(a.z, a.y, a.x),
                                  AngleUnit::kRadians);
      ASSERT_LT(angle_between(q1, q2), 1e-14) << s.name();
    }
  }
}

// MATH_NOTES: the tutorial's vec3 EulerAngles(90, 45, 0); quat(EulerAngles)
// passes degrees to a radians API. The unit is part of rotsync's call.
TEST(Euler, DegreesAreExplicit) {
  const Quat deg = *from_euler(seq("xyz"), Vec3(90, 45, 0), AngleUnit::kDegrees);
  const Quat rad = *from_euler(seq("xyz"), Vec3(kPi / 2, kPi / 4, 0),
                               AngleUnit::kRadians);
  EXPECT_LT(angle_between(deg, rad), 1e-15);
  const Quat tutorial(glm::dvec3(90, 45, 0));
  EXPECT_GT(angle_between(tutorial, deg), radians(10));
  const EulerAngles back = to_euler(deg, seq("xyz"), AngleUnit::kDegrees);
  EXPECT_NEAR(back.angles.x, 90, 1e-12);
  EXPECT_NEAR(back.angles.y, 45, 1e-12);
  EXPECT_NEAR(back.angles.z, 0, 1e-12);
}

TEST(Euler, RejectsNonFiniteAnglesNamingWhich) {
  auto r = from_euler(seq("ZYX"), Vec3(0, NAN, 0), AngleUnit::kRadians);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().field, "angles");
  EXPECT_NE(r.error().message.find("angle 2"), std::string::npos);
}

// Every sequence, both directions: the angles come back within their
// documented ranges and give back the same rotation.
TEST(Euler, RoundTripAllSequencesWithinRanges) {
  Rng rng(207);
  for (const auto& s : all_24()) {
    for (int n = 0; n < kPropertyCases; ++n) {
      const Quat q = random_quat(rng);
      const EulerAngles e = to_euler(q, s, AngleUnit::kRadians);
      ASSERT_GT(e.angles.x, -kPi);
      ASSERT_LE(e.angles.x, kPi);
      ASSERT_GT(e.angles.z, -kPi);
      ASSERT_LE(e.angles.z, kPi);
      if (s.proper()) {
        ASSERT_GE(e.angles.y, 0);
        ASSERT_LE(e.angles.y, kPi);
      } else {
        ASSERT_GE(e.angles.y, -kPi / 2);
        ASSERT_LE(e.angles.y, kPi / 2);
      }
      const Quat back = *from_euler(s, e.angles, AngleUnit::kRadians);
      ASSERT_LT(angle_between(q, back), 1e-9) << s.name();
    }
  }
}

// Angles inside the ranges come back as themselves.
TEST(Euler, AnglesInRangeComeBackUnchanged) {
  Rng rng(209);
  for (const auto& s : all_24()) {
    for (int n = 0; n < 10'000; ++n) {
      const double lo = s.proper() ? 0.01 : -kPi / 2 + 0.01;
      const double hi = s.proper() ? kPi - 0.01 : kPi / 2 - 0.01;
      const Vec3 a(uniform(rng, -kPi + 1e-6, kPi), uniform(rng, lo, hi),
                   uniform(rng, -kPi + 1e-6, kPi));
      const EulerAngles e =
          to_euler(*from_euler(s, a, AngleUnit::kRadians), s, AngleUnit::kRadians);
      ASSERT_FALSE(e.gimbal_lock);
      ASSERT_LT(glm::length(e.angles - a), 1e-9) << s.name();
    }
  }
}

// At the middle angle's limit only the sum or the difference of the outer
// angles is defined: rotsync flags it, zeroes the third angle, and the
// angles still give back the rotation.
TEST(Euler, GimbalLockIsFlaggedAndStillRoundTrips) {
  Rng rng(211);
  for (const auto& s : all_24()) {
    const std::vector<double> limits =
        s.proper() ? std::vector<double>{0.0, kPi}
                   : std::vector<double>{-kPi / 2, kPi / 2};
    for (double middle : limits) {
      for (int n = 0; n < 1000; ++n) {
        const Vec3 a(uniform(rng, -3, 3), middle, uniform(rng, -3, 3));
        const Quat q = *from_euler(s, a, AngleUnit::kRadians);
        const EulerAngles e = to_euler(q, s, AngleUnit::kRadians);
        ASSERT_TRUE(e.gimbal_lock) << s.name() << " middle " << middle;
        ASSERT_EQ(e.angles.z, 0) << s.name();
        ASSERT_LT(angle_between(q, *from_euler(s, e.angles, AngleUnit::kRadians)),
                  1e-6)
            << s.name();
      }
      // Just outside the tolerance it is not a lock.
      const double off = middle + (middle > 0 ? -1e-5 : 1e-5);
      const Quat q = *from_euler(s, Vec3(0.3, off, -0.2), AngleUnit::kRadians);
      EXPECT_FALSE(to_euler(q, s, AngleUnit::kRadians).gimbal_lock) << s.name();
    }
  }
}

TEST(Euler, NegatedQuaternionSameAngles) {
  Rng rng(213);
  for (const auto& s : all_24()) {
    for (int n = 0; n < 1000; ++n) {
      const Quat q = random_quat(rng);
      const EulerAngles a = to_euler(q, s, AngleUnit::kRadians);
      const EulerAngles b = to_euler(-q, s, AngleUnit::kRadians);
      if (a.gimbal_lock) continue;
      // Equal up to the (-pi, pi] wrap.
      for (int i = 0; i < 3; ++i) {
        const double d = std::remainder(a.angles[i] - b.angles[i], 2 * kPi);
        ASSERT_LT(std::abs(d), 1e-12) << s.name();
      }
    }
  }
}

}  // namespace
}  // namespace rotsync::math
