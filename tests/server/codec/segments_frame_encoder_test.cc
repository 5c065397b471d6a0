// SegmentsFrameEncoder on a real Room: its bytes are the protobuf encoding
// of the message they describe, a turn costs its bytes once, and a busy
// room's frames are the shared golden vectors (tests/data/wire/
// segments_frames.json) that the C++, Python and Node decoders are tested
// on, with the server's exact orientation at every tick. Regenerate them
// after a deliberate format change with
//   ROTSYNC_UPDATE_GOLDEN=1 build/tests/server/codec/rotsync_codec_test
//     --gtest_filter='*Golden*'
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rotsync/math/quaternion.h"
#include "rotsync/v1/rotsync.pb.h"
#include "rotsync/wire/segments.h"
#include "server/codec/segments_frame_encoder.h"
#include "server/core/room.h"

namespace rotsync::codec {
namespace segments_test {
namespace {

constexpr core::Nanos kPeriod(16'666'667);

std::string hex(std::string_view bytes) {
  std::ostringstream out;
  for (const char c : bytes) {
    out << std::hex << std::setw(2) << std::setfill('0')
        << static_cast<unsigned>(static_cast<unsigned char>(c));
  }
  return out.str();
}

class NullSink final : public core::FrameSink {
  void begin(core::Tick, core::Nanos) override {}
  void removed(std::string_view, core::ObjectIndex) override {}
  void object(std::string_view, core::ObjectIndex, const glm::quat&) override {}
  void end() override {}
};

// A busy room: turns from rest with random targets and speeds, a turn of
// 179.99 degrees, snaps (some mid-turn), speed changes at rest, deletions,
// creations that reuse indexes, a deletion and re-creation of one id in a
// tick. No target changes mid-turn: such a turn starts from the float
// orientation a step reached, whose last bit may differ between compilers
// (FMA or not, tests/math), and the bytes here must not.
class BusyRoom {
 public:
  BusyRoom() : room("arena", 60, core::Nanos(0)) {
    for (int i = 0; i < 16; ++i) create("obj-" + std::to_string(i));
  }
  void create(const std::string& id) {
    core::ObjectSpec spec;
    spec.id = id;
    spec.orientation = random_unit();
    spec.max_speed_rad_per_s = 1.0 + static_cast<double>(rng() % 40) / 10.0;
    ASSERT_TRUE(room.create_object(spec).ok());
  }
  math::Quat random_unit() {
    // One draw per statement: the order of a call's arguments is the
    // compiler's choice.
    std::normal_distribution<double> n;
    const double x = n(rng);
    const double y = n(rng);
    const double z = n(rng);
    const double w = n(rng);
    return glm::normalize(math::quat_xyzw(x, y, z, w));
  }
  bool at_rest(const std::string& id) const {
    const auto o = room.get_object(id);
    return o.ok() && o->at_target;
  }
  void target(const std::string& id, const math::Quat& q) {
    ASSERT_TRUE(room.enqueue({id, core::AbsoluteTarget{q}}).ok());
  }
  // The commands of tick k.
  void script(int k) {
    for (const core::ObjectInfo& o : room.list_objects("", 100)) {
      const bool retarget = rng() % 8 == 0;
      if (retarget && o.at_target && o.id != "obj-3") target(o.id, random_unit());
    }
    if (k == 10) {
      ASSERT_TRUE(room.enqueue({"obj-3", core::Snap{math::identity()}}).ok());
    }
    if (k == 11) {
      // 179.99 degrees about y: near the sign flip smallest-three loses.
      const double half = 179.99 * math::kPi / 360;
      target("obj-3", math::quat_xyzw(0, std::sin(half), 0, std::cos(half)));
    }
    if (k == 30 || k == 31) {
      ASSERT_TRUE(room.enqueue({"obj-5", core::Snap{random_unit()}}).ok());
    }
    if (k == 35 && at_rest("obj-6")) {
      ASSERT_TRUE(room.enqueue({"obj-6", core::SetSpeed{0.25}}).ok());
      target("obj-6", random_unit());
    }
    if (k == 40) {
      ASSERT_TRUE(room.delete_object("obj-2").ok());
      ASSERT_TRUE(room.delete_object("obj-7").ok());
    }
    if (k == 45) {
      create("late-1");  // takes index 2
      create("obj-7");   // a new object with an old id, index 7
    }
    if (k == 50) {
      ASSERT_TRUE(room.delete_object("obj-9").ok());
      create("late-2");  // index 9 again, in the same tick
    }
  }
  core::Room room;
  std::mt19937_64 rng{42};
};

nlohmann::json state_of(const core::Room& room, const std::vector<std::string>& filter) {
  nlohmann::json state = nlohmann::json::object();
  for (const core::ObjectInfo& o : room.list_objects("", 1000)) {
    if (!filter.empty() && std::find(filter.begin(), filter.end(), o.id) == filter.end()) continue;
    // 8 decimals (an error below 1e-8 rad, far under every tolerance),
    // which keeps the file small.
    const auto r = [](double v) { return std::round(v * 1e8) / 1e8; };
    state[o.id] = {r(o.orientation.x), r(o.orientation.y), r(o.orientation.z),
                   r(o.orientation.w)};
  }
  return state;
}

struct Stream {
  std::string name;
  std::vector<std::string> ids;  // filter
  core::Tick interval;
  SegmentsFrameEncoder encoder;
  std::vector<std::pair<core::Tick, std::string>> frames;  // tick, bytes
  core::Tick last = 0;
  Stream(std::string n, std::vector<std::string> filter, int bits, core::Tick keyframe_ticks,
         core::Tick interval_ticks)
      : name(std::move(n)),
        ids(filter),
        interval(interval_ticks),
        encoder("arena", std::move(filter), bits, {}, keyframe_ticks, interval_ticks) {}
  void keep() {
    const std::string bytes(encoder.bytes());
    v1::SubscribeResponse parsed;
    ASSERT_TRUE(parsed.ParseFromString(bytes));
    // The bytes are exactly protobuf's encoding of what they mean.
    ASSERT_EQ(parsed.SerializeAsString(), bytes) << name << " tick " << encoder.tick();
    ASSERT_TRUE(parsed.frame().has_segments());
    frames.emplace_back(encoder.tick(), bytes);
    last = encoder.tick();
  }
};

constexpr core::Tick kTicks = 120;

nlohmann::json golden_now() {
  BusyRoom busy;
  std::vector<Stream> streams;
  streams.emplace_back("all_objects_default_precision_keyframes", std::vector<std::string>{}, 11,
                       48, 1);
  streams.emplace_back("four_objects_floats",
                       std::vector<std::string>{"late-2", "obj-0", "obj-2", "obj-9"},
                       wire::kFloatComponentBits, 0, 1);
  streams.emplace_back("all_objects_4_bits_every_5_ticks", std::vector<std::string>{}, 4, 60, 5);
  NullSink null;
  std::vector<std::vector<nlohmann::json>> by_stream(streams.size());
  busy.room.run_tick(1, kPeriod, 0, null);
  for (std::size_t i = 0; i < streams.size(); ++i) {
    Stream& s = streams[i];
    s.encoder.set_kind(v1::FRAME_KIND_SNAPSHOT);
    s.encoder.write_snapshot(busy.room);
    s.keep();
    s.encoder.set_kind(v1::FRAME_KIND_DELTA);
    by_stream[i].resize(kTicks + 1);
    by_stream[i][1] = state_of(busy.room, s.ids);
  }
  for (core::Tick tick = 2; tick <= kTicks; ++tick) {
    // Ticks 70 and 71 skipped (an overrun): tick 72 advances the turns
    // through them first.
    std::uint64_t missed = 0;
    if (tick == 70) {
      missed = 2;
      tick += missed;
    }
    busy.script(static_cast<int>(tick));
    busy.room.run_tick(tick, kPeriod * static_cast<std::int64_t>(tick), missed, null);
    for (std::size_t i = 0; i < streams.size(); ++i) {
      Stream& s = streams[i];
      by_stream[i][tick] = state_of(busy.room, s.ids);
      if (tick % s.interval != 0) continue;
      if (!s.encoder.write_since(busy.room, s.last, /*regular=*/true)) {
        ADD_FAILURE() << "the removal log forgot";
      }
      s.keep();
    }
  }
  nlohmann::json out;
  out["about"] =
      "SEGMENTS frames of a busy room, from rotsync's encoder (tests/server/codec/"
      "segments_frame_encoder_test.cc): each frame's hex is a serialized "
      "rotsync.v1.SubscribeResponse; each evaluation is the server's exact orientation (x, y, "
      "z, w) of every object the stream holds at that tick, after applying that frame (the "
      "ticks from the frame's up to the next frame's; with a frame interval, the frame's tick "
      "only: a motion that changes between two frames is in the second). Ticks 70 and 71 were skipped (an "
      "overrun): they have no state, and tick 72's turns advanced through them.";
  out["streams"] = nlohmann::json::array();
  for (std::size_t i = 0; i < streams.size(); ++i) {
    const Stream& s = streams[i];
    nlohmann::json frames = nlohmann::json::array();
    for (std::size_t f = 0; f < s.frames.size(); ++f) {
      const core::Tick from = s.frames[f].first;
      // Up to the next frame; with an interval, only the frame's tick: a
      // motion that changes between two frames is in the second, and the
      // ticks before it could not know.
      const core::Tick to =
          f + 1 < s.frames.size() && s.interval == 1 ? s.frames[f + 1].first : from + 1;
      nlohmann::json evaluations = nlohmann::json::array();
      for (core::Tick t = from; t < to; ++t) {
        if (t == 70 || t == 71) continue;  // never run
        evaluations.push_back({{"tick", t}, {"state", by_stream[i][t]}});
      }
      frames.push_back({{"hex", hex(s.frames[f].second)}, {"evaluations", evaluations}});
    }
    out["streams"].push_back({{"name", s.name}, {"frames", frames}});
  }
  return out;
}

TEST(SegmentsFrameEncoder, GoldenVectorsAreWhatTheEncoderWrites) {
  const std::string path = ROTSYNC_GOLDEN_DIR "/segments_frames.json";
  const nlohmann::json now = golden_now();
  if (std::getenv("ROTSYNC_UPDATE_GOLDEN") != nullptr) {
    std::ofstream(path) << now.dump(1) << "\n";
    GTEST_SKIP() << "rewrote " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << path << " missing";
  const nlohmann::json kept = nlohmann::json::parse(in);
  ASSERT_EQ(kept["streams"].size(), now["streams"].size());
  for (std::size_t s = 0; s < now["streams"].size(); ++s) {
    const auto& a = kept["streams"][s]["frames"];
    const auto& b = now["streams"][s]["frames"];
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t f = 0; f < a.size(); ++f) {
      EXPECT_EQ(a[f]["hex"], b[f]["hex"]) << "stream " << s << " frame " << f;
    }
  }
}

// 1,000 objects at rest, all retargeted in one tick: one turn each (11-bit
// start and target, 8.75 bytes; the record's 6 or 7), then nothing
// while they turn, nothing when they arrive.
TEST(SegmentsFrameEncoder, ATurnIsSentOnceAndArrivalCostsNothing) {
  core::Room room("r", 60, core::Nanos(0));
  for (int i = 0; i < 1000; ++i) {
    core::ObjectSpec spec;
    spec.id = "object-" + std::to_string(i);
    spec.max_speed_rad_per_s = 3;
    ASSERT_TRUE(room.create_object(spec).ok());
  }
  NullSink null;
  SegmentsFrameEncoder e("r", {}, 11, {}, /*keyframe_ticks=*/0, 1);
  room.run_tick(1, kPeriod, 0, null);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(room.enqueue({"object-" + std::to_string(i),
                              core::AbsoluteTarget{*math::from_axis_angle(
                                  math::Vec3(0, 1, 0), 0.5 + 0.001 * i)}})
                    .ok());
  }
  room.run_tick(2, kPeriod * 2, 0, null);
  ASSERT_TRUE(e.write_since(room, 1, true));
  ASSERT_EQ(e.object_count(), 1000u);
  EXPECT_LE(e.bytes().size(), 1000u * 15 + 60);
  EXPECT_GE(e.bytes().size(), 1000u * 14);
  for (core::Tick t = 3; t <= 40; ++t) {
    room.run_tick(t, kPeriod * static_cast<std::int64_t>(t), 0, null);
    ASSERT_TRUE(e.write_since(room, t - 1, true));
    EXPECT_EQ(e.object_count(), 0u) << "tick " << t;
  }
  EXPECT_EQ(room.moving_count(), 0u);
}

// Keyframes: every object of a quiet room is sent again within the period.
TEST(SegmentsFrameEncoder, KeyframesVisitEveryObjectWithinThePeriod) {
  core::Room room("r", 60, core::Nanos(0));
  for (int i = 0; i < 100; ++i) {
    core::ObjectSpec spec;
    spec.id = "object-" + std::to_string(i);
    ASSERT_TRUE(room.create_object(spec).ok());
  }
  NullSink null;
  SegmentsFrameEncoder e("r", {}, 11, {}, /*keyframe_ticks=*/64, 1);
  room.run_tick(1, kPeriod, 0, null);
  std::size_t sent = 0, frames_with_keyframes = 0;
  for (core::Tick t = 2; t <= 65; ++t) {
    room.run_tick(t, kPeriod * static_cast<std::int64_t>(t), 0, null);
    ASSERT_TRUE(e.write_since(room, t - 1, true));
    sent += e.object_count();
    if (e.object_count() > 0) ++frames_with_keyframes;
  }
  EXPECT_GE(sent, 100u);
  EXPECT_LE(sent, 100u + 100u / 16 + 16);
  // In batches every 64 / 16 = 4 ticks, not in every frame.
  EXPECT_EQ(frames_with_keyframes, 16u);
}

}  // namespace
}  // namespace segments_test
}  // namespace rotsync::codec
