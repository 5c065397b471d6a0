#include "rotsync/math/look_at.h"

#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "random.h"
#include "rotsync/math/quaternion.h"
#include "tutorial_reference.h"

namespace rotsync::math {
namespace {

using testing::kPropertyCases;
using testing::radians;
using testing::random_direction;
using testing::random_quat;
using testing::Rng;
using testing::uniform;
namespace tutorial = testing::tutorial;
using testing::vector_angle;

// `to` rotated by angle_deg away from -`from`... expressed as: the direction
// at angle_deg from `from`, in the plane of from and a perpendicular p.
Vec3 at_angle(const Vec3& from, const Vec3& p, double angle_rad) {
  return std::cos(angle_rad) * from + std::sin(angle_rad) * p;
}

// The rotation maps `from` onto `to` within tol and is the shortest arc.
void expect_exact_between(const Vec3& from, const Vec3& to, double tol) {
  const auto q = rotation_between(from, to);
  ASSERT_TRUE(q.ok());
  const Vec3 f = glm::normalize(from), t = glm::normalize(to);
  EXPECT_LT(vector_angle(rotate(*q, f), t), tol);
  EXPECT_NEAR(to_axis_angle(*q).angle_rad, vector_angle(f, t), tol);
}

Quat from_float(const glm::quat& q) { return Quat(q); }

TEST(RotationBetween, KnownValues) {
  const Quat q = *rotation_between(Vec3(1, 0, 0), Vec3(0, 2, 0));
  EXPECT_LT(angle_between(q, *from_axis_angle(Vec3(0, 0, 1), radians(90))), 1e-15);
  EXPECT_EQ(*rotation_between(Vec3(0, 0, 3), Vec3(0, 0, 1)), identity());
}

TEST(RotationBetween, MapsFromOntoToByTheShortestArc) {
  Rng rng(401);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Vec3 from = random_direction(rng) * uniform(rng, 0.01, 100);
    const Vec3 to = random_direction(rng) * uniform(rng, 0.01, 100);
    const Quat q = *rotation_between(from, to);
    const Vec3 f = glm::normalize(from), t = glm::normalize(to);
    ASSERT_LT(vector_angle(rotate(q, f), t), 1e-14);
    ASSERT_NEAR(to_axis_angle(q).angle_rad, vector_angle(f, t), 1e-14);
    ASSERT_NEAR(testing::norm4(q), 1, 1e-15);
  }
}

// MATH_NOTES: above 177.44 degrees the tutorial returns a guessed half-turn,
// up to 2.56 degrees wrong; at 180 its angleAxis(180.0f) (degrees to a
// radians API) turns 126.76 degrees.
TEST(RotationBetween, ExactNearAndAtOpposite) {
  const Vec3 from = glm::normalize(Vec3(0.3, -0.5, 0.8));
  const Vec3 p = perpendicular_axis(from);
  for (double deg : {177.0, 177.44, 178.0, 179.0, 179.9, 179.999999}) {
    SCOPED_TRACE(deg);
    const Vec3 to = at_angle(from, p, radians(deg));
    expect_exact_between(from, to, 1e-12);
    const Quat tut = from_float(tutorial::RotationBetweenVectors(
        glm::vec3(from), glm::vec3(to)));
    if (deg >= 178) {
      EXPECT_GT(testing::degrees(vector_angle(rotate(tut, from), to)), 0.05);
    }
  }
  for (double eps : {1e-9, 1e-12, 1e-15}) {
    expect_exact_between(from, at_angle(from, p, kPi - eps), 1e-14);
  }
  expect_exact_between(from, -from, 1e-15);
  const Quat tut = from_float(
      tutorial::RotationBetweenVectors(glm::vec3(from), glm::vec3(-from)));
  EXPECT_NEAR(testing::degrees(vector_angle(rotate(tut, from), -from)), 53.24, 0.1);
}

TEST(RotationBetween, NearlyOppositeRandom) {
  Rng rng(403);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Vec3 from = random_direction(rng);
    const double eps = std::pow(10.0, -uniform(rng, 1, 16));
    const Vec3 to = glm::normalize(-from + eps * random_direction(rng));
    const Quat q = *rotation_between(from, to);
    ASSERT_LT(vector_angle(rotate(q, from), to), 1e-14);
    ASSERT_NEAR(to_axis_angle(q).angle_rad, vector_angle(from, to), 1e-14);
  }
}

