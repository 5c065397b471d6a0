#include "server/core/room.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/rotate_towards.h"

namespace rotsync::core {
namespace {

using math::angle_between;
using math::from_axis_angle;
using math::identity;
using math::Quat;
using math::Vec3;

struct Frame {
  Tick tick = 0;
  Nanos time{0};
  std::map<std::string, Quat> objects;
  std::vector<std::string> removed;
  std::map<std::string, ObjectIndex> object_indexes;   // as object() reported them
  std::map<std::string, ObjectIndex> removed_indexes;  // as removed() reported them
  std::map<ObjectIndex, std::string> indexed;          // indexed()
  bool order_kept = true;  // removed, then indexed, then objects
  int phase = 0;
};

class RecordingSink : public FrameSink {
 public:
  void begin(Tick tick, Nanos server_time) override {
    Frame f;
    f.tick = tick;
    f.time = server_time;
    frames.push_back(std::move(f));
  }
  void object(std::string_view id, ObjectIndex index, const glm::quat& q) override {
    step(2);
    frames.back().objects[std::string(id)] = Quat(q);
    frames.back().object_indexes[std::string(id)] = index;
  }
  void removed(std::string_view id, ObjectIndex index) override {
    step(0);
    frames.back().removed.emplace_back(id);
    frames.back().removed_indexes[std::string(id)] = index;
  }
  void indexed(ObjectIndex index, std::string_view id) override {
    step(1);
    frames.back().indexed[index] = std::string(id);
  }
  void step(int phase) {
    Frame& f = frames.back();
    if (phase < f.phase) f.order_kept = false;
    f.phase = phase;
  }
  void end() override {}
  const Frame& last() const { return frames.back(); }
  std::vector<Frame> frames;
};

constexpr double kHz = 60;

Quat about_y(double deg) { return *from_axis_angle(Vec3(0, 1, 0), deg * math::kPi / 180); }

class RoomTest : public ::testing::Test {
 protected:
  Room room{"arena", kHz, Nanos(0)};
  RecordingSink sink;
  Tick next = 1;

