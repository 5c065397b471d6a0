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

}  // namespace
}  // namespace rotsync::client