TEST(RotationBetween, TinyAngles) {
  for (double angle : {1e-6, 1e-9, 1e-12}) {
    const Vec3 to = at_angle(Vec3(0, 1, 0), Vec3(1, 0, 0), angle);
    const Quat q = *rotation_between(Vec3(0, 1, 0), to);
    EXPECT_NEAR(to_axis_angle(q).angle_rad, angle, angle * 1e-9);
  }
}

TEST(RotationBetween, AllAxisAlignedPairs) {
  const Vec3 axes[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                       {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const Vec3& a : axes) {
    for (const Vec3& b : axes) expect_exact_between(a, b, 1e-15);
  }
}

TEST(RotationBetween, OppositeAxisIsDeterministicAndPerpendicular) {
  Rng rng(405);
  for (int n = 0; n < 10'000; ++n) {
    const Vec3 v = random_direction(rng);
    const Quat q1 = *rotation_between(v, -v), q2 = *rotation_between(v, -v);
    ASSERT_EQ(q1, q2);
    const AxisAngle aa = to_axis_angle(q1);
    ASSERT_NEAR(aa.angle_rad, kPi, 1e-15);
    ASSERT_NEAR(glm::dot(aa.axis, v), 0, 1e-15);
  }
}

TEST(RotationBetween, ZeroOrNonFiniteVectorIsAnError) {
  auto r = rotation_between(Vec3(0), Vec3(1, 0, 0));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().field, "from");
  EXPECT_EQ(rotation_between(Vec3(1, 0, 0), Vec3(0)).error().field, "to");
  EXPECT_FALSE(rotation_between(Vec3(1, 0, 0), Vec3(INFINITY, 0, 0)).ok());
  // The tutorial returns NaN.
  const glm::quat t = tutorial::RotationBetweenVectors(glm::vec3(0), glm::vec3(1, 0, 0));
  EXPECT_TRUE(std::isnan(t.w) || std::isnan(t.x));
}

// forward (+Z) lands on the direction; local +Y lands on up made
// perpendicular to the direction.
void expect_looks_at(const Quat& q, const Vec3& dir, const Vec3& up, double tol) {
  const Vec3 f = glm::normalize(dir);
  ASSERT_LT(vector_angle(rotate(q, Vec3(0, 0, 1)), f), tol);
  const Vec3 up_perp = glm::normalize(up - glm::dot(up, f) * f);
  ASSERT_LT(vector_angle(rotate(q, Vec3(0, 1, 0)), up_perp), tol);
}

TEST(LookAt, KnownValues) {
  EXPECT_LT(angle_between(*look_at(Vec3(0, 0, 5)), identity()), 1e-15);
  const Quat right = *look_at(Vec3(1, 0, 0));
  EXPECT_LT(angle_between(right, *from_axis_angle(Vec3(0, 1, 0), radians(90))), 1e-15);
  const Quat back = *look_at(Vec3(0, 0, -1));
  EXPECT_LT(angle_between(back, *from_axis_angle(Vec3(0, 1, 0), kPi)), 1e-15);
}

TEST(LookAt, EveryDirectionAndUp) {
  Rng rng(407);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Vec3 dir = random_direction(rng) * uniform(rng, 0.1, 10);
    const Vec3 up = n % 2 ? Vec3(0, 1, 0) : random_direction(rng);
    if (vector_angle(glm::normalize(dir), up) < 1e-6 ||
        vector_angle(glm::normalize(dir), -up) < 1e-6) {
      continue;
    }
    const Quat q = *look_at(dir, up);
    ASSERT_NEAR(testing::norm4(q), 1, 1e-15);
    expect_looks_at(q, dir, up, 1e-9);
  }
}

// MATH_NOTES: for targets behind and above or below (x ~ 0, z < 0) the
// tutorial's second turn reverses the forward axis: 180 degrees wrong.
TEST(LookAt, BehindAboveAndBelow) {
  int tutorial_wrong = 0;
  for (double x : {0.0, 1e-6, -1e-6, 1e-3, -4e-3}) {
    for (double y : {1.0, -1.0, 0.3, -0.3}) {
      const Vec3 dir = glm::normalize(Vec3(x, y, -1));
      expect_looks_at(*look_at(dir), dir, Vec3(0, 1, 0), 1e-12);
      const Quat tut = Quat(tutorial::LookAt(glm::vec3(dir), glm::vec3(0, 1, 0)));
      if (std::isnan(tut.w) ||
          vector_angle(rotate(tut, Vec3(0, 0, 1)), dir) > radians(1)) {
        ++tutorial_wrong;
      }
    }
  }
  EXPECT_GT(tutorial_wrong, 0);
}