  const Frame& tick() {
    room.run_tick(next, Nanos(static_cast<std::int64_t>(next) * 16'666'667), 0, sink);
    ++next;
    return sink.last();
  }
  void create(const std::string& id, double speed, Quat q = identity()) {
    ASSERT_TRUE(room.create_object({id, q, speed, "", std::nullopt}).ok());
  }
  void target(const std::string& id, const Quat& q) {
    ASSERT_TRUE(room.enqueue({id, AbsoluteTarget{q}}).ok());
  }
};

TEST_F(RoomTest, CreateGetListDelete) {
  create("b", 1.0);
  ASSERT_TRUE(room.create_object({"a", about_y(30), 2.0, "alice", Vec3(1, 2, 3)}).ok());
  const auto a = room.get_object("a");
  ASSERT_TRUE(a.ok());
  EXPECT_LT(angle_between(a->orientation, about_y(30)), 1e-7);
  EXPECT_TRUE(a->at_target);
  EXPECT_EQ(a->owner, "alice");
  EXPECT_EQ(*a->position, Vec3(1, 2, 3));
  EXPECT_FLOAT_EQ(static_cast<float>(a->max_speed_rad_per_s), 2.0f);
  const auto list = room.list_objects("", 10);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].id, "a");
  EXPECT_EQ(list[1].id, "b");
  EXPECT_EQ(room.list_objects("a", 10).size(), 1u);
  EXPECT_EQ(room.list_objects("", 1).size(), 1u);
  EXPECT_TRUE(room.delete_object("a").ok());
  EXPECT_EQ(room.get_object("a").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(room.object_count(), 1u);
}

TEST_F(RoomTest, RejectedRequestsChangeNothing) {
  create("a", 1.0);
  const auto before = *room.get_object("a");
  EXPECT_EQ(room.create_object({"a", identity(), 1.0, "", std::nullopt}).code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(room.create_object({"", identity(), 1.0, "", std::nullopt}).code(),
            absl::StatusCode::kInvalidArgument);
  const auto bad_speed = room.create_object({"c", identity(), -1.0, "", std::nullopt});
  EXPECT_EQ(bad_speed.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_speed.message().find("max_speed"), std::string::npos);
  const auto bad_q = room.create_object({"c", math::quat_xyzw(1, 2, 3, 4), 1.0, "", std::nullopt});
  EXPECT_EQ(bad_q.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_q.message().find("orientation"), std::string::npos);
  EXPECT_EQ(room.enqueue({"nobody", AbsoluteTarget{about_y(10)}}).code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(room.delete_object("nobody").code(), absl::StatusCode::kNotFound);
  // A batch with one unknown object queues nothing.
  EXPECT_EQ(room.enqueue_all({{"a", AbsoluteTarget{about_y(90)}},
                              {"nobody", AbsoluteTarget{about_y(10)}}})
                .code(),
            absl::StatusCode::kNotFound);
  tick();
  const auto after = *room.get_object("a");
  EXPECT_EQ(after.orientation, before.orientation);
  EXPECT_TRUE(after.at_target);
  EXPECT_EQ(room.object_count(), 1u);
}

TEST_F(RoomTest, ObjectLimitIsResourceExhausted) {
  Room small("small", kHz, Nanos(0), RoomLimits{2, 3});
  ASSERT_TRUE(small.create_object({"a", identity(), 1, "", std::nullopt}).ok());
  ASSERT_TRUE(small.create_object({"b", identity(), 1, "", std::nullopt}).ok());
  EXPECT_EQ(small.create_object({"c", identity(), 1, "", std::nullopt}).code(),
            absl::StatusCode::kResourceExhausted);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(small.enqueue({"a", Snap{identity()}}).ok());
  EXPECT_EQ(small.enqueue({"a", Snap{identity()}}).code(),
            absl::StatusCode::kResourceExhausted);
}

// One client (source) cannot fill a room's queue for the others; its share
// is free again once a tick has applied its commands. All or nothing.
TEST_F(RoomTest, OneSourceHoldsAtMostItsShareOfTheQueue) {
  Room r("r", kHz, Nanos(0), RoomLimits{10, 10, 4});
  ASSERT_TRUE(r.create_object({"a", identity(), 1, "", std::nullopt}).ok());
  const auto batch = [](std::size_t n) {
    return std::vector<Command>(n, Command{"a", Snap{identity()}});
  };
  ASSERT_TRUE(r.enqueue_all(batch(3), 7).ok());
  const absl::Status over = r.enqueue_all(batch(2), 7);
  EXPECT_EQ(over.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(std::string(over.message()),
            "room 'r' cannot queue 2 more commands from this client (3 of its commands "
            "waiting, configured maximum per client 4)");
  EXPECT_EQ(r.pending_from(7), 3u);  // nothing of the refused batch
  EXPECT_TRUE(r.enqueue_all(batch(1), 7).ok());
  EXPECT_TRUE(r.enqueue_all(batch(4), 8).ok());  // another client's share
  EXPECT_EQ(r.pending_count(), 8u);
  // The room's own limit still holds over all clients.
  EXPECT_EQ(r.enqueue_all(batch(3), 9).code(), absl::StatusCode::kResourceExhausted);
  RecordingSink s;
  r.run_tick(1, Nanos(16'666'667), 0, s);
  EXPECT_EQ(r.pending_from(7), 0u);
  EXPECT_TRUE(r.enqueue_all(batch(4), 7).ok());
}

TEST_F(RoomTest, LabelsAreTheOwnerAndPosition) {
  ASSERT_TRUE(room.create_object({"a", identity(), 1, "alice", Vec3(1, 2, 3)}).ok());
  ASSERT_TRUE(room.create_object({"b", identity(), 1, "", std::nullopt}).ok());
  auto a = room.labels("a");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->owner, "alice");
  EXPECT_EQ(a->position, Vec3(1, 2, 3));
  auto b = room.labels("b");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->owner, "");
  EXPECT_FALSE(b->position.has_value());
  EXPECT_EQ(room.labels("c").status().code(), absl::StatusCode::kNotFound);
}

// The target applies at the next tick; each tick moves at most
// max_speed / tick_hz of 3D angle; arrival takes ceil(angle / step) ticks
// and matches the double-precision rotate_towards trajectory.
TEST_F(RoomTest, TurnsAtMostMaxSpeedPerTickAndArrives) {
  const double speed = 2.0;  // rad/s
  const double step = speed / kHz;
  create("a", speed);
  const Quat goal = about_y(100);
  target("a", goal);
  const auto expected = math::steps_to_arrive(angle_between(identity(), goal), step);
  Quat previous = identity(), reference = identity();
  for (std::uint64_t k = 1; k <= expected; ++k) {
    const Frame& f = tick();
    ASSERT_EQ(f.objects.count("a"), 1u) << k;
    const Quat q = f.objects.at("a");
    // Frames carry float orientations: each is within about 1.2e-7 rad of
    // the exact one, so two consecutive ones may differ by 2.4e-7 more
    // than the step (a clang build rounds some that way).
    ASSERT_LE(angle_between(previous, q), step * (1 + 1e-6) + 3e-7) << k;
    reference = math::rotate_towards(reference, goal, step);
    ASSERT_LT(angle_between(q, reference), 1e-6) << k;
    previous = q;
  }
  EXPECT_LT(angle_between(previous, goal), 1e-7);
  const auto info = *room.get_object("a");
  EXPECT_TRUE(info.at_target);
  EXPECT_EQ(info.last_changed_tick, expected);
  EXPECT_EQ(room.moving_count(), 0u);
  // At rest it is in no frame and costs nothing.
  EXPECT_TRUE(tick().objects.empty());
}

TEST_F(RoomTest, LastTargetInATickWins) {
  create("a", 1.0);
  target("a", about_y(90));
  target("a", about_y(-45));
  tick();
  tick();
  const auto info = *room.get_object("a");
  EXPECT_LT(angle_between(info.target, about_y(-45)), 1e-7);
  EXPECT_LT(angle_between(info.orientation, about_y(-2 / kHz * 180 / math::kPi)), 1e-6);
}

TEST_F(RoomTest, RelativeRotationsComposeInArrivalOrder) {
  create("a", 100.0, about_y(90));
  const Quat about_x = *from_axis_angle(Vec3(1, 0, 0), math::kPi / 2);
  ASSERT_TRUE(room.enqueue({"a", RelativeTarget{about_x, RelativeFrame::kWorld}}).ok());
  ASSERT_TRUE(room.enqueue({"a", RelativeTarget{about_x, RelativeFrame::kLocal}}).ok());
  tick();
  // world first: x * yaw90; then local: (x * yaw90) * x.
  const Quat want = math::compose(about_x, math::compose(about_y(90), about_x));
  EXPECT_LT(angle_between(room.get_object("a")->target, want), 1e-6);
}

TEST_F(RoomTest, SnapSetsOrientationAtOnce) {
  create("a", 0.1);
  target("a", about_y(170));
  tick();
  ASSERT_TRUE(room.enqueue({"a", Snap{about_y(-120)}}).ok());
  const Frame& f = tick();
  EXPECT_LT(angle_between(f.objects.at("a"), about_y(-120)), 1e-7);
  EXPECT_TRUE(room.get_object("a")->at_target);
  EXPECT_EQ(room.moving_count(), 0u);
}

TEST_F(RoomTest, ATargetAfterASnapInOneTickTurnsFromTheSnappedOrientation) {
  create("a", 1.0);
  ASSERT_TRUE(room.enqueue({"a", Snap{about_y(90)}}).ok());
  target("a", about_y(0));  // arrives after the snap, in the same tick
  const double step_deg = 1.0 / kHz * 180 / math::kPi;  // ~0.955 degrees
  const Frame& f = tick();
  // Snapped to 90 degrees, then one step toward 0 in the same tick.
  EXPECT_LT(angle_between(f.objects.at("a"), about_y(90 - step_deg)), 1e-6);
  EXPECT_EQ(room.moving_count(), 1u);
  EXPECT_FALSE(room.get_object("a")->at_target);
  for (int i = 0; i < 100; ++i) tick();
  EXPECT_TRUE(room.get_object("a")->at_target);
  EXPECT_LT(angle_between(room.get_object("a")->orientation, about_y(0)), 1e-7);
}

TEST_F(RoomTest, SnappedRelativeRotationSetsOrientationAtOnce) {
  create("a", 0.1, about_y(30));
  ASSERT_TRUE(room.enqueue({"a", RelativeTarget{about_y(60), RelativeFrame::kWorld, true}}).ok());
  const Frame& f = tick();
  EXPECT_LT(angle_between(f.objects.at("a"), about_y(90)), 1e-6);
  EXPECT_TRUE(room.get_object("a")->at_target);
  EXPECT_EQ(room.moving_count(), 0u);
}

// A snap to where the object already is (q, or -q: the same orientation)
// changes nothing: no frame entry, the same last_changed_tick, the same
// stored bits (not flipped to -q). So for a relative snap by the
// identity, and a snap away and back within one tick.
TEST_F(RoomTest, ASnapToTheCurrentOrientationChangesNothing) {
  const Quat q = about_y(37);
  const Quat y10 = about_y(10);
  const std::vector<std::pair<std::string, std::vector<CommandKind>>> cases = {
      {"snap q", {Snap{q}}},
      {"snap -q", {Snap{-q}}},
      {"relative snap by identity, world", {RelativeTarget{identity(), RelativeFrame::kWorld, true}}},
      {"relative snap by identity, local", {RelativeTarget{identity(), RelativeFrame::kLocal, true}}},
      {"relative snap by -identity", {RelativeTarget{-identity(), RelativeFrame::kWorld, true}}},
      {"snap away and back", {Snap{y10}, Snap{-q}}},
  };
  for (const auto& [name, commands] : cases) {
    SCOPED_TRACE(name);
    const std::string id = "a" + std::to_string(next);
    create(id, 1.0, q);
    const Frame created = tick();
    ASSERT_EQ(created.objects.count(id), 1u);
    const auto before = *room.get_object(id);
    for (const CommandKind& c : commands) ASSERT_TRUE(room.enqueue({id, c}).ok());
    const Frame f = tick();
    EXPECT_EQ(f.objects.count(id), 0u);
    const auto after = *room.get_object(id);
    EXPECT_EQ(after.last_changed_tick, before.last_changed_tick);
    EXPECT_EQ(after.orientation, before.orientation);  // bit for bit, same sign
    EXPECT_TRUE(after.at_target);
    EXPECT_EQ(room.moving_count(), 0u);
    RecordingSink snap;
    room.snapshot(snap);
    EXPECT_EQ(snap.last().objects.at(id), before.orientation);
  }
}

// The target held as -orientation (a target of -q is q): a relative snap
// by the identity sets the orientation to that target, still q.
TEST_F(RoomTest, ARelativeSnapByTheIdentityDoesNotFlipTheSign) {
  const Quat q = about_y(-50);
  create("a", 1.0, q);
  tick();
  target("a", -q);
  EXPECT_TRUE(tick().objects.empty());
  const auto before = *room.get_object("a");
  ASSERT_TRUE(before.at_target);
  ASSERT_TRUE(room.enqueue({"a", RelativeTarget{identity(), RelativeFrame::kWorld, true}}).ok());
  EXPECT_TRUE(tick().objects.empty());
  const auto after = *room.get_object("a");
  EXPECT_EQ(after.orientation, before.orientation);
  EXPECT_EQ(after.last_changed_tick, before.last_changed_tick);
}

// A turning object snapped to the orientation it has reached stops there:
// it did not move in this tick, so the frame does not carry it.
TEST_F(RoomTest, SnappingATurningObjectWhereItIsStopsItWithoutAFrameEntry) {
  create("a", 1.0);
  target("a", about_y(90));
  tick();
  tick();
  const auto before = *room.get_object("a");
  ASSERT_FALSE(before.at_target);
  ASSERT_TRUE(room.enqueue({"a", Snap{-before.orientation}}).ok());
  EXPECT_TRUE(tick().objects.empty());
  const auto after = *room.get_object("a");
  EXPECT_EQ(after.orientation, before.orientation);
  EXPECT_EQ(after.last_changed_tick, before.last_changed_tick);
  EXPECT_TRUE(after.at_target);
  EXPECT_EQ(room.moving_count(), 0u);
  EXPECT_TRUE(tick().objects.empty());
}

TEST_F(RoomTest, SpeedChangeAppliesFromTheNextTick) {
  create("a", 1.0);
  target("a", about_y(90));
  tick();
  const Quat after_one = room.get_object("a")->orientation;
  ASSERT_TRUE(room.enqueue({"a", SetSpeed{3.0}}).ok());
  tick();
  EXPECT_NEAR(angle_between(after_one, room.get_object("a")->orientation), 3.0 / kHz, 1e-6);
  ASSERT_TRUE(room.enqueue({"a", SetSpeed{0.0}}).ok());
  const Quat before_stop = room.get_object("a")->orientation;
  EXPECT_TRUE(tick().objects.empty());
  EXPECT_EQ(room.get_object("a")->orientation, before_stop);
  EXPECT_FALSE(room.get_object("a")->at_target);
}

TEST_F(RoomTest, FramesCarryCreatedChangedAndRemovedOnly) {
  create("still", 1.0);
  create("mover", 1.0);
  const Frame& first = tick();
  EXPECT_EQ(first.objects.size(), 2u);  // both announced once
  EXPECT_TRUE(tick().objects.empty());
  target("mover", about_y(45));
  const Frame& moving = tick();
  EXPECT_EQ(moving.objects.size(), 1u);
  EXPECT_EQ(moving.objects.count("mover"), 1u);
  ASSERT_TRUE(room.delete_object("still").ok());
  const Frame& gone = tick();
  EXPECT_EQ(gone.removed, std::vector<std::string>{"still"});
  EXPECT_EQ(gone.objects.count("still"), 0u);
  EXPECT_EQ(gone.tick, next - 1);
}

// A subscriber that fell behind at tick `since` catches up with one frame:
// the latest orientation of everything changed after it, and the deletions.
TEST_F(RoomTest, ChangesSinceCoalescesWhatASubscriberMissed) {
  create("a", 1.0);
  create("b", 1.0);
  create("c", 1.0);
  tick();  // tick 1 announces a, b, c
  const Tick since = next - 1;
  target("a", about_y(60));
  tick();
  tick();
  ASSERT_TRUE(room.delete_object("b").ok());
  create("d", 1.0);
  tick();
  const Quat a_now = room.get_object("a")->orientation;
  RecordingSink catchup;
  ASSERT_TRUE(room.changes_since(since, catchup));
  ASSERT_EQ(catchup.frames.size(), 1u);
  const Frame& f = catchup.last();
  EXPECT_EQ(f.tick, next - 1);
  EXPECT_EQ(f.objects.size(), 2u);  // a (moved) and d (created); c unchanged
  EXPECT_EQ(f.objects.at("a"), a_now);
  EXPECT_EQ(f.objects.count("d"), 1u);
  EXPECT_EQ(f.removed, std::vector<std::string>{"b"});
  // Up to date: nothing.
  RecordingSink none;
  ASSERT_TRUE(room.changes_since(next - 1, none));
  EXPECT_TRUE(none.last().objects.empty());
  EXPECT_TRUE(none.last().removed.empty());
}

// Commands queued for an object are its own: deleting it drops them, and
// an object created again with the same id before the tick starts from
// its creation state, whatever its predecessor was sent (each kind of
// command; a batch too). Commands sent after the re-creation apply.
TEST_F(RoomTest, ARecreatedObjectDoesNotInheritTheCommandsOfTheDeletedOne) {
  const Quat born = about_y(20);
  const std::vector<std::pair<std::string, CommandKind>> kinds = {
      {"target", AbsoluteTarget{about_y(120)}},
      {"relative", RelativeTarget{about_y(45), RelativeFrame::kWorld}},
      {"relative local", RelativeTarget{about_y(45), RelativeFrame::kLocal}},
      {"relative snap", RelativeTarget{about_y(45), RelativeFrame::kWorld, true}},
      {"snap", Snap{about_y(-70)}},
      {"speed", SetSpeed{0.25}},
  };
  for (const bool batch : {false, true}) {
    for (const auto& [name, kind] : kinds) {
      SCOPED_TRACE(name + (batch ? " (batch)" : ""));
      const std::string id = "a" + std::to_string(next);
      create(id, 1.0, about_y(-30));
      tick();
      if (batch) {
        ASSERT_TRUE(room.enqueue_all({{id, kind}, {id, kind}}).ok());
      } else {
        ASSERT_TRUE(room.enqueue({id, kind}).ok());
      }
      ASSERT_TRUE(room.delete_object(id).ok());
      create(id, 2.0, born);
      const Quat created_as = room.get_object(id)->orientation;
      const Frame f = tick();  // a copy: the next ticks grow sink.frames
      EXPECT_EQ(f.removed, std::vector<std::string>{id});
      ASSERT_EQ(f.objects.count(id), 1u);
      EXPECT_EQ(f.objects.at(id), created_as);
      for (int k = 0; k < 3; ++k) {
        const auto info = *room.get_object(id);
        EXPECT_EQ(info.orientation, created_as) << k;
        EXPECT_TRUE(info.at_target) << k;
        EXPECT_LT(angle_between(info.target, born), 1e-7) << k;
        EXPECT_FLOAT_EQ(static_cast<float>(info.max_speed_rad_per_s), 2.0f) << k;
        EXPECT_EQ(info.last_changed_tick, f.tick) << k;
        EXPECT_TRUE(tick().objects.empty()) << k;
      }
      EXPECT_EQ(room.moving_count(), 0u);
    }
  }
}

TEST_F(RoomTest, CommandsSentAfterARecreationApply) {
  create("a", 1.0);
  target("a", about_y(-90));
  ASSERT_TRUE(room.delete_object("a").ok());
  create("a", 1.0);
  target("a", about_y(90));                                  // dropped
  ASSERT_TRUE(room.enqueue({"a", SetSpeed{0.5}}).ok());      // dropped
  ASSERT_TRUE(room.delete_object("a").ok());
  create("a", 2.0);
  ASSERT_TRUE(room.enqueue({"a", SetSpeed{3.0}}).ok());  // the third one's
  target("a", about_y(60));
  const Frame& f = tick();
  const auto info = *room.get_object("a");
  EXPECT_FLOAT_EQ(static_cast<float>(info.max_speed_rad_per_s), 3.0f);
  EXPECT_LT(angle_between(info.target, about_y(60)), 1e-7);
  EXPECT_NEAR(angle_between(identity(), f.objects.at("a")), 3.0 / kHz, 1e-6);
}

// An id deleted, created again and deleted again: a frame (one tick's, or
// a coalesced one over several ticks) lists its removal once. Applied
// removals first, the frames give the room's state in each case.
TEST_F(RoomTest, AFrameListsARemovedIdOnce) {
  create("a", 1.0);
  create("b", 1.0);
  tick();
  const Tick since = next - 1;
  // In one tick: deleted, re-created, deleted, re-created.
  ASSERT_TRUE(room.delete_object("a").ok());
  create("a", 1.0, about_y(10));
  ASSERT_TRUE(room.delete_object("a").ok());
  create("a", 1.0, about_y(20));
  // Created and deleted within the tick.
  create("c", 1.0);
  ASSERT_TRUE(room.delete_object("c").ok());
  const Frame one = tick();
  EXPECT_EQ(one.removed, (std::vector<std::string>{"a", "c"}));
  ASSERT_EQ(one.objects.count("a"), 1u);
  EXPECT_LT(angle_between(one.objects.at("a"), about_y(20)), 1e-7);
  EXPECT_EQ(one.objects.count("c"), 0u);
  // Over ticks: b deleted, re-created, deleted.
  ASSERT_TRUE(room.delete_object("b").ok());
  tick();
  create("b", 1.0);
  tick();
  ASSERT_TRUE(room.delete_object("b").ok());
  tick();
  RecordingSink catchup;
  ASSERT_TRUE(room.changes_since(since, catchup));
  std::vector<std::string> removed = catchup.last().removed;
  std::sort(removed.begin(), removed.end());
  EXPECT_EQ(removed, (std::vector<std::string>{"a", "b", "c"}));
  // Removals first: a is there (re-created), b and c are not.
  std::map<std::string, Quat> state{{"a", identity()}, {"b", identity()}};
  for (const auto& id : catchup.last().removed) state.erase(id);
  for (const auto& [id, q] : catchup.last().objects) state[id] = q;
  ASSERT_EQ(state.size(), 1u);
  EXPECT_LT(angle_between(state.at("a"), about_y(20)), 1e-7);
}

TEST_F(RoomTest, ChangesSinceRefusesWhenDeletionsAreForgotten) {
  Room r("r", kHz, Nanos(0), RoomLimits{100, 100, 100, 2});
  RecordingSink out;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.create_object({"o" + std::to_string(i), identity(), 1, "", std::nullopt}).ok());
  }
  r.run_tick(1, Nanos(0), 0, out);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(r.delete_object("o" + std::to_string(i)).ok());
    r.run_tick(static_cast<Tick>(2 + i), Nanos(0), 0, out);
  }
  RecordingSink catchup;
  EXPECT_FALSE(r.changes_since(1, catchup));  // the deletion at tick 2 is gone
  EXPECT_TRUE(catchup.frames.empty());
  EXPECT_TRUE(r.changes_since(2, catchup));
  EXPECT_EQ(catchup.last().removed, (std::vector<std::string>{"o1", "o2"}));
}

