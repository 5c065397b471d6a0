#include "rotsync/math/turn_set.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "random.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/rotate_towards.h"

namespace rotsync::math {
namespace {

using testing::kPropertyCases;
using testing::radians;
using testing::random_quat;
using testing::Rng;
using testing::uniform;

struct Turn {
  Quat from, target;
  double max;
};

// from is rounded to float first: the set starts from float storage, and the
// double reference must start from the same point.
Quat float_exact(const Quat& q) { return Quat(glm::quat(q)); }

std::vector<Turn> random_turns(Rng& rng, int n, double min_deg, double max_deg) {
  std::vector<Turn> turns;
  for (int i = 0; i < n; ++i) {
    turns.push_back({normalized(float_exact(random_quat(rng))), random_quat(rng),
                     radians(uniform(rng, min_deg, max_deg))});
  }
  return turns;
}

// Every step of every turn stays within 1e-6 rad of the double-precision
// rotate_towards trajectory and arrives on the same step, exactly.
TEST(TurnSet, MatchesDoubleReferenceAtEveryStep) {
  Rng rng(501);
  const auto turns = random_turns(rng, kPropertyCases, 1, 20);
  TurnSet set;
  set.reserve(turns.size());
  for (std::size_t i = 0; i < turns.size(); ++i) {
    set.add(static_cast<std::uint32_t>(i), turns[i].from, turns[i].target, turns[i].max);
  }
  std::vector<Quat> reference(turns.size());
  for (std::size_t i = 0; i < turns.size(); ++i) reference[i] = turns[i].from;
  double worst = 0, worst_norm = 0;
  std::size_t arrived_total = 0;
  for (int step = 1; arrived_total < turns.size(); ++step) {
    ASSERT_LE(step, 200);
    const std::size_t arrived = set.step();
    std::size_t arrived_check = 0;
    for (TurnSet::Index i = 0; i < set.size(); ++i) {
      const Turn& t = turns[set.key(i)];
      reference[i] = rotate_towards(reference[i], t.target, t.max);
      const Quat got = set.orientation(i);
      worst = std::max(worst, angle_between(got, reference[i]));
      worst_norm = std::max(worst_norm, std::abs(testing::norm4(got) - 1));
      const bool ref_arrived = angle_between(reference[i], t.target) == 0 ||
                               step >= static_cast<int>(steps_to_arrive(
                                           angle_between(t.from, t.target), t.max));
      ASSERT_EQ(set.arrived(i), ref_arrived) << "turn " << set.key(i) << " step " << step;
      if (set.arrived(i) && set.steps_taken(i) == step) ++arrived_check;
    }
    ASSERT_EQ(arrived, arrived_check);
    arrived_total += arrived;
  }
  EXPECT_LE(worst, 1e-6);
  EXPECT_LE(worst_norm, 1e-6);
  RecordProperty("max_error_rad", std::to_string(worst));
}

TEST(TurnSet, ArrivalIsExactTargetAndStays) {
  Rng rng(503);
  TurnSet set;
  const Quat from = float_exact(random_quat(rng));
  const Quat target = random_quat(rng);
  const double max = radians(7);
  set.add(42, from, target, max);
  const auto expected = steps_to_arrive(angle_between(from, target), max);
  EXPECT_EQ(static_cast<std::uint64_t>(set.steps_to_arrive(0)), expected);
  for (std::uint64_t k = 1; k < expected; ++k) {
    EXPECT_EQ(set.step(), 0u);
    EXPECT_FALSE(set.arrived(0));
  }
  EXPECT_EQ(set.step(), 1u);
  EXPECT_TRUE(set.arrived(0));
  const glm::quat want(set.target(0));
  glm::quat got = set.orientation_f(0);
  EXPECT_EQ(std::memcmp(&want, &got, sizeof want), 0);
  EXPECT_LT(angle_between(set.target(0), target), 1e-7);
  EXPECT_GE(glm::dot(set.target(0), from), 0);  // sign-aligned with the start
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(set.step(), 0u);
    got = set.orientation_f(0);
    EXPECT_EQ(std::memcmp(&want, &got, sizeof want), 0);
  }
  EXPECT_EQ(set.key(0), 42u);
}

TEST(TurnSet, TargetAndNegatedTargetGiveIdenticalStreams) {
  Rng rng(505);
  const auto turns = random_turns(rng, 1000, 0.5, 5);
  TurnSet a, b;
  for (std::size_t i = 0; i < turns.size(); ++i) {
    a.add(static_cast<std::uint32_t>(i), turns[i].from, turns[i].target, turns[i].max);
    b.add(static_cast<std::uint32_t>(i), turns[i].from, -turns[i].target, turns[i].max);
  }
  for (int step = 0; step < 400; ++step) {
    ASSERT_EQ(a.step(), b.step());
    for (TurnSet::Index i = 0; i < a.size(); ++i) {
      const glm::quat qa = a.orientation_f(i), qb = b.orientation_f(i);
      ASSERT_EQ(std::memcmp(&qa, &qb, sizeof qa), 0);
    }
  }
}

TEST(TurnSet, EraseMovesTheLastTurnIntoTheGap) {
  TurnSet set;
  const Quat t = *from_axis_angle(Vec3(0, 1, 0), 1.0);
  for (std::uint32_t k = 10; k < 15; ++k) set.add(k, identity(), t, 0.01 * (k - 9));
  set.step();
  const Quat last_before = set.orientation(4);
  set.erase(1);
  ASSERT_EQ(set.size(), 4u);
  EXPECT_EQ(set.key(1), 14u);
  EXPECT_EQ(set.orientation(1), last_before);
  set.erase(3);  // the last one: nothing moves
  EXPECT_EQ(set.size(), 3u);
  EXPECT_EQ(set.key(0), 10u);
  EXPECT_EQ(set.key(2), 12u);
  set.step();
  EXPECT_NEAR(angle_between(identity(), set.orientation(1)), 2 * 0.05, 1e-6);
  set.clear();
  EXPECT_TRUE(set.empty());
}

TEST(TurnSet, RestartTurnsFromWhereItIs) {
  TurnSet set;
  const Quat east = *from_axis_angle(Vec3(0, 1, 0), radians(90));
  const Quat north = *from_axis_angle(Vec3(1, 0, 0), radians(90));
  set.add(1, identity(), east, radians(10));
  for (int k = 0; k < 3; ++k) set.step();
  const Quat here = set.orientation(0);
  set.restart(0, north, radians(5));
  EXPECT_EQ(set.steps_taken(0), 0);
  EXPECT_FALSE(set.arrived(0));
  set.step();
  EXPECT_NEAR(angle_between(here, set.orientation(0)), radians(5), 1e-6);
  EXPECT_LT(angle_between(set.orientation(0), north), angle_between(here, north));
  EXPECT_EQ(set.key(0), 1u);
}

TEST(TurnSet, TinyStepsStillMoveAndLongTurnsDoNotDrift) {
  // 1e7 steps of 1e-7 rad on one turn: it moves every step, stays within
  // 1e-6 rad of the closed form and within 1e-6 of unit norm.
  TurnSet set;
  const Quat from = identity();
  const Quat target = *from_axis_angle(Vec3(1, 1, 1), 2.0);  // 2 rad away
  set.add(0, from, target, 1e-7);
  double worst = 0, worst_norm = 0;
  for (int k = 1; k <= 10'000'000; ++k) {
    set.step();
    if (k % 9973 == 0 || k < 100) {
      const Quat got = set.orientation(0);
      worst = std::max(worst, angle_between(got, rotate_towards(from, target, k * 1e-7)));
      worst_norm = std::max(worst_norm, std::abs(testing::norm4(got) - 1));
    }
  }
  EXPECT_FALSE(set.arrived(0));
  EXPECT_LE(worst, 1e-6);
  EXPECT_LE(worst_norm, 1e-6);
  EXPECT_NEAR(angle_between(from, set.orientation(0)), 1.0, 1e-6);
}

TEST(TurnSet, ZeroAngleArrivesAtFirstStepAndHugeTurnsAreCapped) {
  TurnSet set;
  const Quat q = *from_axis_angle(Vec3(0, 0, 1), 0.4);
  set.add(7, float_exact(q), float_exact(q), 0.1);
  EXPECT_EQ(set.step(), 1u);
  EXPECT_TRUE(set.arrived(0));
  set.add(8, identity(), *from_axis_angle(Vec3(0, 0, 1), kPi), 1e-12);
  EXPECT_EQ(set.steps_to_arrive(1), TurnSet::kMaxSteps);
}

// Several steps at once land exactly where as many single steps do, bit for
// bit, and stop at the arrival.
TEST(TurnSet, ManyStepsAtOnceEqualAsManySingleSteps) {
  Rng rng(77);
  const std::vector<Turn> turns = random_turns(rng, 64, 0.5, 20);
  TurnSet one, many;
  for (std::uint32_t i = 0; i < turns.size(); ++i) {
    one.add(i, turns[i].from, turns[i].target, turns[i].max);
    many.add(i, turns[i].from, turns[i].target, turns[i].max);
  }
  std::size_t arrived_one = 0, arrived_many = 0;
  for (const std::int32_t n : {1, 3, 7, 2, 50, 400}) {
    for (std::int32_t k = 0; k < n; ++k) arrived_one += one.step();
    arrived_many += many.step(n);
    ASSERT_EQ(arrived_many, arrived_one) << n;
    for (TurnSet::Index i = 0; i < many.size(); ++i) {
      const glm::quat a = one.orientation_f(i), b = many.orientation_f(i);
      ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << i << " after " << n;
      ASSERT_EQ(one.steps_taken(i), many.steps_taken(i));
      ASSERT_LE(many.steps_taken(i), many.steps_to_arrive(i));
    }
  }
  EXPECT_EQ(arrived_many, turns.size());  // 463 steps: every turn of at most 180 degrees arrived
}

}  // namespace
}  // namespace rotsync::math
