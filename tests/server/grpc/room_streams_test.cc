// RoomStreams and FrameStream driven by hand: a real Room on a simulated
// clock, and fake reactors whose writes complete only when the test says
// so. This is where a lagging subscriber is proved deterministic: bounded
// queue, coalesced catch-up with the latest state, no effect on the others.
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <set>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/support/proto_buffer_reader.h>

#include "rotsync/math/quaternion.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/core/room.h"
#include "server/grpc/frame_stream.h"
#include "server/grpc/room_streams.h"
#include "server/limits/client_limits.h"
#include "rotsync/wire/compact.h"

namespace rotsync::grpc_service {
namespace {

using std::chrono::nanoseconds;

v1::Frame parse(const ::grpc::ByteBuffer& bytes) {
  ::grpc::ByteBuffer copy(bytes);
  ::grpc::ProtoBufferReader reader(&copy);
  v1::SubscribeResponse r;
  EXPECT_TRUE(r.ParseFromZeroCopyStream(&reader));
  return r.frame();
}

// A reactor whose writes complete when complete() is called.
class FakeWriter : public FrameStream::Writer {
 public:
  void start_write(const ::grpc::ByteBuffer& bytes) override {
    ASSERT_FALSE(in_flight) << "two writes in flight";
    in_flight = true;
    frames.push_back(parse(bytes));
  }
  void finish(const ::grpc::Status& status) override {
    ASSERT_FALSE(in_flight) << "Finish with a write in flight";
    finishes.push_back(status);
  }
  // Completes the write in flight (the stream may start the next at once).
  void complete(FrameStream& stream) {
    ASSERT_TRUE(in_flight);
    in_flight = false;
    stream.on_write_done(true);
  }
  void drain(FrameStream& stream) {
    while (in_flight) complete(stream);
  }

  bool in_flight = false;
  std::vector<v1::Frame> frames;
  std::vector<::grpc::Status> finishes;
};

math::Quat about_y(double degrees) {
  return *math::from_axis_angle(math::Vec3(0, 1, 0), degrees * math::kPi / 180);
}

class RoomStreamsTest : public ::testing::Test {
 protected:
  static constexpr double kHz = 60;

  RoomStreamsTest()
      : room("r", kHz, nanoseconds(0)),
        streams("r", codec::WallClock{0}, 0, &limits_clock, nullptr) {
    for (const char* id : {"a", "b", "c"}) {
      core::ObjectSpec spec;
      spec.id = id;
      spec.max_speed_rad_per_s = 1.0;  // ~0.95 degrees per tick
      EXPECT_TRUE(room.create_object(spec).ok());
    }
  }

  // Runs the next tick the way TickDriver does.
  void tick() {
    now += room.period();
    if (!started) now = nanoseconds(0);
    started = true;
    limits_clock.set(now);
    ASSERT_TRUE(room.tick_if_due(now, streams.sink()).has_value());
    streams.after_tick(room);
    streams.publish();
  }

  std::shared_ptr<FrameStream> subscribe(FakeWriter& w, std::vector<std::string> ids = {},
                                         std::size_t max_queued = 2,
                                         std::shared_ptr<limits::Client> budget = nullptr) {
    codec::SubscribeOptions o;
    o.room_id = "r";
    o.object_ids = std::move(ids);
    return subscribe_with(w, o, max_queued, std::move(budget));
  }
  std::shared_ptr<FrameStream> subscribe_with(FakeWriter& w, const codec::SubscribeOptions& o,
                                              std::size_t max_queued = 2,
                                              std::shared_ptr<limits::Client> budget = nullptr) {
    auto s = std::make_shared<FrameStream>(&w, max_queued, nullptr);
    EXPECT_TRUE(streams.add(s, o, std::move(budget)));
    return s;
  }

  void turn_all(double degrees) {
    for (const char* id : {"a", "b", "c"}) {
      ASSERT_TRUE(room.enqueue({id, core::AbsoluteTarget{about_y(degrees)}}).ok());
    }
  }

