// The C++ client's SEGMENTS decoder on the shared golden vectors
// (tests/data/wire/segments_frames.json, written by the server's encoder):
// the motions a stream holds, evaluated at every tick the file gives, are
// within the frame's max_error_deg of the server's orientations (1e-5 rad
// for float streams), and the ids are exactly the server's. Then malformed
// frames: refused with DATA_LOSS, the table left as it was.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "convert.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/wire/compact.h"
#include "rotsync/wire/segments.h"
#include "segments_decoder.h"

namespace rotsync::client::internal {
namespace segments_test {
namespace {

std::string unhex(const std::string& hex) {
  std::string out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

nlohmann::json golden() {
  std::ifstream in(ROTSYNC_GOLDEN_DIR "/segments_frames.json");
  EXPECT_TRUE(in.good()) << "golden file missing";
  return nlohmann::json::parse(in);
}

// The motions a stream holds, by id (what RoomState-like users keep).
void hold(const Frame& f, std::map<std::string, ObjectMotion>& held) {
  if (f.kind == FrameKind::kSnapshot) held.clear();
  for (const std::string& id : f.removed_object_ids) held.erase(id);
  for (const ObjectMotion& m : f.motions) held[m.object_id] = m;
}

TEST(SegmentsDecoder, GoldenStreamsEvaluateToTheServersOrientationsAtEveryTick) {
  const nlohmann::json g = golden();
  ASSERT_GE(g["streams"].size(), 3u);
  std::size_t checked = 0;
  for (const auto& stream : g["streams"]) {
    const std::string name = stream["name"];
    SegmentsDecoder decoder;
    std::map<std::string, ObjectMotion> held;
    for (const auto& entry : stream["frames"]) {
      v1::SubscribeResponse response;
      ASSERT_TRUE(response.ParseFromString(unhex(entry["hex"])));
      Frame frame = from_proto(response.frame());
      ASSERT_TRUE(decoder.apply(response.frame(), frame).ok()) << name;
      hold(frame, held);
      const double tolerance_rad =
          frame.component_bits == wire::kFloatComponentBits
              ? wire::kFloatSegmentsErrorRad
              : frame.max_error_deg * math::kPi / 180 + 1e-9;
      for (const auto& evaluation : entry["evaluations"]) {
        const std::uint64_t tick = evaluation["tick"];
        const auto& state = evaluation["state"];
        ASSERT_EQ(held.size(), state.size()) << name << " tick " << tick;
        for (const auto& [id, q] : state.items()) {
          ASSERT_TRUE(held.count(id)) << name << " tick " << tick << ": " << id;
          const math::Quat want = math::quat_xyzw(q[0], q[1], q[2], q[3]);
          const math::Quat got = held[id].orientation_at(static_cast<double>(tick));
          EXPECT_LE(math::angle_between(want, got), tolerance_rad)
              << name << " tick " << tick << " " << id;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 2000u);
}

v1::Frame segments_frame(v1::FrameKind kind, std::uint64_t tick) {
  v1::Frame f;
  f.set_room_id("r");
  f.set_tick(tick);
  f.set_kind(kind);
  f.mutable_segments()->set_component_bits(11);
  return f;
}

// One object "a" at index 0, turning from identity.
v1::Frame with_turn(std::uint64_t tick, const wire::TurnRecord& record) {
  v1::Frame f = segments_frame(v1::FRAME_KIND_SNAPSHOT, tick);
  auto* e = f.mutable_segments()->add_index_entries();
  e->set_object_id("a");
  std::string list;
  wire::IndexListWriter w(list);
  w.add(0);
  w.finish();
  std::string turns, orientations;
  wire::put_turn_record(turns, record);
  wire::BitWriter bits(orientations);
  wire::put_segment_orientation(bits, glm::quat(1, 0, 0, 0), 11);
  wire::put_segment_orientation(bits, glm::quat(0, 0, 1, 0), 11);
  bits.finish();
  f.mutable_segments()->set_turning(list);
  f.mutable_segments()->set_turns(turns);
  f.mutable_segments()->set_turn_orientations(orientations);
  return f;
}

TEST(SegmentsDecoder, ATurnLandsExactlyOnItsTargetAtItsArrivalStep) {
  SegmentsDecoder decoder;
  const v1::Frame f = with_turn(10, {1, 90, false, 1.0f / 90});
  Frame out = from_proto(f);
  ASSERT_TRUE(decoder.apply(f, out).ok());
  ASSERT_EQ(out.motions.size(), 1u);
  const ObjectMotion& m = out.motions[0];
  EXPECT_TRUE(m.turning);
  EXPECT_EQ(m.origin, 9);
  EXPECT_EQ(m.orientation_at(9 + 90), m.target);
  EXPECT_EQ(m.orientation_at(1e6), m.target);
  EXPECT_EQ(m.orientation_at(5), m.start);
  // Halfway: 90 degrees of the 180 about y.
  EXPECT_NEAR(math::angle_between(m.orientation_at(9 + 45), m.start), math::kPi / 2, 0.01);
  ASSERT_EQ(out.objects.size(), 1u);
  EXPECT_EQ(out.objects[0].orientation, m.orientation_at(10));
}

// A room's first tick is 0: a turn started there has its origin at -1.
TEST(SegmentsDecoder, ATurnOfTickZeroHasItsOriginBeforeIt) {
  SegmentsDecoder decoder;
  v1::Frame f = with_turn(0, {1, 90, false, 1.0f / 90});
  Frame out = from_proto(f);
  ASSERT_TRUE(decoder.apply(f, out).ok());
  const ObjectMotion& m = out.motions.at(0);
  EXPECT_EQ(m.origin, -1);
  EXPECT_NEAR(math::angle_between(m.orientation_at(0), m.start), math::kPi / 90, 1e-4);
  EXPECT_EQ(m.orientation_at(89), m.target);
}

TEST(SegmentsDecoder, RefusesMalformedFramesAndKeepsItsTable) {
  SegmentsDecoder decoder;
  {
    const v1::Frame f = with_turn(10, {1, 90, false, 0.5f});
    Frame out = from_proto(f);
    ASSERT_TRUE(decoder.apply(f, out).ok());
  }
  const std::vector<std::string> table = decoder.table();
  const auto refused = [&](v1::Frame f, const std::string& why) {
    Frame out = from_proto(f);
    const absl::Status s = decoder.apply(f, out);
    EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss) << why;
    EXPECT_NE(s.message().find(why), std::string::npos) << s.message();
    EXPECT_EQ(decoder.table(), table) << why;
  };
  v1::Frame bits = with_turn(11, {1, 90, false, 0.5f});
  bits.mutable_segments()->set_component_bits(20);
  refused(bits, "component_bits 20");
  v1::Frame short_turns = with_turn(11, {1, 90, false, 0.5f});
  short_turns.mutable_segments()->mutable_turns()->pop_back();
  refused(short_turns, "turns: truncated fraction");
  v1::Frame extra = with_turn(11, {1, 90, false, 0.5f});
  extra.mutable_segments()->mutable_turns()->push_back('\0');
  refused(extra, "left over");
  v1::Frame few = with_turn(11, {1, 90, false, 0.5f});
  few.mutable_segments()->mutable_turn_orientations()->resize(5);
  refused(few, "turn_orientations");
  v1::Frame past = with_turn(11, {13, 90, false, 0.5f});  // 12 is a turn of tick 11
  refused(past, "past tick");
  v1::Frame unknown = with_turn(11, {1, 90, false, 0.5f});
  unknown.set_kind(v1::FRAME_KIND_DELTA);
  unknown.mutable_segments()->clear_index_entries();
  std::string list;
  wire::IndexListWriter w(list);
  w.add(5);
  w.finish();
  unknown.mutable_segments()->set_turning(list);
  refused(unknown, "turning index 5 is not in the index table");
  v1::Frame hostile = with_turn(11, {1, 90, false, 0.5f});
  hostile.mutable_segments()->set_rested(std::string("\x00\xff\xff\xff\x07", 5));
  refused(hostile, "rested");
  // Floats that are no rotation (no encoder writes them).
  v1::Frame zero = with_turn(11, {1, 90, false, 0.5f});
  zero.mutable_segments()->set_component_bits(32);
  zero.mutable_segments()->set_turn_orientations(std::string(32, '\0'));
  refused(zero, "not a rotation");
}

}  // namespace
}  // namespace segments_test
}  // namespace rotsync::client::internal