TEST_F(RoomTest, DeletingAMovingObjectKeepsOthersTurning) {
  for (int i = 0; i < 50; ++i) {
    const std::string id = "o" + std::to_string(i);
    create(id, 1.0 + i * 0.1);
    target(id, about_y(10 + i));
  }
  tick();
  for (int i = 0; i < 50; i += 3) ASSERT_TRUE(room.delete_object("o" + std::to_string(i)).ok());
  for (int k = 0; k < 200; ++k) tick();
  for (int i = 0; i < 50; ++i) {
    const auto info = room.get_object("o" + std::to_string(i));
    if (i % 3 == 0) {
      EXPECT_FALSE(info.ok());
    } else {
      ASSERT_TRUE(info.ok());
      EXPECT_TRUE(info->at_target) << i;
      EXPECT_LT(angle_between(info->orientation, about_y(10 + i)), 1e-6) << i;
    }
  }
}

TEST_F(RoomTest, IdenticalInputsGiveIdenticalFrames) {
  auto run = [](RecordingSink& out) {
    Room r("r", kHz, Nanos(0));
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> deg(-180, 180);
    for (int i = 0; i < 20; ++i) {
      (void)r.create_object({"o" + std::to_string(i), identity(), 1.5, "", std::nullopt});
    }
    for (Tick t = 1; t <= 300; ++t) {
      if (t % 17 == 0) {
        for (int i = 0; i < 20; i += 2) {
          (void)r.enqueue({"o" + std::to_string(i), AbsoluteTarget{about_y(deg(rng))}});
        }
      }
      r.run_tick(t, Nanos(0), 0, out);
    }
  };
  RecordingSink a, b;
  run(a);
  run(b);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    ASSERT_EQ(a.frames[i].objects, b.frames[i].objects) << i;
  }
}