TEST(LookAt, ParallelToUpFallsBackToShortestArc) {
  for (const Vec3& dir : {Vec3(0, 1, 0), Vec3(0, -3, 0), Vec3(1e-12, 1, 0)}) {
    const auto q = look_at(dir, Vec3(0, 1, 0));
    ASSERT_TRUE(q.ok());
    EXPECT_LT(vector_angle(rotate(*q, Vec3(0, 0, 1)), glm::normalize(dir)), 1e-12);
    EXPECT_LT(angle_between(*q, *rotation_between(Vec3(0, 0, 1), dir)), 1e-12);
  }
  // The tutorial divides by zero there.
  const glm::quat t = tutorial::LookAt(glm::vec3(0, 1, 0), glm::vec3(0, 1, 0));
  EXPECT_TRUE(std::isnan(t.w) || std::isnan(t.x) || std::isnan(t.y) || std::isnan(t.z));
}

// Just above the fallback threshold the cross product of up and direction
// is tiny; forward must still land exactly on the direction.
TEST(LookAt, NearlyParallelUpKeepsForwardExact) {
  for (double angle : {1.5e-9, 1e-8, 1e-7, 1e-5}) {
    const Vec3 dir = at_angle(Vec3(0, 1, 0), glm::normalize(Vec3(1, 0, 1)), angle);
    const Quat q = *look_at(dir, Vec3(0, 1, 0));
    EXPECT_LT(vector_angle(rotate(q, Vec3(0, 0, 1)), dir), 1e-15) << angle;
  }
}

TEST(LookAt, ZeroDirectionOrUpIsAnError) {
  auto r = look_at(Vec3(0));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().field, "direction");
  EXPECT_EQ(look_at(Vec3(1, 0, 0), Vec3(0)).error().field, "up");
  EXPECT_FALSE(look_at(Vec3(NAN, 0, 1)).ok());
}

// Forward::kMinusZ is GLM's quatLookAtRH (the OpenGL camera convention).
TEST(LookAt, MinusZMatchesGlmQuatLookAtRH) {
  Rng rng(409);
  for (int n = 0; n < 10'000; ++n) {
    const Vec3 dir = random_direction(rng);
    const Vec3 up = random_direction(rng);
    if (vector_angle(dir, up) < 1e-3 || vector_angle(dir, -up) < 1e-3) continue;
    const Quat ours = *look_at(dir, up, Forward::kMinusZ);
    const Quat glms = glm::quatLookAtRH(dir, up);
    ASSERT_LT(angle_between(ours, glms), 1e-9);
    ASSERT_LT(vector_angle(rotate(ours, Vec3(0, 0, -1)), dir), 1e-12);
  }
}

TEST(LookAtPoint, LooksFromOnePointToAnother) {
  const Vec3 from(1, 2, 3), to(1, 2, -7);
  EXPECT_LT(angle_between(*look_at_point(from, to), *look_at(to - from)), 1e-15);
  auto same = look_at_point(from, from);
  ASSERT_FALSE(same.ok());
  EXPECT_EQ(same.error().field, "to");
  EXPECT_EQ(look_at_point(Vec3(NAN), to).error().field, "from");
  EXPECT_EQ(look_at_point(from, to, Vec3(0)).error().field, "up");
  // to - from overflows here; the direction (+X) does not.
  const auto far = look_at_point(Vec3(-1e308, 0, 0), Vec3(1e308, 0, 0));
  ASSERT_TRUE(far.ok());
  EXPECT_LT(angle_between(*far, *look_at(Vec3(1, 0, 0))), 1e-15);
}

TEST(PerpendicularAxis, UnitAndPerpendicular) {
  Rng rng(411);
  for (int n = 0; n < kPropertyCases; ++n) {
    const Vec3 v = random_direction(rng) * uniform(rng, 1e-6, 1e6);
    const Vec3 p = perpendicular_axis(v);
    ASSERT_NEAR(glm::length(p), 1, 1e-15);
    ASSERT_LT(std::abs(glm::dot(p, glm::normalize(v))), 1e-15);
  }
}

}  // namespace
}  // namespace rotsync::math