  core::Room room;
  core::SimulatedClock limits_clock;  // the update budgets' time: the ticks'
  RoomStreams streams;
  nanoseconds now{0};
  bool started = false;
};

TEST_F(RoomStreamsTest, SnapshotAtTheNextTickThenOneDeltaPerTick) {
  FakeWriter w;
  auto s = subscribe(w);
  tick();
  ASSERT_EQ(w.frames.size(), 1u);
  EXPECT_EQ(w.frames[0].kind(), v1::FRAME_KIND_SNAPSHOT);
  EXPECT_EQ(w.frames[0].objects_size(), 3);
  turn_all(90);
  for (int i = 0; i < 5; ++i) {
    w.drain(*s);
    tick();
  }
  w.drain(*s);
  ASSERT_EQ(w.frames.size(), 6u);
  for (std::size_t i = 1; i < w.frames.size(); ++i) {
    EXPECT_EQ(w.frames[i].kind(), v1::FRAME_KIND_DELTA);
    EXPECT_EQ(w.frames[i].tick(), w.frames[i - 1].tick() + 1);
    EXPECT_EQ(w.frames[i].objects_size(), 3);
  }
}

TEST_F(RoomStreamsTest, ALaggingSubscriberIsBoundedAndCatchesUpWithTheLatestState) {
  FakeWriter fast, slow;
  auto f = subscribe(fast);
  auto s = subscribe(slow, {}, 2);
  tick();  // both get their snapshot; slow never completes it for a while
  turn_all(170);
  for (int i = 0; i < 30; ++i) {
    fast.drain(*f);
    tick();
  }
  fast.drain(*f);
  // The fast one saw every tick.
  ASSERT_EQ(fast.frames.size(), 31u);
  for (std::size_t i = 1; i < fast.frames.size(); ++i) {
    ASSERT_EQ(fast.frames[i].tick(), fast.frames[i - 1].tick() + 1);
    ASSERT_EQ(fast.frames[i].kind(), v1::FRAME_KIND_DELTA);
  }
  // The slow one: its snapshot in flight, 2 queued, the rest dropped.
  EXPECT_EQ(slow.frames.size(), 1u);
  EXPECT_EQ(s->frames_dropped(), 28u);

  // It drains: the two queued frames, then nothing until the next tick...
  ASSERT_TRUE(room.delete_object("c").ok());
  slow.drain(*s);
  ASSERT_EQ(slow.frames.size(), 3u);
  EXPECT_EQ(slow.frames[2].tick(), slow.frames[0].tick() + 2);
  // ...which brings one coalesced frame: everything since its last frame.
  tick();
  ASSERT_EQ(slow.frames.size(), 4u);
  const v1::Frame c = slow.frames[3];  // a copy: frames grows below
  EXPECT_EQ(c.kind(), v1::FRAME_KIND_COALESCED);
  EXPECT_EQ(c.tick(), room.last_tick());
  ASSERT_EQ(c.removed_object_ids_size(), 1);
  EXPECT_EQ(c.removed_object_ids(0), "c");
  ASSERT_EQ(c.objects_size(), 2);
  for (const v1::ObjectState& o : c.objects()) {
    const auto info = room.get_object(o.object_id());
    ASSERT_TRUE(info.ok());
    EXPECT_FLOAT_EQ(o.orientation().y(), static_cast<float>(info->orientation.y));
    EXPECT_FLOAT_EQ(o.orientation().w(), static_cast<float>(info->orientation.w));
  }
  EXPECT_EQ(s->catch_ups(), 1u);
  // And it is contiguous again.
  slow.drain(*s);
  fast.drain(*f);
  tick();
  slow.drain(*s);
  ASSERT_EQ(slow.frames.size(), 5u);
  EXPECT_EQ(slow.frames[4].kind(), v1::FRAME_KIND_DELTA);
  EXPECT_EQ(slow.frames[4].tick(), c.tick() + 1);
}

// Two streams that lag from different ticks catch up in the same tick:
// each gets the changes since its own last frame (one shared frame would
// lose the older one's), at the tick's scheduled server time.
TEST_F(RoomStreamsTest, StreamsLaggingFromDifferentTicksEachCatchUpFromTheirOwn) {
  FakeWriter w1, w2;
  auto s1 = subscribe(w1, {}, 1);
  auto s2 = subscribe(w2, {}, 1);
  tick();            // both snapshots in flight
  w1.complete(*s1);  // s1 drained; s2 still writing its snapshot
  tick();            // s1 writes it; s2 queues it (its one slot)
  ASSERT_TRUE(room.enqueue({"a", core::Snap{about_y(40)}}).ok());
  tick();            // "a" changes: s1 queues it; s2 drops it and lags
  const core::Tick changed = room.last_tick();
  tick();            // s1 drops this one and lags too
  EXPECT_EQ(s1->frames_dropped(), 1u);
  EXPECT_EQ(s2->frames_dropped(), 2u);
  w1.drain(*s1);     // s1 has everything through `changed`
  w2.drain(*s2);     // s2 only what came before it
  ASSERT_EQ(w1.frames.back().tick(), changed);
  ASSERT_EQ(w2.frames.back().tick(), changed - 1);
  tick();            // both catch up now
  ASSERT_EQ(w1.frames.back().kind(), v1::FRAME_KIND_COALESCED);
  ASSERT_EQ(w2.frames.back().kind(), v1::FRAME_KIND_COALESCED);
  EXPECT_EQ(w1.frames.back().objects_size(), 0) << "nothing changed after " << changed;
  const v1::Frame c = w2.frames.back();
  ASSERT_EQ(c.objects_size(), 1) << "\"a\" changed after s2's last frame";
  EXPECT_EQ(c.objects(0).object_id(), "a");
  EXPECT_FLOAT_EQ(c.objects(0).orientation().y(), static_cast<float>(about_y(40).y));
  EXPECT_FLOAT_EQ(c.objects(0).orientation().w(), static_cast<float>(about_y(40).w));
  // Every frame, coalesced ones too, carries its tick's scheduled time
  // (the room started at 0; the wall clock adds nothing).
  for (const auto* w : {&w1, &w2}) {
    for (const v1::Frame& f : w->frames) {
      const std::int64_t t = f.server_time().seconds() * 1'000'000'000 + f.server_time().nanos();
      EXPECT_EQ(t, static_cast<std::int64_t>(f.tick()) * room.period().count())
          << "kind " << f.kind() << " tick " << f.tick();
    }
  }
}

TEST_F(RoomStreamsTest, SubsetSubscribersSeeOnlyTheirObjects) {
  FakeWriter w;
  auto s = subscribe(w, {"b"});
  tick();
  turn_all(45);
  w.drain(*s);
  tick();
  w.drain(*s);
  ASSERT_EQ(w.frames.size(), 2u);
  for (const v1::Frame& f : w.frames) {
    ASSERT_EQ(f.objects_size(), 1);
    EXPECT_EQ(f.objects(0).object_id(), "b");
  }
}

TEST_F(RoomStreamsTest, FinishWaitsForTheWriteInFlight) {
  FakeWriter w;
  auto s = subscribe(w);
  tick();
  ASSERT_TRUE(w.in_flight);
  s->request_finish(::grpc::Status(::grpc::StatusCode::UNAVAILABLE, "bye"));
  EXPECT_TRUE(w.finishes.empty());
  w.complete(*s);
  ASSERT_EQ(w.finishes.size(), 1u);
  EXPECT_EQ(w.finishes[0].error_code(), ::grpc::StatusCode::UNAVAILABLE);
  // Nothing is written after Finish, and a second request is ignored.
  turn_all(30);
  tick();
  s->request_finish(::grpc::Status::OK);
  EXPECT_EQ(w.frames.size(), 1u);
  EXPECT_EQ(w.finishes.size(), 1u);
}

TEST_F(RoomStreamsTest, ReadsBeingStartedHoldFinishBack) {
  FakeWriter w;
  auto s = std::make_shared<FrameStream>(&w, 2, nullptr);
  ASSERT_TRUE(s->begin_op());
  s->request_finish(::grpc::Status::OK);
  EXPECT_TRUE(w.finishes.empty());
  EXPECT_FALSE(s->begin_op());  // finishing: start nothing new
  s->end_op();
  EXPECT_EQ(w.finishes.size(), 1u);
}

TEST_F(RoomStreamsTest, ClosingTheRoomEndsEveryStreamNotFound) {
  FakeWriter a, b;
  auto sa = subscribe(a);
  auto sb = subscribe(b, {"a"});
  streams.close();
  ASSERT_EQ(a.finishes.size(), 1u);
  ASSERT_EQ(b.finishes.size(), 1u);
  EXPECT_EQ(a.finishes[0].error_code(), ::grpc::StatusCode::NOT_FOUND);
  // A subscription after the room was closed is refused.
  FakeWriter c;
  auto sc = std::make_shared<FrameStream>(&c, 2, nullptr);
  codec::SubscribeOptions o;
  o.room_id = "r";
  EXPECT_FALSE(streams.add(sc, o));
}

TEST_F(RoomStreamsTest, NoSubscribersNoEncodingAndRemovedStreamsGetNothing) {
  tick();  // nobody listens
  FakeWriter w;
  auto s = subscribe(w);
  EXPECT_EQ(streams.subscriber_count(), 1u);
  streams.remove(s.get());
  EXPECT_EQ(streams.subscriber_count(), 0u);
  tick();
  EXPECT_TRUE(w.frames.empty());
}

// Heartbeats: with an idle interval of 4 ticks, idle streams get an empty
// frame every 4 ticks, their phases spread by order of arrival, and frames
// with changes every tick, chaining onto the heartbeats.
TEST(RoomStreamsIdle, IntervalInTicksRoundsUp) {
  EXPECT_EQ(RoomStreams::idle_frame_ticks(0, 60), 0u);
  EXPECT_EQ(RoomStreams::idle_frame_ticks(1000, 60), 60u);
  EXPECT_EQ(RoomStreams::idle_frame_ticks(100, 50), 5u);
  EXPECT_EQ(RoomStreams::idle_frame_ticks(101, 50), 6u);
  EXPECT_EQ(RoomStreams::idle_frame_ticks(1, 60), 1u);
}

TEST(RoomStreamsIdle, IdleStreamsBeatEveryIntervalInStaggeredTicks) {
  core::Room room("r", 60, nanoseconds(0));
  core::ObjectSpec spec;
  spec.id = "a";
  spec.max_speed_rad_per_s = 1.0;
  ASSERT_TRUE(room.create_object(spec).ok());
  RoomStreams streams("r", codec::WallClock{0}, 4);
  FakeWriter w[4];
  std::vector<std::shared_ptr<FrameStream>> s;
  for (FakeWriter& writer : w) {
    s.push_back(std::make_shared<FrameStream>(&writer, 2, nullptr));
    codec::SubscribeOptions o;
    o.room_id = "r";
    ASSERT_TRUE(streams.add(s.back(), o));
  }
  nanoseconds now{0};
  auto tick = [&] {
    ASSERT_TRUE(room.tick_if_due(now, streams.sink()).has_value());
    streams.after_tick(room);
    streams.publish();
    for (int i = 0; i < 4; ++i) w[i].drain(*s[static_cast<std::size_t>(i)]);
    now += room.period();
  };
  for (int t = 0; t < 17; ++t) tick();  // ticks 1..17: snapshot at 1, all idle
  std::set<std::uint64_t> first_beats;
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    ASSERT_GE(w[i].frames.size(), 4u);
    EXPECT_EQ(w[i].frames[0].kind(), v1::FRAME_KIND_SNAPSHOT);
    for (std::size_t f = 1; f < w[i].frames.size(); ++f) {
      EXPECT_EQ(w[i].frames[f].objects_size(), 0);
      if (f > 1) {
        EXPECT_EQ(w[i].frames[f].tick() - w[i].frames[f - 1].tick(), 4u);
      }
    }
    first_beats.insert(w[i].frames[1].tick());
  }
  EXPECT_EQ(first_beats.size(), 4u) << "the four streams beat in four different ticks";
  // A change reaches every stream in its tick, then the streams are idle again.
  const std::size_t before = w[0].frames.size();
  ASSERT_TRUE(room.enqueue({"a", core::AbsoluteTarget{about_y(2)}}).ok());
  for (int t = 0; t < 3; ++t) tick();  // 2 degrees at ~0.95 per tick: 3 ticks
  ASSERT_GE(w[0].frames.size(), before + 3);
  for (std::size_t f = before; f < before + 3; ++f) {
    // DELTA: the frame after idle ticks chains (a lagging stream would get
    // a COALESCED catch-up instead).
    EXPECT_EQ(w[0].frames[f].kind(), v1::FRAME_KIND_DELTA);
    EXPECT_EQ(w[0].frames[f].objects_size(), 1);
    EXPECT_EQ(w[0].frames[f].tick(), w[0].frames[before].tick() + (f - before));
  }
  for (int t = 0; t < 8; ++t) tick();
  EXPECT_EQ(w[0].frames.size(), before + 3 + 2) << "idle again: a beat every 4 ticks";
}

// A principal's update budget: 90 updates a second (1.5 a tick), a burst of
// 3, against frames of 3 objects. Its stream is sent only what the budget
// pays for, as coalesced catch-ups once it lags, and still ends with the
// latest state; another principal's stream of the same room sees every tick.
TEST_F(RoomStreamsTest, AStreamOverItsUpdateBudgetGetsFewerFramesAndTheLatestState) {
  limits::LimitConfig lc;
  lc.updates_per_s = 90;
  lc.update_burst = 3;
  auto budget = std::make_shared<limits::Client>("p", lc, nanoseconds(0));
  FakeWriter limited, other;
  auto l = subscribe(limited, {}, 2, budget);
  auto o = subscribe(other);
  tick();  // both snapshots; the limited one's takes the whole burst
  turn_all(20);  // about 21 ticks of turning, then nothing changes
  constexpr int kTicks = 60;
  for (int i = 0; i < kTicks; ++i) {
    limited.drain(*l);
    other.drain(*o);
    tick();
  }
  limited.drain(*l);
  other.drain(*o);

  ASSERT_EQ(other.frames.size(), kTicks + 1u);
  std::size_t updates = 0;
  for (const v1::Frame& f : limited.frames) {
    updates += static_cast<std::size_t>(f.objects_size() + f.removed_object_ids_size());
  }
  // Never more than the burst and the refill over the run (1 s).
  EXPECT_LE(updates, 3u + 90u);
  EXPECT_GT(l->frames_held_back(), 0u);
  EXPECT_GT(l->catch_ups(), 0u);
  // Not starved either: about one frame in two while the objects turned.
  EXPECT_GE(limited.frames.size(), 8u);
  EXPECT_LT(limited.frames.size(), other.frames.size());
  // Its last word on every object is the room's state.
  std::map<std::string, v1::Quaternion> last;
  for (const v1::Frame& f : limited.frames) {
    for (const v1::ObjectState& s : f.objects()) last[s.object_id()] = s.orientation();
  }
  ASSERT_EQ(last.size(), 3u);
  for (const auto& [id, q] : last) {
    const auto info = room.get_object(id);
    ASSERT_TRUE(info.ok());
    EXPECT_FLOAT_EQ(q.y(), static_cast<float>(info->orientation.y)) << id;
    EXPECT_FLOAT_EQ(q.w(), static_cast<float>(info->orientation.w)) << id;
    EXPECT_TRUE(info->at_target) << id;
  }
}

// A new stream's snapshot is paid before it is built: with the budget spent
// it waits (nothing encoded for it) until the budget holds the room's 3
// objects: 2 ticks later at 2 a tick.
TEST_F(RoomStreamsTest, ASnapshotWaitsForItsBudget) {
  limits::LimitConfig lc;
  lc.updates_per_s = 120;
  lc.update_burst = 3;
  auto budget = std::make_shared<limits::Client>("p", lc, nanoseconds(0));
  ASSERT_TRUE(budget->take_updates(3, nanoseconds(0)));
  FakeWriter w;
  auto s = subscribe(w, {}, 2, budget);
  tick();  // at 0: nothing in the bucket
  EXPECT_TRUE(w.frames.empty());
  tick();  // 2
  EXPECT_TRUE(w.frames.empty());
  tick();  // 4
  ASSERT_EQ(w.frames.size(), 1u);
  EXPECT_EQ(w.frames[0].kind(), v1::FRAME_KIND_SNAPSHOT);
  EXPECT_EQ(w.frames[0].objects_size(), 3);
}

}  // namespace
}  // namespace rotsync::grpc_service