// The room's views of its state agree with the frames it sent, whatever
// mix of commands, creations, deletions and re-creations of the same ids
// came before: get_object() reports each object's orientation as of its
// last frame and the tick of that frame, snapshot() is the fold of every
// frame, and changes_since(k) applied to the fold of the frames up to k
// gives the same state. A fold applies a frame's removed ids first, then
// its objects (the order the proto prescribes). A frame lists an id at
// most once in its removals. (Turning objects keep their current
// orientation in the turn set, at-rest ones in the object: this is what
// checks that the two never disagree.) An object created again with a
// deleted one's id starts at rest where it was created, whatever was
// queued for its predecessor.
TEST_F(RoomTest, StateReadsAgreeWithTheFramesSent) {
  std::mt19937_64 rng(4242);
  std::uniform_int_distribution<int> pick_object(0, 29), pick_action(0, 99);
  std::uniform_real_distribution<double> deg(-180, 180);
  struct Seen {
    Quat orientation;
    Tick tick;
  };
  using State = std::map<std::string, Quat>;
  std::map<std::string, Seen> world;  // the fold of every frame
  std::map<Tick, State> world_at;     // the fold of the frames up to a tick
  world_at[0] = {};
  const auto apply_frame = [](State& state, const Frame& g) {
    for (const auto& id : g.removed) state.erase(id);
    for (const auto& [id, q] : g.objects) state[id] = q;
  };
  const auto has_duplicates = [](std::vector<std::string> ids) {
    std::sort(ids.begin(), ids.end());
    return std::adjacent_find(ids.begin(), ids.end()) != ids.end();
  };
  std::vector<Frame> frames;
  int created = 0, recreated = 0, recreated_with_commands = 0;
  for (int step = 0; step < 400; ++step) {
    // Created in this step and sent nothing since: their creation state.
    std::map<std::string, Quat> fresh;
    // Ids with commands queued in this step.
    std::set<std::string> commanded;
    const auto create_as = [&](const std::string& id, int action) {
      ASSERT_TRUE(room.create_object({id, about_y(deg(rng)), 0.5 + action * 0.05, "", std::nullopt}).ok());
      fresh[id] = room.get_object(id)->orientation;
      ++created;
    };
    for (int c = 0; c < 8; ++c) {
      const std::string id = "o" + std::to_string(pick_object(rng));
      const int action = pick_action(rng);
      if (!room.has_object(id)) {
        if (action < 50) create_as(id, action);
        continue;
      }
      if (action < 74) {
        fresh.erase(id);
        commanded.insert(id);
      }
      if (action < 40) {
        target(id, about_y(deg(rng)));
      } else if (action < 50) {
        ASSERT_TRUE(room.enqueue({id, Snap{about_y(deg(rng))}}).ok());
      } else if (action < 60) {
        ASSERT_TRUE(room.enqueue({id, RelativeTarget{about_y(deg(rng)), RelativeFrame::kWorld, action < 55}}).ok());
      } else if (action < 70) {
        ASSERT_TRUE(room.enqueue({id, SetSpeed{action < 65 ? 0.0 : 2.5}}).ok());
      } else if (action < 74) {
        ASSERT_TRUE(room.delete_object(id).ok());
      } else if (action < 84) {
        // Deleted and created again before the tick.
        recreated_with_commands += commanded.count(id) > 0 ? 1 : 0;
        ASSERT_TRUE(room.delete_object(id).ok());
        create_as(id, action);
        ++recreated;
      }
    }
    const Frame f = tick();
    frames.push_back(f);
    ASSERT_FALSE(has_duplicates(f.removed)) << step;
    for (const auto& id : f.removed) world.erase(id);
    for (const auto& [id, q] : f.objects) world[id] = Seen{q, f.tick};
    State& fold = world_at[f.tick];
    fold = std::prev(world_at.find(f.tick))->second;
    apply_frame(fold, f);

    ASSERT_EQ(world.size(), room.object_count()) << step;
    for (const auto& [id, seen] : world) {
      const auto info = room.get_object(id);
      ASSERT_TRUE(info.ok()) << id;
      ASSERT_EQ(info->orientation, seen.orientation) << id << " at step " << step;
      ASSERT_EQ(info->last_changed_tick, seen.tick) << id << " at step " << step;
    }
    for (const auto& [id, q] : fresh) {
      const auto info = room.get_object(id);
      ASSERT_TRUE(info.ok()) << id;
      ASSERT_EQ(info->orientation, q) << id << " at step " << step;
      ASSERT_TRUE(info->at_target) << id << " at step " << step;
      ASSERT_EQ(f.objects.count(id), 1u) << id << " at step " << step;
    }
    if (step % 25 == 24) {
      RecordingSink snap;
      room.snapshot(snap);
      std::map<std::string, Quat> all;
      for (const auto& [id, seen] : world) all[id] = seen.orientation;
      ASSERT_EQ(snap.last().objects, all) << step;
      for (std::size_t back : {1u, 3u, 10u, 25u}) {
        const Tick since = f.tick - back;
        RecordingSink catchup;
        ASSERT_TRUE(room.changes_since(since, catchup));
        const Frame& g = catchup.last();
        ASSERT_FALSE(has_duplicates(g.removed)) << step << " since " << since;
        State caught_up = world_at.at(since);
        apply_frame(caught_up, g);
        ASSERT_EQ(caught_up, all) << step << " since " << since;
        // What it lists: the latest orientation of each object changed
        // after `since`, and each id deleted after it, once.
        State changed;
        std::set<std::string> removed;
        for (const Frame& h : frames) {
          if (h.tick <= since) continue;
          for (const auto& id : h.removed) {
            changed.erase(id);
            removed.insert(id);
          }
          for (const auto& [id, q] : h.objects) changed[id] = q;
        }
        // An id deleted then created again is both removed and present.
        ASSERT_EQ(g.objects, changed) << step << " since " << since;
        ASSERT_EQ(std::set<std::string>(g.removed.begin(), g.removed.end()), removed)
            << step << " since " << since;
      }
    }
  }
  EXPECT_GT(created, 30);
  EXPECT_GT(recreated, 30);
  EXPECT_GT(recreated_with_commands, 10);
}

