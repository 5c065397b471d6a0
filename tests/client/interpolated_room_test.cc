// InterpolatedRoom: exact constant-speed turns from 20 Hz frames sampled at
// 144 Hz, holds and removals, the short way across sign flips, the clock
// offset from jittered arrivals, capped extrapolation, option checks.
#include "rotsync/client/interpolated_room.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "rotsync/math/quaternion.h"

namespace rotsync::client {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;
using Time = std::chrono::system_clock::time_point;

const Time kEpoch = Time(std::chrono::seconds(1'800'000'000));

math::Quat about_y(double rad) { return *math::from_axis_angle(math::Vec3(0, 1, 0), rad); }

Frame frame(FrameKind kind, std::uint64_t tick, Time t,
            std::vector<std::pair<std::string, math::Quat>> objects,
            std::vector<std::string> removed = {}) {
  Frame f;
  f.kind = kind;
  f.tick = tick;
  f.server_time = t;
  for (auto& [id, q] : objects) f.objects.push_back({id, q, std::nullopt});
  f.removed_object_ids = std::move(removed);
  return f;
}

// The angle about +Y of a rotation about Y (sign-invariant).
double yaw(const math::Quat& q) {
  const math::Quat p = q.w < 0 ? -q : q;
  return 2 * std::atan2(p.y, p.w);
}

TEST(InterpolatedRoom, A20HzTurnSampledAt144HzIsExact) {
  InterpolatedRoom room;
  constexpr double kSpeed = 2.0;  // rad/s
  const nanoseconds step = milliseconds(50);
  for (int k = 0; k <= 20; ++k) {
    const Time t = kEpoch + k * step;
    ASSERT_TRUE(room.add_frame(frame(k == 0 ? FrameKind::kSnapshot : FrameKind::kDelta,
                                     static_cast<std::uint64_t>(3 * k), t,
                                     {{"ship", about_y(kSpeed * 0.05 * k)}}),
                               t + milliseconds(7))
                    .ok());
  }
  EXPECT_EQ(room.frame_interval(), step);
  EXPECT_EQ(room.delay(), 2 * step);
  EXPECT_EQ(room.clock_offset(), milliseconds(7));
  int interpolated = 0;
  for (int i = 0; i < 144; ++i) {
    const Time server = kEpoch + nanoseconds(i * 1'000'000'000LL / 144);
    const InterpolatedView v = room.sample_at_server(server);
    const InterpolatedObject& o = v.objects.at("ship");
    const double s = std::chrono::duration<double>(server - kEpoch).count();
    if (s <= 1.0) {
      ASSERT_EQ(o.status, SampleStatus::kInterpolated) << i;
      EXPECT_NEAR(yaw(o.orientation), kSpeed * s, 1e-9) << i;
      ++interpolated;
    } else {
      EXPECT_EQ(o.status, SampleStatus::kHeld) << i;  // past the last frame: held
      EXPECT_NEAR(yaw(o.orientation), kSpeed * 1.0, 1e-9);
    }
  }
  EXPECT_GT(interpolated, 140);
  // sample() is sample_at_server() at render - offset - delay.
  const Time render = kEpoch + milliseconds(500) + milliseconds(7) + 2 * step;
  EXPECT_NEAR(yaw(room.sample(render).objects.at("ship").orientation), kSpeed * 0.5, 1e-9);
  // Before the first frame: held at the first orientation.
  EXPECT_EQ(room.sample_at_server(kEpoch - milliseconds(1)).objects.at("ship").status,
            SampleStatus::kHeld);
}

TEST(InterpolatedRoom, AbsentObjectsHoldRemovalsRemoveSnapshotsReplace) {
  InterpolatedRoom room;
  const nanoseconds step = milliseconds(50);
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kSnapshot, 3, kEpoch,
                                   {{"a", about_y(0)}, {"b", about_y(0)}}),
                             kEpoch)
                  .ok());
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kDelta, 6, kEpoch + step, {{"a", about_y(0.1)}}),
                             kEpoch + step)
                  .ok());
  // b is absent from tick 9's frame: it holds until then, then turns.
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kDelta, 9, kEpoch + 2 * step, {{"a", about_y(0.2)}}),
                             kEpoch + 2 * step)
                  .ok());
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kDelta, 12, kEpoch + 3 * step,
                                   {{"a", about_y(0.3)}, {"b", about_y(0.4)}}),
                             kEpoch + 3 * step)
                  .ok());
  const auto v = room.sample_at_server(kEpoch + step + step / 2);
  EXPECT_NEAR(yaw(v.objects.at("a").orientation), 0.15, 1e-9);
  EXPECT_NEAR(yaw(v.objects.at("b").orientation), 0.0, 1e-12);  // held
  const auto w = room.sample_at_server(kEpoch + 2 * step + step / 2);
  EXPECT_NEAR(yaw(w.objects.at("b").orientation), 0.2, 1e-9);  // from 0 at tick 9 to 0.4
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kDelta, 15, kEpoch + 4 * step, {}, {"a"}),
                             kEpoch + 4 * step)
                  .ok());
  EXPECT_FALSE(room.sample_at_server(kEpoch).objects.contains("a"));
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kSnapshot, 18, kEpoch + 5 * step, {{"c", about_y(1)}}),
                             kEpoch + 5 * step)
                  .ok());
  EXPECT_EQ(room.size(), 1u);
  // Older than the last frame: refused, nothing changes.
  EXPECT_EQ(room.add_frame(frame(FrameKind::kDelta, 3, kEpoch, {{"c", about_y(0)}}), kEpoch).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_NEAR(yaw(room.sample_at_server(kEpoch + 9 * step).objects.at("c").orientation), 1, 1e-12);
}

