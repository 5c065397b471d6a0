#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <vector>

#include "rotsync/math/quaternion.h"
#include "server/core/clock.h"
#include "server/runtime/room_registry.h"
#include "server/runtime/steady_clock.h"
#include "server/runtime/tick_driver.h"

namespace rotsync::runtime {
namespace {

using std::chrono::milliseconds;

// Records what the tick thread hands a room's publisher. publish() runs
// after the room's lock is released; the test waits on `cv`.
class RecordingPublisher : public RoomPublisher, public core::FrameSink {
 public:
  core::FrameSink& sink() override { return *this; }
  void after_tick(const core::Room& room) override { after_tick_ticks.push_back(room.last_tick()); }
  void begin(core::Tick tick, core::Nanos) override { current_tick = tick; objects = 0; }
  void object(std::string_view, core::ObjectIndex, const glm::quat&) override { ++objects; }
  void removed(std::string_view, core::ObjectIndex) override {}
  void end() override {}
  void publish() override {
    std::lock_guard lock(mu);
    published.push_back(current_tick);
    object_counts.push_back(objects);
    cv.notify_all();
  }
  void close() override { closed = true; }
  std::size_t subscriber_count() const override { return 0; }

  core::Tick current_tick = 0;
  int objects = 0;
  std::mutex mu;
  std::condition_variable cv;
  std::vector<core::Tick> published;
  std::vector<int> object_counts;
  std::vector<core::Tick> after_tick_ticks;  // tick thread only
  bool closed = false;
};

struct Created {
  std::shared_ptr<RoomHub> hub;
  RecordingPublisher* publisher;
};

Created create(RoomRegistry& r, const std::string& id, double hz, core::Nanos start) {
  auto p = std::make_unique<RecordingPublisher>();
  RecordingPublisher* raw = p.get();
  auto hub = r.create(id, hz, start, core::RoomLimits{}, 0, std::move(p));
  EXPECT_TRUE(hub.ok()) << hub.status();
  return {hub.ok() ? *hub : nullptr, raw};
}

TEST(RoomRegistry, CreateGetListRemove) {
  RoomRegistry r(3);
  const auto v0 = r.version();
  auto b = create(r, "b", 60, core::Nanos(0));
  create(r, "a", 30, core::Nanos(0));
  EXPECT_NE(r.version(), v0);
  EXPECT_EQ(r.create("a", 60, core::Nanos(0), {}, 0, nullptr).status().code(),
            absl::StatusCode::kAlreadyExists);
  create(r, "c", 60, core::Nanos(0));
  EXPECT_EQ(r.create("d", 60, core::Nanos(0), {}, 0, nullptr).status().code(),
            absl::StatusCode::kResourceExhausted);
  ASSERT_TRUE(r.get("a").ok());
  EXPECT_EQ(r.get("zz").status().code(), absl::StatusCode::kNotFound);
  const auto page = r.list("", 2);
  ASSERT_EQ(page.size(), 2u);
  EXPECT_EQ(page[0]->room.id(), "a");
  EXPECT_EQ(page[1]->room.id(), "b");
  EXPECT_EQ(r.list("b", 10).size(), 1u);
  ASSERT_TRUE(r.remove("b").ok());
  EXPECT_TRUE(b.publisher->closed);
  EXPECT_EQ(r.remove("b").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(r.size(), 2u);
}

// Driven with a simulated clock: each room ticks on its own deadlines and
// the driver reports the earliest next one.
TEST(TickDriver, RunsEachRoomOnItsOwnDeadlines) {
  RoomRegistry r(10);
  core::SimulatedClock clock;
  TickDriver driver(r, clock, nullptr);
  auto fast = create(r, "fast", 100, clock.now());  // 10 ms
  auto slow = create(r, "slow", 20, clock.now());   // 50 ms
  for (int ms = 0; ms <= 100; ++ms) {
    clock.set(milliseconds(ms));
    const auto next = driver.run_due(clock.now());
    ASSERT_TRUE(next.has_value());
    ASSERT_GT(*next, clock.now());
    ASSERT_LE(*next - clock.now(), milliseconds(10));
  }
  EXPECT_EQ(fast.publisher->published,
            (std::vector<core::Tick>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(slow.publisher->published, (std::vector<core::Tick>{0, 1, 2}));
  // after_tick() sees the room after each tick, before publish().
  EXPECT_EQ(fast.publisher->after_tick_ticks, fast.publisher->published);
  EXPECT_EQ(slow.publisher->after_tick_ticks, slow.publisher->published);
}

class CountingObserver : public TickObserver {
 public:
  void on_tick(const TickReport& report) override {
    missed += report.stats.missed;
    ++ticks;
  }
  std::uint64_t missed = 0;
  int ticks = 0;
};

TEST(TickDriver, OverrunSkipsTicksAndReportsThem) {
  RoomRegistry r(10);
  core::SimulatedClock clock;
  CountingObserver observer;
  TickDriver driver(r, clock, &observer);
  auto room = create(r, "r", 100, clock.now());
  driver.run_due(clock.now());
  clock.set(milliseconds(35));  // deadlines 10, 20, 30 passed
  driver.run_due(clock.now());
  EXPECT_EQ(room.publisher->published, (std::vector<core::Tick>{0, 3}));
  EXPECT_EQ(observer.missed, 2u);
  EXPECT_EQ(observer.ticks, 2);
}

// The real thread with the real clock: a 240 Hz room with a moving object
// publishes consecutive ticks; the test waits on the publisher (bounded).
TEST(TickDriver, ThreadTicksOnTheSteadyClock) {
  RoomRegistry r(10);
  SteadyClock clock;
  TickDriver driver(r, clock, nullptr);
  auto room = create(r, "live", 240, clock.now());
  {
    std::lock_guard lock(room.hub->mu);
    ASSERT_TRUE(room.hub->room.create_object({"o", math::identity(), 0.5, "", std::nullopt}).ok());
    ASSERT_TRUE(room.hub->room
                    .enqueue({"o", core::AbsoluteTarget{*math::from_axis_angle(math::Vec3(0, 1, 0), 3.0)}})
                    .ok());
  }
  driver.start();
  driver.wake();
  {
    std::unique_lock lock(room.publisher->mu);
    ASSERT_TRUE(room.publisher->cv.wait_for(lock, std::chrono::seconds(10), [&] {
      return room.publisher->published.size() >= 24;
    }));
  }
  driver.stop();
  const auto& ticks = room.publisher->published;
  for (std::size_t i = 1; i < ticks.size(); ++i) ASSERT_GT(ticks[i], ticks[i - 1]);
  // The object moved in every frame after the first.
  for (std::size_t i = 1; i < room.publisher->object_counts.size(); ++i) {
    ASSERT_EQ(room.publisher->object_counts[i], 1) << i;
  }
}

}  // namespace
}  // namespace rotsync::runtime

namespace rotsync::runtime {
namespace {

TEST(TickDriver, ShardsSplitTheRoomsBetweenThem) {
  RoomRegistry r(100);
  core::SimulatedClock clock;
  std::vector<Created> rooms;
  for (int i = 0; i < 20; ++i) rooms.push_back(create(r, "room-" + std::to_string(i), 60, clock.now()));
  TickDriver first(r, clock, nullptr, {0, 2});
  TickDriver second(r, clock, nullptr, {1, 2});
  first.run_due(clock.now());
  int ticked_by_first = 0;
  for (const Created& c : rooms) ticked_by_first += c.publisher->published.size() == 1 ? 1 : 0;
  second.run_due(clock.now());
  // Every room ticked exactly once, by one shard or the other, and both
  // shards had some (20 ids over two shards).
  for (const Created& c : rooms) EXPECT_EQ(c.publisher->published, (std::vector<core::Tick>{0}));
  EXPECT_GT(ticked_by_first, 0);
  EXPECT_LT(ticked_by_first, 20);
}

}  // namespace
}  // namespace rotsync::runtime
