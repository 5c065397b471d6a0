// Room::motions_since and motion_snapshot: a reader that holds only the
// motions they report (at rest, or a turn it evaluates with the closed form
// of rotsync::wire::turn_at_tick in double) has every object's orientation
// within 1e-5 rad of the room's at every tick, through random retargets
// (mid-turn too), speed changes, snaps, deletions, creations that reuse
// indexes, and skipped ticks; with keyframes it is sent every object again
// within the period; a turn's arrival reports nothing.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <string>

#include "rotsync/math/quaternion.h"
#include "rotsync/wire/segments.h"
#include "server/core/room.h"

namespace rotsync::core {
namespace motion_test {
namespace {

constexpr Nanos kPeriod(16'666'667);

class NullSink final : public FrameSink {
  void begin(Tick, Nanos) override {}
  void removed(std::string_view, ObjectIndex) override {}
  void object(std::string_view, ObjectIndex, const glm::quat&) override {}
  void end() override {}
};

// What a SEGMENTS client holds: motions by id.
class MotionReader final : public MotionSink {
 public:
  void begin(Tick tick, Nanos) override {
    tick_ = tick;
    reported.clear();
  }
  void removed(std::string_view id, ObjectIndex) override { motions.erase(std::string(id)); }
  void indexed(ObjectIndex, std::string_view) override {}
  void motion(std::string_view id, ObjectIndex, const Motion& m) override {
    EXPECT_TRUE(reported.insert({std::string(id), 0}).second) << "reported twice: " << id;
    wire::Turn turn;
    if (m.turning) {
      ++turns_reported;
      turn.origin = m.origin;
      turn.start = glm::dquat(m.start);
      turn.target = glm::dquat(m.target);
      turn.fraction = m.fraction_per_step;
      turn.steps = static_cast<std::uint32_t>(m.steps);
      EXPECT_GT(static_cast<std::int64_t>(tick_), m.origin);
      EXPECT_LT(static_cast<std::int64_t>(tick_) - m.origin, m.steps) << "an arrived turn is at rest";
    } else {
      turn.start = turn.target = glm::dquat(m.orientation);
    }
    motions[std::string(id)] = turn;
  }
  void end() override {}

  std::map<std::string, wire::Turn> motions;
  std::map<std::string, int> reported;
  std::size_t turns_reported = 0;