TEST(InterpolatedRoom, SignFlipsInterpolateTheShortWay) {
  InterpolatedRoom room;
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kSnapshot, 1, kEpoch, {{"a", about_y(0.2)}}), kEpoch)
                  .ok());
  // The same kind of orientation, sent as its negation.
  ASSERT_TRUE(room.add_frame(frame(FrameKind::kDelta, 2, kEpoch + milliseconds(50),
                                   {{"a", -about_y(0.4)}}),
                             kEpoch + milliseconds(50))
                  .ok());
  const auto v = room.sample_at_server(kEpoch + milliseconds(25));
  EXPECT_NEAR(math::angle_between(v.objects.at("a").orientation, about_y(0.3)), 0, 1e-9);
}

TEST(InterpolatedRoom, TheOffsetIsTheLeastDelayedFrame) {
  InterpolatedRoom room;
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> jitter(0, 30);
  for (int k = 0; k < 40; ++k) {
    const Time t = kEpoch + k * milliseconds(50);
    const nanoseconds delay = milliseconds(12 + (k == 17 ? 0 : 1 + jitter(rng)));
    ASSERT_TRUE(room.add_frame(frame(k == 0 ? FrameKind::kSnapshot : FrameKind::kDelta, 0, t,
                                     {{"a", about_y(0.01 * k)}}),
                               t + delay)
                    .ok());
  }
  EXPECT_EQ(room.clock_offset(), milliseconds(12));
  room.set_clock_offset(milliseconds(3));
  EXPECT_EQ(room.clock_offset(), milliseconds(3));
}

TEST(InterpolatedRoom, ExtrapolationContinuesTheLastStepForAtMostItsCap) {
  auto room = InterpolatedRoom::create({.max_extrapolation = milliseconds(40)});
  ASSERT_TRUE(room.ok());
  for (int k = 0; k < 3; ++k) {
    const Time t = kEpoch + k * milliseconds(50);
    ASSERT_TRUE(room->add_frame(frame(k == 0 ? FrameKind::kSnapshot : FrameKind::kDelta, 0, t,
                                      {{"a", about_y(0.1 * k)}}),
                                t)
                    .ok());
  }
  const auto v = room->sample_at_server(kEpoch + milliseconds(125));
  EXPECT_EQ(v.status, SampleStatus::kExtrapolated);
  EXPECT_NEAR(yaw(v.objects.at("a").orientation), 0.25, 1e-9);
  // Capped at 40 ms past the newest frame.
  EXPECT_NEAR(yaw(room->sample_at_server(kEpoch + milliseconds(500)).objects.at("a").orientation),
              0.28, 1e-9);
}

TEST(InterpolatedRoom, OptionsAreChecked) {
  EXPECT_FALSE(InterpolatedRoom::create({.delay = nanoseconds(-1)}).ok());
  EXPECT_FALSE(InterpolatedRoom::create({.max_extrapolation = nanoseconds(-1)}).ok());
  EXPECT_FALSE(InterpolatedRoom::create({.frame_interval = nanoseconds(0)}).ok());
  EXPECT_FALSE(InterpolatedRoom::create({.history = 1}).ok());
  EXPECT_FALSE(InterpolatedRoom::create({.offset_window = 0}).ok());
  EXPECT_TRUE(InterpolatedRoom::create({.delay = milliseconds(100)}).ok());
  EXPECT_FALSE(InterpolatedRoom().sample(kEpoch).render_server_time.has_value());
}

// SEGMENTS: motions evaluated at the render tick.
constexpr nanoseconds kTick(16'666'667);

Frame motion_frame(FrameKind kind, std::uint64_t tick, std::vector<ObjectMotion> motions,
                   std::vector<std::string> removed = {}) {
  Frame f;
  f.kind = kind;
  f.encoding = FrameEncoding::kSegments;
  f.tick = tick;
  f.server_time = kEpoch + static_cast<std::int64_t>(tick) * kTick;
  f.removed_object_ids = std::move(removed);
  f.motions = std::move(motions);
  for (const ObjectMotion& m : f.motions) {
    f.objects.push_back({m.object_id, m.orientation_at(static_cast<double>(tick)), std::nullopt});
  }
  return f;
}