TEST_F(RoomTest, TicksOnTheScheduleWithASimulatedClock) {
  SimulatedClock clock;
  Room r("r", 50, clock.now());  // 20 ms
  ASSERT_TRUE(r.create_object({"a", identity(), 1.0, "", std::nullopt}).ok());
  ASSERT_TRUE(r.enqueue({"a", AbsoluteTarget{about_y(90)}}).ok());
  RecordingSink out;
  ASSERT_TRUE(r.tick_if_due(clock.now(), out).has_value());  // tick 0
  clock.advance(std::chrono::milliseconds(19));
  EXPECT_FALSE(r.tick_if_due(clock.now(), out).has_value());
  clock.advance(std::chrono::milliseconds(1));
  const auto t1 = r.tick_if_due(clock.now(), out);
  ASSERT_TRUE(t1.has_value());
  EXPECT_EQ(t1->tick, 1u);
  EXPECT_EQ(out.last().time, std::chrono::milliseconds(20));
  // A 70 ms stall: ticks 2 and 3 are skipped, tick 4 runs, and the turn
  // moved in the skipped ticks too: three steps.
  const Quat before = r.get_object("a")->orientation;
  clock.advance(std::chrono::milliseconds(70));
  const auto t4 = r.tick_if_due(clock.now(), out);
  ASSERT_TRUE(t4.has_value());
  EXPECT_EQ(t4->tick, 4u);
  EXPECT_EQ(t4->missed, 2u);
  EXPECT_NEAR(angle_between(before, r.get_object("a")->orientation), 3 * 1.0 / 50, 1e-6);
}

}  // namespace
}  // namespace rotsync::core

