#include "server/codec/frame_encoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rotsync/math/euler.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/math/validate.h"
#include "server/codec/geometry_codec.h"
#include "test_util.h"

namespace rotsync::codec {
namespace {

using testing::quat_near;

const float kHf = static_cast<float>(std::sqrt(0.5));

// GLM's constructor takes w first.
glm::quat about_y_90() { return glm::quat(kHf, 0, kHf, 0); }
glm::quat about_x_90() { return glm::quat(kHf, kHf, 0, 0); }

v1::SubscribeResponse decode(const FrameEncoder& e) {
  v1::SubscribeResponse r;
  EXPECT_TRUE(r.ParseFromString(std::string(e.bytes())));
  return r;
}

std::vector<std::string> ids_of(const v1::Frame& f) {
  std::vector<std::string> out;
  for (const auto& o : f.objects()) out.push_back(o.object_id());
  return out;
}

std::vector<std::string> removed_of(const v1::Frame& f) {
  return {f.removed_object_ids().begin(), f.removed_object_ids().end()};
}

TEST(FrameEncoder, EncodesAFrame) {
  FrameEncoder e("lobby", {}, std::nullopt, WallClock{1'700'000'000'000'000'000});
  e.begin(5, core::Nanos(2'500'000'001));
  e.object("a", 0, about_y_90());
  e.object("b", 0, glm::quat(1, 0, 0, 0));
  e.removed("gone", 0);
  e.end();
  EXPECT_EQ(e.tick(), 5u);
  EXPECT_EQ(e.object_count(), 2u);
  EXPECT_EQ(e.removed_count(), 1u);

  const v1::SubscribeResponse r = decode(e);
  const v1::Frame& f = r.frame();
  EXPECT_EQ(f.room_id(), "lobby");
  EXPECT_EQ(f.tick(), 5u);
  EXPECT_EQ(f.server_time().seconds(), 1'700'000'002);
  EXPECT_EQ(f.server_time().nanos(), 500'000'001);
  EXPECT_EQ(f.kind(), v1::FRAME_KIND_DELTA);  // the default
  EXPECT_EQ(ids_of(f), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(removed_of(f), (std::vector<std::string>{"gone"}));
  // Float for float, in x, y, z, w.
  const v1::Quaternion& q = f.objects(0).orientation();
  EXPECT_EQ(q.x(), 0.0f);
  EXPECT_EQ(q.y(), kHf);
  EXPECT_EQ(q.z(), 0.0f);
  EXPECT_EQ(q.w(), kHf);
  EXPECT_EQ(f.objects(1).orientation().w(), 1.0f);
  EXPECT_FALSE(f.objects(0).has_euler());
}

TEST(FrameEncoder, BytesAreAlsoASyncResponse) {
  FrameEncoder e("r", {}, math::EulerSequence::parse("YXZ").value(), WallClock{});
  e.set_kind(v1::FRAME_KIND_SNAPSHOT);
  e.begin(9, core::Nanos(123));
  e.object("a", 0, about_x_90());
  e.object("\xC3\xA9t\xC3\xA9", 0, about_y_90());
  e.removed("x", 0);
  e.end();

  const v1::SubscribeResponse sub = decode(e);
  v1::SyncResponse sync;
  ASSERT_TRUE(sync.ParseFromString(std::string(e.bytes())));
  ASSERT_TRUE(sync.has_frame());
  EXPECT_EQ(sync.frame().SerializeAsString(), sub.frame().SerializeAsString());
  EXPECT_EQ(sync.SerializeAsString(), e.bytes());
  EXPECT_EQ(sync.frame().objects_size(), 2);
  EXPECT_EQ(sync.frame().kind(), v1::FRAME_KIND_SNAPSHOT);
  EXPECT_TRUE(sync.frame().objects(1).has_euler());
}

// The head is written last, into room reserved before the objects: the
// largest head there is (a long room id, the largest tick, a time before
// 1970 whose seconds take ten bytes, nanos of five, a non-default kind)
// must fit and match protobuf's bytes, and so must the smallest (empty
// room id, tick 0, the epoch, no objects).
TEST(FrameEncoder, TheLargestAndSmallestHeadsAreExact) {
  struct Case {
    std::string room;
    core::Tick tick;
    std::int64_t unix_nanos;
    v1::FrameKind kind;
  };
  const std::vector<Case> cases = {
      {std::string(300, 'r'), std::numeric_limits<core::Tick>::max(),
       -1'000'000'000'000'000'001, v1::FRAME_KIND_COALESCED},
      {"", 0, 0, v1::FRAME_KIND_DELTA},
      {std::string(127, 'q'), 1, 999'999'999, v1::FRAME_KIND_SNAPSHOT},
  };
  for (const Case& c : cases) {
    for (const int objects : {0, 1, 3000}) {
      FrameEncoder e(c.room, {}, std::nullopt, WallClock{c.unix_nanos});
      e.set_kind(c.kind);
      e.begin(c.tick, core::Nanos(0));
      v1::SubscribeResponse want;
      v1::Frame* f = want.mutable_frame();
      f->set_room_id(c.room);
      f->set_tick(c.tick);
      const TimestampParts t = timestamp_parts(c.unix_nanos);
      f->mutable_server_time()->set_seconds(t.seconds);
      f->mutable_server_time()->set_nanos(t.nanos);
      f->set_kind(c.kind);
      for (int i = 0; i < objects; ++i) {
        const std::string id = "o" + std::to_string(i);
        e.object(id, 0, about_y_90());
        v1::ObjectState* s = f->add_objects();
        s->set_object_id(id);
        to_proto(about_y_90(), s->mutable_orientation());
      }
      e.removed("gone", 0);
      f->add_removed_object_ids("gone");
      e.end();
      std::string expected;
      ASSERT_TRUE(want.SerializeToString(&expected));
      ASSERT_EQ(e.bytes(), expected) << c.room.size() << " " << objects;
    }
  }
}

TEST(FrameEncoder, KindIsStickyUntilSetAgain) {
  FrameEncoder e("r", {}, std::nullopt, WallClock{});
  const auto frame_kind = [&](core::Tick t) {
    e.begin(t, core::Nanos(0));
    e.end();
    return decode(e).frame().kind();
  };
  EXPECT_EQ(frame_kind(1), v1::FRAME_KIND_DELTA);
  e.set_kind(v1::FRAME_KIND_SNAPSHOT);
  EXPECT_EQ(frame_kind(2), v1::FRAME_KIND_SNAPSHOT);
  EXPECT_EQ(frame_kind(3), v1::FRAME_KIND_SNAPSHOT);
  e.set_kind(v1::FRAME_KIND_COALESCED);
  EXPECT_EQ(frame_kind(4), v1::FRAME_KIND_COALESCED);
  e.set_kind(v1::FRAME_KIND_DELTA);
  EXPECT_EQ(frame_kind(5), v1::FRAME_KIND_DELTA);
}

TEST(FrameEncoder, ReuseLeavesNothingOfThePreviousFrame) {
  FrameEncoder reused("r", {}, math::EulerSequence::parse("xyz").value(),
                      WallClock{10});
  reused.begin(1, core::Nanos(1));
  for (int i = 0; i < 50; ++i) reused.object("object-" + std::to_string(i), 0, about_y_90());
  for (int i = 0; i < 20; ++i) reused.removed("removed-" + std::to_string(i), 0);
  reused.end();

  const auto second = [](FrameEncoder& e) {
    e.begin(2, core::Nanos(2));
    e.object("z", 0, about_x_90());
    e.end();
  };
  second(reused);
  FrameEncoder fresh("r", {}, math::EulerSequence::parse("xyz").value(), WallClock{10});
  second(fresh);
  EXPECT_EQ(reused.bytes(), fresh.bytes());
  EXPECT_EQ(reused.object_count(), 1u);
  EXPECT_EQ(reused.removed_count(), 0u);

  // An empty frame is still a frame: room, tick, time and kind.
  reused.begin(3, core::Nanos(3));
  reused.end();
  const v1::Frame f = decode(reused).frame();
  EXPECT_EQ(f.room_id(), "r");
  EXPECT_EQ(f.tick(), 3u);
  EXPECT_EQ(f.server_time().nanos(), 13);
  EXPECT_EQ(f.objects_size(), 0);
  EXPECT_EQ(f.removed_object_ids_size(), 0);
}

TEST(FrameEncoder, FilterKeepsOnlyTheNamedObjects) {
  FrameEncoder e("r", {"b", "d", "\xC3\xA9"}, std::nullopt, WallClock{});
  EXPECT_TRUE(e.wants("b"));
  EXPECT_TRUE(e.wants("d"));
  EXPECT_TRUE(e.wants("\xC3\xA9"));
  EXPECT_FALSE(e.wants("a"));
  EXPECT_FALSE(e.wants("bb"));
  EXPECT_FALSE(e.wants(""));
  EXPECT_FALSE(e.wants("\xC3"));

  e.begin(1, core::Nanos(0));
  for (const char* id : {"d", "a", "b", "c", "\xC3\xA9", "bb"}) e.object(id, 0, about_y_90());
  for (const char* id : {"e", "b", "a"}) e.removed(id, 0);
  e.end();
  const v1::Frame f = decode(e).frame();
  // In the order reported, not sorted.
  EXPECT_EQ(ids_of(f), (std::vector<std::string>{"d", "b", "\xC3\xA9"}));
  EXPECT_EQ(removed_of(f), (std::vector<std::string>{"b"}));
  EXPECT_EQ(e.object_count(), 3u);
  EXPECT_EQ(e.removed_count(), 1u);
}

TEST(FrameEncoder, NoFilterWantsEverything) {
  FrameEncoder e("r", {}, std::nullopt, WallClock{});
  EXPECT_TRUE(e.wants("anything"));
  EXPECT_TRUE(e.wants(""));
}

TEST(FrameEncoder, EulerAnglesInDegrees) {
  const auto yxz = math::EulerSequence::parse("YXZ").value();
  FrameEncoder e("r", {}, yxz, WallClock{});
  const glm::quat tilted = glm::normalize(glm::quat(0.9f, 0.1f, 0.3f, -0.2f));
  e.begin(1, core::Nanos(0));
  e.object("yaw", 0, about_y_90());
  e.object("pitch", 0, about_x_90());  // YXZ's middle axis at 90: gimbal lock
  e.object("tilted", 0, tilted);
  e.end();
  const v1::Frame f = decode(e).frame();
  ASSERT_EQ(f.objects_size(), 3);

  const v1::EulerAngles& yaw = f.objects(0).euler();
  EXPECT_EQ(yaw.sequence(), "YXZ");
  EXPECT_EQ(yaw.unit(), v1::ANGLE_UNIT_DEGREES);
  EXPECT_NEAR(yaw.first(), 90, 1e-5);
  EXPECT_NEAR(yaw.second(), 0, 1e-5);
  EXPECT_NEAR(yaw.third(), 0, 1e-5);
  EXPECT_FALSE(yaw.gimbal_lock());

  const v1::EulerAngles& pitch = f.objects(1).euler();
  EXPECT_NEAR(pitch.second(), 90, 1e-4);
  EXPECT_TRUE(pitch.gimbal_lock());
  EXPECT_EQ(pitch.third(), 0);

  // The same numbers as the math library gives for the float orientation,
  // and they turn back into it.
  const math::EulerAngles want =
      math::to_euler(math::Quat(tilted), yxz, math::AngleUnit::kDegrees);
  const v1::EulerAngles& got = f.objects(2).euler();
  EXPECT_EQ(got.first(), want.angles[0]);
  EXPECT_EQ(got.second(), want.angles[1]);
  EXPECT_EQ(got.third(), want.angles[2]);
  EXPECT_FALSE(got.gimbal_lock());
  const auto back = math::from_euler(
      yxz, math::Vec3(got.first(), got.second(), got.third()), math::AngleUnit::kDegrees);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(quat_near(*back, math::canonical(math::Quat(tilted)), 1e-6));
}

TEST(FrameEncoder, EulerNamesTheSequenceAsAsked) {
  FrameEncoder e("r", {}, math::EulerSequence::parse("zxz").value(), WallClock{});
  e.begin(1, core::Nanos(0));
  e.object("a", 0, about_x_90());
  e.end();
  const v1::SubscribeResponse r = decode(e);
  const v1::EulerAngles& a = r.frame().objects(0).euler();
  EXPECT_EQ(a.sequence(), "zxz");
  // Extrinsic zxz of a quarter turn about X: (0, 90, 0).
  EXPECT_NEAR(a.first(), 0, 1e-5);
  EXPECT_NEAR(a.second(), 90, 1e-5);
  EXPECT_NEAR(a.third(), 0, 1e-5);
}

TEST(FrameEncoder, EncodesWhatTheRoomReports) {
  core::Room room("arena", 10, core::Nanos(1'000));
  ASSERT_TRUE(room.create_object({"a", math::identity(), 1.0, "", std::nullopt}).ok());
  ASSERT_TRUE(room.create_object({"b", math::identity(), 1.0, "", std::nullopt}).ok());
  ASSERT_TRUE(room.create_object({"c", math::identity(), 1.0, "", std::nullopt}).ok());
  ASSERT_TRUE(room.enqueue({"b", core::Snap{math::quat_xyzw(0, std::sqrt(0.5), 0,
                                                            std::sqrt(0.5))}}).ok());

  FrameEncoder all("arena", {}, std::nullopt, WallClock{5'000});
  FrameEncoder only_b("arena", {"b"}, std::nullopt, WallClock{5'000});
  room.run_tick(1, core::Nanos(100'001'000), 0, all);
  // The same tick to the second encoder: snapshot of the state after it.
  only_b.set_kind(v1::FRAME_KIND_SNAPSHOT);
  room.snapshot(only_b);

  const v1::Frame f = decode(all).frame();
  EXPECT_EQ(f.tick(), 1u);
  EXPECT_EQ(f.server_time().nanos(), 100'006'000);
  std::vector<std::string> ids = ids_of(f);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"a", "b", "c"}));  // all created

  const v1::Frame s = decode(only_b).frame();
  EXPECT_EQ(s.kind(), v1::FRAME_KIND_SNAPSHOT);
  ASSERT_EQ(ids_of(s), (std::vector<std::string>{"b"}));
  const auto info = room.get_object("b");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(s.objects(0).orientation().y(), static_cast<float>(info->orientation.y));
  EXPECT_EQ(s.objects(0).orientation().w(), static_cast<float>(info->orientation.w));
  EXPECT_NEAR(s.objects(0).orientation().y(), kHf, 1e-7);

  ASSERT_TRUE(room.delete_object("a").ok());
  ASSERT_TRUE(room.delete_object("b").ok());
  room.run_tick(2, core::Nanos(200'001'000), 0, only_b);
  const v1::Frame d = decode(only_b).frame();
  EXPECT_EQ(d.tick(), 2u);
  EXPECT_EQ(d.objects_size(), 0);
  EXPECT_EQ(removed_of(d), (std::vector<std::string>{"b"}));
}

}  // namespace
}  // namespace rotsync::codec

namespace rotsync::codec {
namespace {

// The bytes are written by hand; protobuf's own serialiser of the same
// message is the oracle, byte for byte, over random frames with every
// corner the wire format has: zero and negative-zero components, empty
// frames, removals reported before objects, long ids (two-byte lengths),
// timestamps before 1970, Euler angles with and without gimbal lock.
TEST(FrameEncoder, BytesEqualProtobufsOwnSerialisation) {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<float> u(-1, 1);
  std::uniform_int_distribution<int> small(0, 6);
  const std::vector<std::optional<math::EulerSequence>> eulers = {
      std::nullopt, *math::EulerSequence::parse("YXZ"), *math::EulerSequence::parse("zxz")};
  for (int trial = 0; trial < 2000; ++trial) {
    const auto& euler = eulers[static_cast<std::size_t>(trial) % eulers.size()];
    const WallClock clock{trial % 7 == 0 ? -5'000'000'123 : 1'765'000'000'000'000'000};
    FrameEncoder e("room-" + std::to_string(trial), {}, euler, clock);
    const v1::FrameKind kind = static_cast<v1::FrameKind>(1 + trial % 3);
    e.set_kind(kind);
    const core::Tick tick = trial % 11 == 0 ? 0 : static_cast<core::Tick>(rng() >> (trial % 60));
    const core::Nanos time(static_cast<std::int64_t>(rng() % 4'000'000'000'000ull));
    e.begin(tick, time);

    v1::SubscribeResponse want;
    v1::Frame* f = want.mutable_frame();
    f->set_room_id("room-" + std::to_string(trial));
    f->set_tick(tick);
    to_timestamp(clock.unix_nanos(time), f->mutable_server_time());
    f->set_kind(kind);
    const int removals = small(rng);
    for (int i = 0; i < removals; ++i) {
      const std::string id = "gone-" + std::to_string(i);
      e.removed(id, 0);
      f->add_removed_object_ids(id);
    }
    const int objects = small(rng) * (trial % 5);
    for (int i = 0; i < objects; ++i) {
      const std::string id = std::string(static_cast<std::size_t>(1 + rng() % 200), static_cast<char>('a' + i % 26));
      glm::quat q(u(rng), u(rng), u(rng), u(rng));
      switch (rng() % 5) {
        case 0: q = glm::quat(1, 0, 0, 0); break;        // identity: three zeros
        case 1: q = glm::quat(-0.0f, 0, -0.0f, 1); break;  // negative zeros are written
        case 2: q = about_y_90(); break;
        case 3: q = about_x_90(); break;                   // YXZ: gimbal lock (pitch 90)
        default: q = glm::normalize(q);
      }
      e.object(id, 0, q);
      v1::ObjectState* s = f->add_objects();
      s->set_object_id(id);
      to_proto(q, s->mutable_orientation());
      if (euler) {
        const math::EulerAngles a = math::to_euler(math::Quat(q), *euler, math::AngleUnit::kDegrees);
        v1::EulerAngles* out = s->mutable_euler();
        out->set_sequence(a.sequence.name());
        out->set_first(a.angles[0]);
        out->set_second(a.angles[1]);
        out->set_third(a.angles[2]);
        out->set_unit(v1::ANGLE_UNIT_DEGREES);
        out->set_gimbal_lock(a.gimbal_lock);
      }
    }
    e.end();
    std::string expected;
    ASSERT_TRUE(want.SerializeToString(&expected));
    ASSERT_EQ(e.bytes(), expected) << "trial " << trial;
  }
}

}  // namespace
}  // namespace rotsync::codec
