// CompactFrameEncoder on a real Room: its bytes are the protobuf encoding of
// the message they describe (re-serialised identically), and a busy room's
// frames are the shared golden vectors (tests/data/wire/compact_frames.json)
// that the C++, Python and Node decoders are tested on. Regenerate them
// after a deliberate format change with
//   ROTSYNC_UPDATE_GOLDEN=1 build/tests/server/codec/rotsync_codec_test
//     --gtest_filter='*Golden*'
#include <gtest/gtest.h>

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
#include "server/codec/compact_frame_encoder.h"
#include "server/core/room.h"

namespace rotsync::codec {
namespace {

std::string hex(std::string_view bytes) {
  std::ostringstream out;
  for (const char c : bytes) {
    out << std::hex << std::setw(2) << std::setfill('0')
        << static_cast<unsigned>(static_cast<unsigned char>(c));
  }
  return out.str();
}

struct Stream {
  std::string name;
  std::vector<std::string> ids;  // filter
  int bits;
  CompactFrameEncoder encoder;
  nlohmann::json frames = nlohmann::json::array();
  Stream(std::string n, std::vector<std::string> filter, int b)
      : name(std::move(n)), ids(filter), bits(b), encoder("arena", std::move(filter), b, {}) {}
};

// A busy room: objects snapped to new orientations, deletions, creations
// that reuse indexes, one deletion and re-creation of the same id. Snaps,
// not turns: a turn's float steps may differ in the last bit between
// compilers (FMA or not, tests/math), and the bytes here must not.
class BusyRoom {
 public:
  BusyRoom() : room("arena", 60, core::Nanos(0)) {
    for (int i = 0; i < 24; ++i) create("obj-" + std::to_string(i));
  }
  void create(const std::string& id) {
    core::ObjectSpec spec;
    spec.id = id;
    spec.orientation = random_unit();
    spec.max_speed_rad_per_s = 0.5 + static_cast<double>(rng() % 40) / 10.0;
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
  // The commands of tick k.
  void script(int k) {
    for (int i = k % 3; i < 24; i += 3) {
      const std::string id = "obj-" + std::to_string(i);
      if (room.has_object(id)) {
        ASSERT_TRUE(room.enqueue({id, core::Snap{random_unit()}}).ok());
      }
    }
    if (k == 5) {
      ASSERT_TRUE(room.enqueue({"obj-4", core::Snap{random_unit()}}).ok());
    }
    if (k == 9) {
      ASSERT_TRUE(room.delete_object("obj-2").ok());
      ASSERT_TRUE(room.delete_object("obj-7").ok());
    }
    if (k == 12) {
      create("late-1");  // takes index 2
      create("obj-7");   // a new object with an old id, index 7
    }
    if (k == 15) {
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
    state[o.id] = {o.orientation.x, o.orientation.y, o.orientation.z, o.orientation.w};
  }
  return state;
}

void keep(Stream& s, const core::Room& room) {
  const std::string bytes(s.encoder.bytes());
  v1::SubscribeResponse parsed;
  ASSERT_TRUE(parsed.ParseFromString(bytes));
  // The bytes are exactly protobuf's encoding of what they mean.
  ASSERT_EQ(parsed.SerializeAsString(), bytes) << s.name << " tick " << s.encoder.tick();
  ASSERT_TRUE(parsed.frame().has_compact());
  s.frames.push_back({{"hex", hex(bytes)}, {"state", state_of(room, s.ids)}});
}

nlohmann::json golden_now() {
  BusyRoom busy;
  std::vector<Stream> streams;
  streams.emplace_back("all_objects_default_precision", std::vector<std::string>{}, 10);
  streams.emplace_back("four_objects_16_bits",
                       std::vector<std::string>{"late-2", "obj-0", "obj-2", "obj-9"}, 16);
  streams.emplace_back("all_objects_4_bits", std::vector<std::string>{}, 4);
  core::Tick tick = 1;
  busy.room.run_tick(tick, core::Nanos(16'666'667), 0, streams[0].encoder);
  for (Stream& s : streams) {
    s.encoder.set_kind(v1::FRAME_KIND_SNAPSHOT);
    busy.room.snapshot(s.encoder);
    keep(s, busy.room);
    s.encoder.set_kind(v1::FRAME_KIND_DELTA);
  }
  // Every stream's encoder sees every tick, as RoomStreams' fan-out does.
  class Fan final : public core::FrameSink {
   public:
    explicit Fan(std::vector<Stream>& s) : streams_(s) {}
    void begin(core::Tick t, core::Nanos n) override {
      for (Stream& s : streams_) s.encoder.begin(t, n);
    }
    void removed(std::string_view id, core::ObjectIndex i) override {
      for (Stream& s : streams_) s.encoder.removed(id, i);
    }
    void indexed(core::ObjectIndex i, std::string_view id) override {
      for (Stream& s : streams_) s.encoder.indexed(i, id);
    }
    void object(std::string_view id, core::ObjectIndex i, const glm::quat& q) override {
      for (Stream& s : streams_) s.encoder.object(id, i, q);
    }
    void end() override {
      for (Stream& s : streams_) s.encoder.end();
    }

   private:
    std::vector<Stream>& streams_;
  } fan(streams);
  for (int k = 2; k <= 24; ++k) {
    busy.script(k);
    ++tick;
    busy.room.run_tick(tick, core::Nanos(static_cast<std::int64_t>(tick) * 16'666'667), 0, fan);
    for (Stream& s : streams) keep(s, busy.room);
  }
  nlohmann::json out;
  out["about"] =
      "COMPACT frames of a busy room, from rotsync's encoder (tests/server/codec/"
      "compact_frame_encoder_test.cc): each frame's hex is a serialized "
      "rotsync.v1.SubscribeResponse; state is the server's exact orientation (x, y, z, w) of "
      "every object the stream holds after applying it.";
  out["streams"] = nlohmann::json::array();
  for (Stream& s : streams) out["streams"].push_back({{"name", s.name}, {"frames", s.frames}});
  return out;
}

TEST(CompactFrameEncoder, GoldenVectorsAreWhatTheEncoderWrites) {
  const std::string path = ROTSYNC_GOLDEN_DIR "/compact_frames.json";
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

TEST(CompactFrameEncoder, AnAllTurningRoomCostsFourBytesAnObject) {
  core::Room room("r", 60, core::Nanos(0));
  for (int i = 0; i < 1000; ++i) {
    core::ObjectSpec spec;
    spec.id = "object-" + std::to_string(i);
    spec.max_speed_rad_per_s = 1;
    ASSERT_TRUE(room.create_object(spec).ok());
  }
  CompactFrameEncoder e("r", {}, 10, {});
  room.run_tick(1, core::Nanos(0), 0, e);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(room.enqueue({"object-" + std::to_string(i),
                              core::AbsoluteTarget{*math::from_axis_angle(math::Vec3(0, 1, 0), 2)}})
                    .ok());
  }
  room.run_tick(2, core::Nanos(16'666'667), 0, e);
  ASSERT_EQ(e.object_count(), 1000u);
  // 4,000 bytes of orientations, 3 of index list, a head of a few dozen.
  EXPECT_LE(e.bytes().size(), 4000u + 60u);
  EXPECT_GE(e.bytes().size(), 4000u);
}

}  // namespace
}  // namespace rotsync::codec