namespace rotsync::grpc_service {
namespace {

// The orientation each object has after applying `frames` (PROTO) in order.
std::map<std::string, math::Quat> state_of(const std::vector<v1::Frame>& frames) {
  std::map<std::string, math::Quat> state;
  for (const v1::Frame& f : frames) {
    if (f.kind() == v1::FRAME_KIND_SNAPSHOT) state.clear();
    for (const std::string& id : f.removed_object_ids()) state.erase(id);
    for (const v1::ObjectState& o : f.objects()) {
      state[o.object_id()] = math::Quat(glm::quat(o.orientation().w(), o.orientation().x(),
                                                  o.orientation().y(), o.orientation().z()));
    }
  }
  return state;
}

TEST_F(RoomStreamsTest, AFrameIntervalSendsOnlyAtItsMultiplesWithEverythingSince) {
  FakeWriter every, third;
  auto e = subscribe(every);
  codec::SubscribeOptions o;
  o.room_id = "r";
  o.frame_interval_ticks = 3;
  auto t = subscribe_with(third, o);
  tick();  // snapshots
  turn_all(30);
  for (int i = 0; i < 12; ++i) {
    every.drain(*e);
    third.drain(*t);
    if (i == 5) {
      ASSERT_TRUE(room.delete_object("b").ok());
    }
    tick();
  }
  every.drain(*e);
  third.drain(*t);
  ASSERT_GE(third.frames.size(), 4u);
  EXPECT_EQ(third.frames[0].kind(), v1::FRAME_KIND_SNAPSHOT);
  for (std::size_t i = 1; i < third.frames.size(); ++i) {
    EXPECT_EQ(third.frames[i].tick() % 3, 0u) << i;
    EXPECT_EQ(third.frames[i].kind(), v1::FRAME_KIND_DELTA);
  }
  // Fewer frames, the same state: what the every-tick stream saw by then.
  EXPECT_EQ(third.frames.size(), 5u);  // the snapshot at tick 1, ticks 3, 6, 9, 12
  const auto all = state_of(every.frames);
  const auto sparse = state_of(third.frames);
  ASSERT_EQ(all.size(), 2u);
  ASSERT_EQ(sparse.size(), 2u);
  for (const auto& [id, q] : all) EXPECT_EQ(sparse.at(id), q) << id;
}

TEST_F(RoomStreamsTest, AResumedStreamStartsWithWhatChangedSinceItsTick) {
  FakeWriter first;
  auto f = subscribe(first);
  tick();
  tick();
  first.drain(*f);
  const v1::Frame held = first.frames.back();
  ASSERT_TRUE(room.enqueue({"a", core::AbsoluteTarget{about_y(20)}}).ok());
  for (int i = 0; i < 3; ++i) tick();

  codec::SubscribeOptions o;
  o.room_id = "r";
  o.resume_from_tick = held.tick();
  o.resume_tick_unix_nanos =
      held.server_time().seconds() * 1'000'000'000 + held.server_time().nanos();
  FakeWriter resumed, stranger;
  auto r = subscribe_with(resumed, o);
  codec::SubscribeOptions wrong_time = o;
  wrong_time.resume_tick_unix_nanos += 1;  // another room's tick with that number
  auto x = subscribe_with(stranger, wrong_time);
  tick();
  ASSERT_EQ(resumed.frames.size(), 1u);
  EXPECT_EQ(resumed.frames[0].kind(), v1::FRAME_KIND_COALESCED);
  ASSERT_EQ(resumed.frames[0].objects_size(), 1);  // only "a" moved
  EXPECT_EQ(resumed.frames[0].objects(0).object_id(), "a");
  ASSERT_EQ(stranger.frames.size(), 1u);
  EXPECT_EQ(stranger.frames[0].kind(), v1::FRAME_KIND_SNAPSHOT);
  EXPECT_EQ(stranger.frames[0].objects_size(), 3);
  // Then deltas, as for any stream.
  resumed.drain(*r);
  tick();
  resumed.drain(*r);
  ASSERT_EQ(resumed.frames.size(), 2u);
  EXPECT_EQ(resumed.frames[1].kind(), v1::FRAME_KIND_DELTA);
}

TEST_F(RoomStreamsTest, CompactAndProtoStreamsOfOneRoomAgreeWithinTheBound) {
  FakeWriter proto, compact;
  auto p = subscribe(proto);
  codec::SubscribeOptions o;
  o.room_id = "r";
  o.encoding = codec::SubscribeOptions::Encoding::kCompact;
  o.component_bits = 10;
  auto c = subscribe_with(compact, o);
  tick();
  turn_all(45);
  for (int i = 0; i < 4; ++i) {
    proto.drain(*p);
    compact.drain(*c);
    tick();
  }
  proto.drain(*p);
  compact.drain(*c);
  ASSERT_EQ(compact.frames.size(), proto.frames.size());
  std::map<std::uint32_t, std::string> table;
  for (std::size_t i = 0; i < compact.frames.size(); ++i) {
    const v1::Frame& f = compact.frames[i];
    ASSERT_TRUE(f.has_compact());
    EXPECT_EQ(f.objects_size(), 0);
    EXPECT_EQ(f.compact().component_bits(), 10u);
    EXPECT_EQ(f.tick(), proto.frames[i].tick());
    // 3 objects of 32 bits each, all turning (and in the snapshot).
    EXPECT_EQ(f.compact().orientations().size(), 12u);
    for (const auto& entry : f.compact().index_entries()) table[entry.index()] = entry.object_id();
    std::vector<std::uint32_t> changed;
    ASSERT_TRUE(wire::read_index_list(f.compact().changed(), 100, changed, nullptr));
    ASSERT_EQ(changed.size(), 3u);
    std::map<std::string, math::Quat> reference;
    for (const v1::ObjectState& state : proto.frames[i].objects()) {
      const v1::Quaternion& q = state.orientation();
      reference[state.object_id()] = math::Quat(glm::quat(q.w(), q.x(), q.y(), q.z()));
    }
    wire::BitReader bits(f.compact().orientations());
    for (const std::uint32_t index : changed) {
      const auto q = wire::get_orientation(bits, 10);
      ASSERT_TRUE(q.has_value());
      const math::Quat expected = reference.at(table.at(index));
      EXPECT_LE(math::angle_between(*q, expected), wire::max_error_rad(10)) << index;
    }
  }
  EXPECT_EQ(compact.frames[0].compact().index_entries_size(), 3);
  EXPECT_EQ(compact.frames[1].compact().index_entries_size(), 0);
}

}  // namespace
}  // namespace rotsync::grpc_service