 private:
  Tick tick_ = 0;
};

void expect_matches(const Room& room, const MotionReader& reader, Tick tick) {
  const auto objects = room.list_objects("", 100'000);
  ASSERT_EQ(objects.size(), reader.motions.size()) << "tick " << tick;
  for (const ObjectInfo& o : objects) {
    const auto it = reader.motions.find(o.id);
    ASSERT_NE(it, reader.motions.end()) << o.id << " at tick " << tick;
    const glm::dquat q = wire::turn_at_tick(it->second, static_cast<double>(tick));
    EXPECT_LE(math::angle_between(o.orientation, math::Quat(q)), 1e-5)
        << o.id << " at tick " << tick;
  }
}

math::Quat random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  const double x = n(rng);
  const double y = n(rng);
  const double z = n(rng);
  const double w = n(rng);
  return glm::normalize(math::quat_xyzw(x, y, z, w));
}

TEST(RoomMotions, AReaderOfMotionsOnlyHasEveryOrientationAtEveryTick) {
  std::mt19937_64 rng(20261221);
  Room room("arena", 60, Nanos(0));
  NullSink null;
  int created = 0;
  const auto create = [&] {
    ObjectSpec spec;
    spec.id = "o" + std::to_string(created++);
    spec.orientation = random_unit(rng);
    spec.max_speed_rad_per_s = static_cast<double>(rng() % 50) / 10.0;
    ASSERT_TRUE(room.create_object(spec).ok());
  };
  for (int i = 0; i < 60; ++i) create();
  room.run_tick(1, kPeriod, 0, null);
  MotionReader reader;
  room.motion_snapshot(reader);
  expect_matches(room, reader, 1);
  Tick last = 1;
  for (Tick tick = 2; tick < 900; ++tick) {
    const auto objects = room.list_objects("", 1000);
    for (const ObjectInfo& o : objects) {
      switch (rng() % 60) {
        case 0:
        case 1:
        case 2:
          ASSERT_TRUE(room.enqueue({o.id, AbsoluteTarget{random_unit(rng)}}).ok());
          break;
        case 3:
          ASSERT_TRUE(room.enqueue({o.id, SetSpeed{static_cast<double>(rng() % 40) / 10.0}}).ok());
          break;
        case 4:
          ASSERT_TRUE(room.enqueue({o.id, Snap{random_unit(rng)}}).ok());
          break;
        case 5:
          if (rng() % 4 == 0) {
            ASSERT_TRUE(room.delete_object(o.id).ok());
          }
          break;
        default:
          break;
      }
    }
    if (rng() % 10 == 0) create();
    // Now and then an overrun: ticks skipped, turns advanced through them.
    std::uint64_t missed = 0;
    if (rng() % 50 == 0) {
      missed = 1 + rng() % 5;
      tick += missed;
    }
    room.run_tick(tick, kPeriod * static_cast<std::int64_t>(tick), missed, null);
    // Every other tick a frame, as with frame_interval_ticks 2.
    if (tick % 2 == 0) {
      ASSERT_TRUE(room.motions_since(last, reader));
      last = tick;
      expect_matches(room, reader, tick);
    }
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(reader.turns_reported, 500u);
}

// A room's first tick is 0: a turn that starts there has its origin at -1,
// and the closed form still gives every tick.
TEST(RoomMotions, ATurnOfTheFirstTickStartsBeforeIt) {
  Room room("arena", 60, Nanos(0));
  NullSink null;
  ASSERT_TRUE(room.create_object({"o", math::identity(), 1.0, "", std::nullopt}).ok());
  ASSERT_TRUE(room.enqueue({"o", AbsoluteTarget{*math::from_axis_angle(math::Vec3(0, 1, 0), 0.5)}})
                  .ok());
  room.run_tick(0, Nanos(0), 0, null);
  MotionReader reader;
  room.motion_snapshot(reader);
  ASSERT_EQ(reader.turns_reported, 1u);
  EXPECT_EQ(reader.motions.at("o").origin, -1);
  for (Tick t = 0; t < 40; ++t) {
    if (t > 0) room.run_tick(t, kPeriod * static_cast<std::int64_t>(t), 0, null);
    expect_matches(room, reader, t);
  }
}

TEST(RoomMotions, ArrivalIsNoChangeAndKeyframesVisitEveryObject) {
  Room room("arena", 60, Nanos(0));
  NullSink null;
  for (int i = 0; i < 30; ++i) {
    ASSERT_TRUE(room.create_object({"o" + std::to_string(i), math::identity(), 1.0, "",
                                    std::nullopt})
                    .ok());
  }
  room.run_tick(1, kPeriod, 0, null);
  ASSERT_TRUE(room.enqueue({"o3", AbsoluteTarget{*math::from_axis_angle(math::Vec3(0, 0, 1), 0.2)}})
                  .ok());
  room.run_tick(2, kPeriod * 2, 0, null);
  MotionReader reader;
  ASSERT_TRUE(room.motions_since(1, reader));
  ASSERT_EQ(reader.reported.size(), 1u);  // the turn, once
  for (Tick t = 3; t <= 30; ++t) {
    room.run_tick(t, kPeriod * static_cast<std::int64_t>(t), 0, null);
    ASSERT_TRUE(room.motions_since(t - 1, reader));
    EXPECT_TRUE(reader.reported.empty()) << "tick " << t;  // arrival (tick 14) included
  }
  EXPECT_EQ(room.moving_count(), 0u);
  // Keyframes: 7 a frame, round-robin: all 30 in 5 frames, none twice in 4.
  KeyframeCursor cursor{0, 7};
  std::map<std::string, int> seen;
  for (Tick t = 31; t <= 35; ++t) {
    room.run_tick(t, kPeriod * static_cast<std::int64_t>(t), 0, null);
    ASSERT_TRUE(room.motions_since(t - 1, reader, &cursor));
    EXPECT_EQ(reader.reported.size(), 7u);
    for (const auto& [id, unused] : reader.reported) ++seen[id];
  }
  EXPECT_EQ(seen.size(), 30u);
  for (const auto& [id, n] : seen) EXPECT_LE(n, 2) << id;
}

}  // namespace
}  // namespace motion_test
}  // namespace rotsync::core