ObjectMotion turn(const std::string& id, std::int64_t origin, double from, double to,
                  std::uint32_t steps) {
  ObjectMotion m;
  m.object_id = id;
  m.turning = true;
  m.origin = origin;
  m.start = about_y(from);
  m.target = about_y(to);
  m.steps = steps;
  m.fraction_per_step = 1.0 / steps;
  m.orientation = m.orientation_at(static_cast<double>(origin + 1));
  return m;
}

ObjectMotion rest(const std::string& id, double at) {
  ObjectMotion m;
  m.object_id = id;
  m.orientation = about_y(at);
  return m;
}

TEST(InterpolatedRoomSegments, EvaluatesEachMotionAtTheFractionalRenderTick) {
  InterpolatedRoom room;
  // A turn from 0 to 1 rad over 100 ticks from tick 10; a rest.
  ASSERT_TRUE(room.add_frame(motion_frame(FrameKind::kSnapshot, 10,
                                          {turn("ship", 9, 0, 1, 100), rest("rock", 0.5)}),
                             kEpoch + 10 * kTick + milliseconds(3))
                  .ok());
  EXPECT_FALSE(room.tick_period().has_value());  // one frame: not measured yet
  EXPECT_EQ(room.sample_at_server(kEpoch + 20 * kTick).status, SampleStatus::kHeld);
  // A heartbeat 60 ticks on gives the period.
  ASSERT_TRUE(room.add_frame(motion_frame(FrameKind::kDelta, 70, {}),
                             kEpoch + 70 * kTick + milliseconds(3))
                  .ok());
  ASSERT_TRUE(room.tick_period().has_value());
  EXPECT_LE(std::abs((*room.tick_period() - kTick).count()), 1);
  EXPECT_EQ(room.delay(), 2 * *room.tick_period());
  // 144 Hz between ticks 30 and 31: the closed form at each fraction.
  for (int i = 0; i <= 4; ++i) {
    const double tick = 30 + i / 4.0;
    const Time server = kEpoch + nanoseconds(static_cast<std::int64_t>(tick * 16'666'667.0));
    const InterpolatedView v = room.sample_at_server(server);
    EXPECT_EQ(v.status, SampleStatus::kInterpolated);
    EXPECT_NEAR(yaw(v.objects.at("ship").orientation), (tick - 9) / 100, 1e-6) << tick;
    EXPECT_NEAR(yaw(v.objects.at("rock").orientation), 0.5, 1e-12);
  }
  // Past the newest frame: still exact, said to be extrapolated.
  const InterpolatedView later = room.sample_at_server(kEpoch + 90 * kTick);
  EXPECT_EQ(later.status, SampleStatus::kExtrapolated);
  EXPECT_NEAR(yaw(later.objects.at("ship").orientation), 0.81, 1e-6);
  // Arrival: exactly the target.
  EXPECT_NEAR(yaw(room.sample_at_server(kEpoch + 200 * kTick).objects.at("ship").orientation),
              1, 1e-12);
  // sample(): the local clock's offset (3 ms) and 2 ticks of delay.
  const InterpolatedView now = room.sample(kEpoch + 52 * kTick + milliseconds(3));
  EXPECT_NEAR(yaw(now.objects.at("ship").orientation), (50 - 9) / 100.0, 1e-4);
}

TEST(InterpolatedRoomSegments, ALateChangeTakesOverFromItsTickAndRemovalsApply) {
  InterpolationOptions o;
  o.tick_period = kTick;
  auto room = InterpolatedRoom::create(o);
  ASSERT_TRUE(room.ok());
  ASSERT_TRUE(room->add_frame(motion_frame(FrameKind::kSnapshot, 10,
                                           {turn("ship", 9, 0, 1, 100), rest("rock", 0.5)}),
                              kEpoch)
                  .ok());
  // At tick 40 the ship was stopped where it was (0.31 rad).
  ASSERT_TRUE(
      room->add_frame(motion_frame(FrameKind::kDelta, 40, {rest("ship", 0.31)}, {"rock"}), kEpoch)
          .ok());
  const auto at = [&](double tick) {
    return room->sample_at_server(kEpoch + nanoseconds(static_cast<std::int64_t>(tick * 16'666'667.0)));
  };
  EXPECT_NEAR(yaw(at(35).objects.at("ship").orientation), 0.26, 1e-6);  // the turn, before it
  EXPECT_NEAR(yaw(at(45).objects.at("ship").orientation), 0.31, 1e-12);  // the rest, after
  EXPECT_EQ(at(45).objects.count("rock"), 0u);
  EXPECT_EQ(room->size(), 1u);
  // A SNAPSHOT starts over.
  ASSERT_TRUE(room->add_frame(motion_frame(FrameKind::kSnapshot, 50, {rest("probe", 2)}), kEpoch)
                  .ok());
  EXPECT_EQ(at(50).objects.size(), 1u);
  EXPECT_NEAR(yaw(at(50).objects.at("probe").orientation), 2, 1e-12);
}

TEST(InterpolatedRoomSegments, ATickPeriodMustBePositive) {
  InterpolationOptions o;
  o.tick_period = nanoseconds(0);
  EXPECT_EQ(InterpolatedRoom::create(o).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rotsync::client