namespace rotsync::core {
namespace {

class RoomIndexTest : public RoomTest {
 protected:
  void create(const std::string& id) { RoomTest::create(id, 1.0); }
  ObjectIndex index(const std::string& id) { return *room.index_of(id); }
};

TEST_F(RoomIndexTest, IndexesAreStableAndTheSmallestFreeOneIsGivenFirst) {
  for (const char* id : {"a", "b", "c", "d"}) create(id);
  EXPECT_EQ(index("a"), 0u);
  EXPECT_EQ(index("d"), 3u);
  ASSERT_TRUE(room.delete_object("c").ok());
  ASSERT_TRUE(room.delete_object("a").ok());
  // "d" moved into a's slot (swap removal) but keeps its index.
  EXPECT_EQ(index("d"), 3u);
  EXPECT_EQ(index("b"), 1u);
  create("e");
  create("f");
  create("g");
  EXPECT_EQ(index("e"), 0u);
  EXPECT_EQ(index("f"), 2u);
  EXPECT_EQ(index("g"), 4u);
  EXPECT_EQ(room.index_of("a").status().code(), absl::StatusCode::kNotFound);
}

TEST_F(RoomIndexTest, AFrameIndexesItsNewObjectsBetweenRemovalsAndObjects) {
  create("a");
  create("b");
  tick();
  ASSERT_TRUE(room.delete_object("a").ok());
  create("c");  // takes a's index in the same tick
  // Created and given a target in the same tick: it turns, and is still
  // indexed in this frame.
  create("d");
  ASSERT_TRUE(room.enqueue({"d", AbsoluteTarget{about_y(90)}}).ok());
  const Frame& f = tick();
  EXPECT_TRUE(f.order_kept);
  EXPECT_EQ(f.removed_indexes.at("a"), 0u);
  EXPECT_EQ(f.indexed, (std::map<ObjectIndex, std::string>{{0, "c"}, {2, "d"}}));
  EXPECT_EQ(f.object_indexes.at("c"), 0u);
  EXPECT_EQ(f.object_indexes.at("d"), 2u);
  EXPECT_FALSE(f.object_indexes.contains("b"));  // at rest, known: not indexed again
  // The next frame indexes nothing: d still turns, under the index it had.
  const Frame& g = tick();
  EXPECT_TRUE(g.indexed.empty());
  EXPECT_EQ(g.object_indexes.at("d"), 2u);
}

TEST_F(RoomIndexTest, SnapshotsAndCatchUpsIndexEveryObjectTheyCarry) {
  for (const char* id : {"a", "b", "c"}) create(id);
  tick();
  const Tick seen = room.last_tick();
  ASSERT_TRUE(room.delete_object("a").ok());
  ASSERT_TRUE(room.enqueue({"c", AbsoluteTarget{about_y(1)}}).ok());
  tick();
  create("d");
  tick();

  room.snapshot(sink);
  const Frame& s = sink.last();
  EXPECT_TRUE(s.order_kept);
  EXPECT_EQ(s.indexed, (std::map<ObjectIndex, std::string>{{0, "d"}, {1, "b"}, {2, "c"}}));

  ASSERT_TRUE(room.changes_since(seen, sink));
  const Frame& c = sink.last();
  EXPECT_TRUE(c.order_kept);
  EXPECT_EQ(c.removed_indexes, (std::map<std::string, ObjectIndex>{{"a", 0}}));
  // d was created since: indexed; c existed (its index is known) and turned.
  EXPECT_EQ(c.indexed, (std::map<ObjectIndex, std::string>{{0, "d"}}));
  EXPECT_EQ(c.object_indexes, (std::map<std::string, ObjectIndex>{{"c", 2}, {"d", 0}}));
}

}  // namespace
}  // namespace rotsync::core

