// rotsync::client::RoomState: frames applied as rotsync.v1.Frame says,
// removals first, then objects; a snapshot replaces the state. No server.
#include "rotsync/client/room_state.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "rotsync/math/quaternion.h"

namespace rotsync::client {
namespace {

math::Quat yaw(double rad) { return *math::from_axis_angle(math::Vec3(0, 1, 0), rad); }

Frame frame(FrameKind kind, std::uint64_t tick,
            std::vector<std::pair<std::string, math::Quat>> objects,
            std::vector<std::string> removed = {}) {
  Frame f;
  f.room_id = "arena";
  f.tick = tick;
  f.kind = kind;
  for (auto& [id, q] : objects) f.objects.push_back(ObjectState{id, q, std::nullopt});
  f.removed_object_ids = std::move(removed);
  return f;
}

std::vector<std::string> ids(const RoomState& s) {
  std::vector<std::string> out;
  for (const auto& [id, state] : s.objects()) out.push_back(id);
  return out;
}

TEST(RoomState, StartsEmpty) {
  const RoomState s;
  EXPECT_EQ(s.size(), 0u);
  EXPECT_EQ(s.tick(), 0u);
  EXPECT_FALSE(s.has_snapshot());
  EXPECT_EQ(s.find("a"), nullptr);
}

TEST(RoomState, ASnapshotThenDeltas) {
  RoomState s;
  s.apply(frame(FrameKind::kSnapshot, 5, {{"a", yaw(0.1)}, {"b", yaw(0.2)}}));
  EXPECT_TRUE(s.has_snapshot());
  EXPECT_EQ(s.tick(), 5u);
  EXPECT_EQ(ids(s), (std::vector<std::string>{"a", "b"}));
  s.apply(frame(FrameKind::kDelta, 6, {{"a", yaw(0.3)}, {"c", yaw(0.4)}}, {"b"}));
  EXPECT_EQ(ids(s), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(s.find("a")->orientation, yaw(0.3));
  EXPECT_EQ(s.find("c")->object_id, "c");
  // A heartbeat: only the tick moves.
  s.apply(frame(FrameKind::kDelta, 9, {}));
  EXPECT_EQ(s.tick(), 9u);
  EXPECT_EQ(ids(s), (std::vector<std::string>{"a", "c"}));
}

// An id in both lists was deleted and created again: it is there, with the
// new object's orientation (removals are applied first). Objects first
// would lose it.
TEST(RoomState, AnIdInBothListsWasDeletedAndCreatedAgain) {
  RoomState s;
  s.apply(frame(FrameKind::kSnapshot, 1, {{"a", yaw(0.5)}}));
  s.apply(frame(FrameKind::kDelta, 2, {{"a", yaw(-1.0)}}, {"a"}));
  ASSERT_NE(s.find("a"), nullptr);
  EXPECT_EQ(s.find("a")->orientation, yaw(-1.0));
  EXPECT_EQ(s.size(), 1u);
}

TEST(RoomState, OnlyRemovedIsGoneEvenIfNeverSeen) {
  RoomState s;
  s.apply(frame(FrameKind::kSnapshot, 1, {{"a", yaw(0.5)}}));
  // b created and deleted between two frames; a deleted, created, deleted.
  s.apply(frame(FrameKind::kDelta, 2, {}, {"b", "a"}));
  EXPECT_EQ(s.size(), 0u);
  EXPECT_EQ(s.find("b"), nullptr);
}

TEST(RoomState, ACoalescedFrameIsAppliedRemovalsFirst) {
  RoomState s;
  s.apply(frame(FrameKind::kSnapshot, 1, {{"a", yaw(0.1)}, {"b", yaw(0.2)}, {"c", yaw(0.3)}}));
  // Missed: a deleted and re-created, b deleted, d created, c moved.
  s.apply(frame(FrameKind::kCoalesced, 40, {{"c", yaw(0.7)}, {"a", yaw(0.9)}, {"d", yaw(1.1)}},
                {"a", "b"}));
  EXPECT_EQ(s.tick(), 40u);
  EXPECT_EQ(ids(s), (std::vector<std::string>{"a", "c", "d"}));
  ASSERT_NE(s.find("a"), nullptr);
  EXPECT_EQ(s.find("a")->orientation, yaw(0.9));
  EXPECT_EQ(s.find("c")->orientation, yaw(0.7));
}

TEST(RoomState, ASnapshotReplacesEverything) {
  RoomState s;
  s.apply(frame(FrameKind::kDelta, 3, {{"stale", yaw(0.1)}}));
  EXPECT_FALSE(s.has_snapshot());
  EXPECT_EQ(s.size(), 1u);
  s.apply(frame(FrameKind::kSnapshot, 4, {{"a", yaw(0.2)}}));
  EXPECT_EQ(ids(s), (std::vector<std::string>{"a"}));
  s.apply(frame(FrameKind::kSnapshot, 8, {{"b", yaw(0.3)}}));
  EXPECT_EQ(ids(s), (std::vector<std::string>{"b"}));
  s.clear();
  EXPECT_EQ(s.size(), 0u);
  EXPECT_EQ(s.tick(), 0u);
  EXPECT_FALSE(s.has_snapshot());
}

TEST(RoomState, KeepsEulerReadings) {
  RoomState s;
  Frame f = frame(FrameKind::kSnapshot, 1, {{"a", yaw(0.5)}});
  f.objects[0].euler = EulerReading{"YXZ", {28.6, 0, 0}, false};
  s.apply(f);
  ASSERT_TRUE(s.find("a")->euler.has_value());
  EXPECT_EQ(s.find("a")->euler->sequence, "YXZ");
}

}  // namespace
}  // namespace rotsync::client
