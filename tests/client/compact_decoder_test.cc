// The C++ client's COMPACT decoder on the shared golden vectors
// (tests/data/wire/compact_frames.json, written by the server's encoder):
// after every frame, RoomState holds exactly the server's objects, each
// within the frame's max_error_deg. Then malformed frames: refused with
// DATA_LOSS, and the table is left as it was.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "compact_decoder.h"
#include "convert.h"
#include "rotsync/client/room_state.h"
#include "rotsync/math/quaternion.h"
#include "rotsync/wire/compact.h"

namespace rotsync::client::internal {
namespace {

std::string unhex(const std::string& hex) {
  std::string out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

nlohmann::json golden() {
  std::ifstream in(ROTSYNC_GOLDEN_DIR "/compact_frames.json");
  EXPECT_TRUE(in.good()) << "golden file missing";
  return nlohmann::json::parse(in);
}

TEST(CompactDecoder, GoldenStreamsDecodeToTheServersStateWithinTheBound) {
  const nlohmann::json g = golden();
  ASSERT_GE(g["streams"].size(), 3u);
  for (const auto& stream : g["streams"]) {
    CompactDecoder decoder;
    RoomState state;
    std::size_t frames = 0;
    for (const auto& f : stream["frames"]) {
      v1::SubscribeResponse response;
      ASSERT_TRUE(response.ParseFromString(unhex(f["hex"].get<std::string>())));
      Frame frame = from_proto(response.frame());
      ASSERT_TRUE(decoder.apply(response.frame(), frame).ok());
      EXPECT_GT(frame.max_error_deg, 0);
      state.apply(frame);
      const auto& expected = f["state"];
      ASSERT_EQ(state.size(), expected.size()) << stream["name"] << " frame " << frames;
      for (const auto& [id, q] : expected.items()) {
        const ObjectState* got = state.find(id);
        ASSERT_NE(got, nullptr) << id;
        const math::Quat want = math::quat_xyzw(q[0], q[1], q[2], q[3]);
        EXPECT_LE(math::angle_between(got->orientation, want) * 180 / math::kPi,
                  frame.max_error_deg + 1e-9)
            << stream["name"] << " frame " << frames << " " << id;
      }
      ++frames;
    }
    EXPECT_GT(frames, 10u);
  }
}

v1::Frame compact_frame(v1::FrameKind kind) {
  v1::Frame f;
  f.set_kind(kind);
  f.mutable_compact()->set_component_bits(10);
  f.mutable_compact()->set_max_error_deg(wire::max_error_deg(10));
  return f;
}

void add_object(v1::Frame& f, std::uint32_t index, const char* id) {
  auto* e = f.mutable_compact()->add_index_entries();
  e->set_index(index);
  e->set_object_id(id);
}

std::string orientations(int n) {
  std::string bytes;
  wire::BitWriter w(bytes);
  for (int i = 0; i < n; ++i) wire::put_orientation(w, glm::quat(1, 0, 0, 0), 10);
  w.finish();
  return bytes;
}

std::string list(std::initializer_list<std::uint32_t> indexes) {
  std::string bytes;
  wire::IndexListWriter w(bytes);
  for (const std::uint32_t i : indexes) w.add(i);
  w.finish();
  return bytes;
}

TEST(CompactDecoder, RefusesWhatItCannotDecodeAndKeepsItsTable) {
  CompactDecoder d;
  v1::Frame snapshot = compact_frame(v1::FRAME_KIND_SNAPSHOT);
  add_object(snapshot, 0, "a");
  add_object(snapshot, 1, "b");
  snapshot.mutable_compact()->set_changed(list({0, 1}));
  snapshot.mutable_compact()->set_orientations(orientations(2));
  Frame out;
  ASSERT_TRUE(d.apply(snapshot, out).ok());
  ASSERT_EQ(out.objects.size(), 2u);

  const auto refused = [&](v1::Frame f, const char* why) {
    Frame o;
    const absl::Status s = d.apply(f, o);
    EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss) << why;
    EXPECT_NE(s.message().find(why), std::string::npos) << s.message();
  };
  v1::Frame unknown = compact_frame(v1::FRAME_KIND_DELTA);
  add_object(unknown, 5, "e");  // would be entered, then the frame fails
  unknown.mutable_compact()->set_changed(list({5, 7}));
  unknown.mutable_compact()->set_orientations(orientations(2));
  refused(unknown, "changed index 7 is not in the index table");
  v1::Frame short_bytes = compact_frame(v1::FRAME_KIND_DELTA);
  short_bytes.mutable_compact()->set_changed(list({0, 1}));
  short_bytes.mutable_compact()->set_orientations(orientations(1));
  refused(short_bytes, "too few for 2 objects");
  v1::Frame bits = compact_frame(v1::FRAME_KIND_DELTA);
  bits.mutable_compact()->set_component_bits(17);
  refused(bits, "component_bits 17");
  v1::Frame truncated = compact_frame(v1::FRAME_KIND_DELTA);
  truncated.mutable_compact()->set_removed(std::string("\x01", 1));
  refused(truncated, "removed: truncated");
  v1::Frame huge = compact_frame(v1::FRAME_KIND_DELTA);
  add_object(huge, CompactDecoder::kMaxIndex, "far");
  refused(huge, "too large");

  // The failed frames changed nothing: "e" was not kept, a and b are.
  v1::Frame delta = compact_frame(v1::FRAME_KIND_DELTA);
  delta.mutable_compact()->set_removed(list({1}));
  delta.mutable_compact()->set_changed(list({0}));
  delta.mutable_compact()->set_orientations(orientations(1));
  ASSERT_TRUE(d.apply(delta, out).ok());
  ASSERT_EQ(out.removed_object_ids, std::vector<std::string>{"b"});
  ASSERT_EQ(out.objects.size(), 1u);
  EXPECT_EQ(out.objects[0].object_id, "a");
  v1::Frame stale = compact_frame(v1::FRAME_KIND_DELTA);
  stale.mutable_compact()->set_changed(list({5}));
  stale.mutable_compact()->set_orientations(orientations(1));
  refused(stale, "changed index 5");
}

}  // namespace
}  // namespace rotsync::client::internal