namespace rotsync::core {
namespace {

// An overloaded server skips ticks; an object's orientation at tick k is
// the same whether or not the ticks before it ran.
TEST(RoomSkippedTicks, AnOrientationIsAFunctionOfTheTickNumber) {
  const auto run = [](const std::vector<Tick>& ticks) {
    Room room("r", 60, Nanos(0));
    for (int i = 0; i < 8; ++i) {
      const std::string id = "o" + std::to_string(i);
      EXPECT_TRUE(room.create_object({id, identity(), 0.5 + i, "", std::nullopt}).ok());
      EXPECT_TRUE(room.enqueue({id, AbsoluteTarget{about_y(170 - 20.0 * i)}}).ok());
    }
    RecordingSink sink;
    Tick previous = 0;
    for (const Tick t : ticks) {
      room.run_tick(t, Nanos(static_cast<std::int64_t>(t) * 16'666'667), t - previous - 1, sink);
      previous = t;
    }
    std::map<std::string, glm::quat> out;
    for (const ObjectInfo& o : room.list_objects("", 100)) out[o.id] = glm::quat(o.orientation);
    return std::make_pair(out, sink.last().objects.size());
  };
  std::vector<Tick> every;
  for (Tick t = 1; t <= 90; ++t) every.push_back(t);
  const auto [all, all_changed] = run(every);
  // Ticks 2..40 and 61..88 skipped: the first tick after each gap catches up.
  const auto [gappy, gappy_changed] = run({1, 41, 42, 60, 89, 90});
  ASSERT_EQ(all.size(), gappy.size());
  for (const auto& [id, q] : all) {
    const glm::quat g = gappy.at(id);
    EXPECT_EQ(std::memcmp(&q, &g, sizeof q), 0) << id;
  }
  EXPECT_EQ(all_changed, gappy_changed);
}

}  // namespace
}  // namespace rotsync::core
