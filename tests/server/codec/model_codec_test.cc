#include "server/codec/model_codec.h"

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <absl/strings/escaping.h>
#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::codec {
namespace {

using testing::message;
using testing::kInf;
using testing::kNaN;
using testing::quat_near;


// --- Time ------------------------------------------------------------------

TEST(Timestamp, SplitsIntoSecondsAndNanos) {
  google::protobuf::Timestamp t;
  to_timestamp(1'700'000'000'123'456'789, &t);
  EXPECT_EQ(t.seconds(), 1'700'000'000);
  EXPECT_EQ(t.nanos(), 123'456'789);
  to_timestamp(0, &t);
  EXPECT_EQ(t.seconds(), 0);
  EXPECT_EQ(t.nanos(), 0);
  // Before 1970 the nanos stay in [0, 1e9), as Timestamp requires.
  to_timestamp(-1, &t);
  EXPECT_EQ(t.seconds(), -1);
  EXPECT_EQ(t.nanos(), 999'999'999);
  to_timestamp(-2'000'000'000, &t);
  EXPECT_EQ(t.seconds(), -2);
  EXPECT_EQ(t.nanos(), 0);
}

TEST(WallClock, AddsTheOffset) {
  const WallClock clock{1'000'000'000'000};
  EXPECT_EQ(clock.unix_nanos(core::Nanos(5)), 1'000'000'000'005);
}

// --- Tick rate -------------------------------------------------------------

TEST(ParseTickHz, ZeroIsTheDefault) {
  EXPECT_EQ(*parse_tick_hz(0, 60), 60);
  EXPECT_EQ(*parse_tick_hz(-0.0, 30), 30);
}

TEST(ParseTickHz, AcceptsTheRange) {
  EXPECT_EQ(*parse_tick_hz(1, 60), 1);
  EXPECT_EQ(*parse_tick_hz(240, 60), 240);
  EXPECT_EQ(*parse_tick_hz(59.94, 60), 59.94);
}

TEST(ParseTickHz, RejectsOutOfRange) {
  EXPECT_INVALID(parse_tick_hz(500, 60),
                 "tick_hz: must be from 1 to 240 hertz (or 0 for the server's "
                 "default), got 500");
  const char* prefix =
      "tick_hz: must be from 1 to 240 hertz (or 0 for the server's default), got ";
  EXPECT_INVALID(parse_tick_hz(0.5, 60), std::string(prefix) + "0.5");
  EXPECT_INVALID(parse_tick_hz(240.0001, 60), std::string(prefix) + "240.0001");
  EXPECT_INVALID(parse_tick_hz(-60, 60), std::string(prefix) + "-60");
  EXPECT_INVALID(parse_tick_hz(kNaN, 60), std::string(prefix) + "NaN");
  EXPECT_INVALID(parse_tick_hz(kInf, 60), std::string(prefix) + "inf");
  EXPECT_INVALID(parse_tick_hz(-kInf, 60), std::string(prefix) + "-inf");
}

// --- Objects ---------------------------------------------------------------

v1::CreateObjectRequest full_request() {
  v1::CreateObjectRequest r;
  r.set_room_id("lobby");
  r.set_object_id("turret-1");
  r.mutable_orientation()->set_y(-0.7f);
  r.mutable_orientation()->set_w(-0.7f);
  r.set_max_speed_rad_per_s(2.5);
  r.set_owner("team red");
  r.mutable_position()->set_x(1);
  r.mutable_position()->set_y(-2);
  r.mutable_position()->set_z(3.5);
  return r;
}

TEST(ParseObjectSpec, CarriesEveryField) {
  auto spec = parse_object_spec(full_request(), 128);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_EQ(spec->id, "turret-1");
  const double h = std::sqrt(0.5);
  EXPECT_TRUE(quat_near(spec->orientation, math::quat_xyzw(0, h, 0, h), 1e-7));
  EXPECT_EQ(spec->max_speed_rad_per_s, 2.5);
  EXPECT_EQ(spec->owner, "team red");
  ASSERT_TRUE(spec->position.has_value());
  EXPECT_EQ(*spec->position, math::Vec3(1, -2, 3.5));
}

TEST(ParseObjectSpec, Defaults) {
  v1::CreateObjectRequest r;
  r.set_object_id("a");
  auto spec = parse_object_spec(r, 128);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_EQ(spec->orientation, math::identity());
  EXPECT_EQ(spec->max_speed_rad_per_s, 0);
  EXPECT_EQ(spec->owner, "");
  EXPECT_FALSE(spec->position.has_value());
  // A zero position is a position.
  r.mutable_position();
  spec = parse_object_spec(r, 128);
  ASSERT_TRUE(spec.ok());
  ASSERT_TRUE(spec->position.has_value());
  EXPECT_EQ(*spec->position, math::Vec3(0, 0, 0));
}

TEST(ParseObjectSpec, RoomIdIsLeftToTheService) {
  v1::CreateObjectRequest r = full_request();
  r.clear_room_id();
  EXPECT_TRUE(parse_object_spec(r, 128).ok());
}

TEST(ParseObjectSpec, Errors) {
  v1::CreateObjectRequest r = full_request();
  r.clear_object_id();
  EXPECT_INVALID(parse_object_spec(r, 128), "object_id: must not be empty");
  r = full_request();
  EXPECT_INVALID(parse_object_spec(r, 7), "object_id: is 8 bytes; the maximum is 7");
  r.set_object_id("a\x01");
  EXPECT_INVALID(parse_object_spec(r, 128),
                 "object_id: must not contain control characters, got "
                 "\"a\\x01\" (U+0001 at byte 1)");

  r = full_request();
  r.set_owner(std::string(129, 'o'));
  EXPECT_INVALID(parse_object_spec(r, 128), "owner: is 129 bytes; the maximum is 128");

  r = full_request();
  r.mutable_orientation()->Clear();  // set, and zero
  EXPECT_INVALID(parse_object_spec(r, 128),
                 "orientation: quaternion must not be zero, got (x=0, y=0, z=0, w=0)");
  r.mutable_orientation()->set_w(1.5f);
  EXPECT_INVALID(parse_object_spec(r, 128),
                 "orientation: quaternion must be unit length (norm within 1 "
                 "+- 0.05), got norm 1.5 for (x=0, y=0, z=0, w=1.5)");

  r = full_request();
  r.set_max_speed_rad_per_s(-1);
  EXPECT_INVALID(parse_object_spec(r, 128),
                 "max_speed_rad_per_s: must be finite and >= 0, got -1");
  r.set_max_speed_rad_per_s(kNaN);
  EXPECT_INVALID(parse_object_spec(r, 128),
                 "max_speed_rad_per_s: must be finite and >= 0, got NaN");

  r = full_request();
  r.mutable_position()->set_z(kInf);
  EXPECT_INVALID(parse_object_spec(r, 128),
                 "position: must have finite components, got (1, -2, inf)");
}

TEST(ObjectToProto, EveryField) {
  core::ObjectInfo info{"a", math::quat_xyzw(0, 0.6, 0, 0.8),
                        math::quat_xyzw(0.6, 0, 0, 0.8), false, 1.25, "blue",
                        math::Vec3(1, 2, 3), 77};
  v1::Object out;
  to_proto(info, &out);
  EXPECT_EQ(out.object_id(), "a");
  EXPECT_EQ(out.orientation().y(), 0.6f);
  EXPECT_EQ(out.orientation().w(), 0.8f);
  EXPECT_EQ(out.target().x(), 0.6f);
  EXPECT_EQ(out.target().w(), 0.8f);
  EXPECT_FALSE(out.at_target());
  EXPECT_EQ(out.max_speed_rad_per_s(), 1.25);
  EXPECT_EQ(out.owner(), "blue");
  ASSERT_TRUE(out.has_position());
  EXPECT_EQ(out.position().x(), 1);
  EXPECT_EQ(out.position().y(), 2);
  EXPECT_EQ(out.position().z(), 3);
  EXPECT_EQ(out.last_changed_tick(), 77u);

  // No position: none on the wire, also when `out` is reused.
  info.position.reset();
  info.at_target = true;
  to_proto(info, &out);
  EXPECT_FALSE(out.has_position());
  EXPECT_TRUE(out.at_target());
}

class NullSink final : public core::FrameSink {
 public:
  void begin(core::Tick, core::Nanos) override {}
  void object(std::string_view, core::ObjectIndex, const glm::quat&) override {}
  void removed(std::string_view, core::ObjectIndex) override {}
  void end() override {}
};

TEST(RoomToProto, EveryField) {
  core::Room room("arena", 10, core::Nanos(0));
  ASSERT_TRUE(room.create_object({"a", math::identity(), 0.5, "", std::nullopt}).ok());
  ASSERT_TRUE(room.create_object({"b", math::identity(), 0.5, "", std::nullopt}).ok());
  ASSERT_TRUE(room.create_object({"c", math::identity(), 0.5, "", std::nullopt}).ok());
  ASSERT_TRUE(room.enqueue({"a", core::AbsoluteTarget{math::quat_xyzw(0, 1, 0, 0)}}).ok());
  NullSink sink;
  // Due at 0, then at 3.5 s: ticks 1 to 34 are skipped.
  ASSERT_TRUE(room.tick_if_due(core::Nanos(0), sink).has_value());
  ASSERT_TRUE(room.tick_if_due(core::Nanos(3'500'000'000), sink).has_value());
  ASSERT_EQ(room.schedule().missed_total(), 34u);

  v1::Room out;
  to_proto(room, 1'600'000'000'250'000'000, &out);
  EXPECT_EQ(out.room_id(), "arena");
  EXPECT_EQ(out.tick_hz(), 10);
  EXPECT_EQ(out.object_count(), 3u);
  EXPECT_EQ(out.moving_count(), 1u);
  EXPECT_EQ(out.last_tick(), 35u);
  EXPECT_EQ(out.missed_ticks(), 34u);
  EXPECT_EQ(out.create_time().seconds(), 1'600'000'000);
  EXPECT_EQ(out.create_time().nanos(), 250'000'000);
}

// --- Pages -----------------------------------------------------------------

TEST(PageSize, DefaultAndLimit) {
  EXPECT_EQ(*parse_page_size(0), 100u);
  EXPECT_EQ(*parse_page_size(1), 1u);
  EXPECT_EQ(*parse_page_size(1000), 1000u);
  EXPECT_INVALID(parse_page_size(1001), "page_size: must be at most 1000, got 1001");
  EXPECT_INVALID(parse_page_size(5000), "page_size: must be at most 1000, got 5000");
}

void expect_round_trip(const std::string& id) {
  const std::string token = make_page_token(id);
  ASSERT_TRUE(token.starts_with("r1.")) << token;
  // URL- and filename-safe, without padding.
  for (char c : token.substr(3)) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                    (c >= '0' && c <= '9') || c == '-' || c == '_';
    EXPECT_TRUE(ok) << "'" << c << "' in " << token;
  }
  auto back = parse_page_token(token);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, id);
}

TEST(PageToken, RoundTripsAnyId) {
  for (const std::string& id : std::vector<std::string>{"a", "ab", "abc", "abcd", "room.1", "a/b/c", "r1.", "..//..",
        "caf\xC3\xA9", "\xE6\x97\xA5\xE6\x9C\xAC\xE8\xAA\x9E",
        "\xF0\x9F\x8E\x89 party", "~?>", std::string(128, '\xFF')}) {
    expect_round_trip(id);
  }
  std::string every_byte;
  for (int b = 0; b < 256; ++b) every_byte.push_back(static_cast<char>(b));
  expect_round_trip(every_byte);

  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> len(1, 200), byte(0, 255);
  for (int i = 0; i < 500; ++i) {
    std::string id(static_cast<std::size_t>(len(rng)), '\0');
    for (char& c : id) c = static_cast<char>(byte(rng));
    expect_round_trip(id);
  }
}

TEST(PageToken, EmptyIsTheFirstPage) {
  auto id = parse_page_token("");
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(*id, "");
}

TEST(PageToken, RejectsTokensThisServerDidNotMake) {
  const std::string ya = make_page_token("a");  // "r1.YQ"
  ASSERT_EQ(ya, "r1.YQ");
  for (const std::string& bad : std::vector<std::string>{"x", "r1", "r1.", "r2.YQ", "R1.YQ", "YQ", "r1.YQ==", "r1.YQ=", "r1.Y",
        "r1.YR", "r1.Y Q", "r1. YQ", "r1.YQ\n", "r1.+/8", "r1.!!!!", "r1.YQ.YQ"}) {
    SCOPED_TRACE(bad);
    EXPECT_INVALID(parse_page_token(bad),
                   "page_token: not a token from this server: '" +
                       absl::CHexEscape(bad) + "'");
  }
}

TEST(PageToken, LongBadTokensAreCutShortInTheMessage) {
  const std::string bad = "zz" + std::string(998, 'A');
  const absl::Status s = parse_page_token(bad).status();
  EXPECT_INVALID(s, "page_token: not a token from this server: 'zz" +
                        std::string(62, 'A') + "'... (1000 bytes)");
}

// --- Subscriptions ---------------------------------------------------------

TEST(ParseSubscribe, SortsAndDedupesIds) {
  v1::SubscribeRequest r;
  r.set_room_id("lobby");
  for (const char* id : {"c", "a", "b", "a", "c", "\xC3\xA9", "B"}) r.add_object_ids(id);
  auto o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->room_id, "lobby");
  EXPECT_EQ(o->object_ids,
            (std::vector<std::string>{"B", "a", "b", "c", "\xC3\xA9"}));
  EXPECT_FALSE(o->euler.has_value());
}

TEST(ParseSubscribe, EulerSequence) {
  v1::SubscribeRequest r;
  r.set_room_id("lobby");
  r.set_euler_sequence("YXZ");
  auto o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  ASSERT_TRUE(o->euler.has_value());
  EXPECT_EQ(*o->euler, *math::EulerSequence::parse("YXZ"));
  EXPECT_TRUE(o->object_ids.empty());

  r.set_euler_sequence("zxz");
  o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->euler->name(), "zxz");
}

TEST(ParseSubscribe, EncodingIntervalAndResume) {
  v1::SubscribeRequest r;
  r.set_room_id("lobby");
  auto o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->encoding, SubscribeOptions::Encoding::kProto);
  EXPECT_EQ(o->frame_interval_ticks, 1u);
  EXPECT_EQ(o->resume_from_tick, 0u);

  r.set_encoding(v1::FRAME_ENCODING_COMPACT);
  r.set_frame_interval_ticks(3);
  o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->encoding, SubscribeOptions::Encoding::kCompact);
  EXPECT_EQ(o->component_bits, 10);  // the default 0.3 degrees
  EXPECT_EQ(o->frame_interval_ticks, 3u);
  r.set_max_error_deg(0.06);
  EXPECT_EQ(parse_subscribe(r, 128, 10)->component_bits, 13);
  r.set_max_error_deg(45);
  EXPECT_EQ(parse_subscribe(r, 128, 10)->component_bits, 4);

  r.set_max_error_deg(0.001);
  EXPECT_INVALID(parse_subscribe(r, 128, 10, "subscribe"),
                 "subscribe.max_error_deg: must be finite and at least 0.0043 (the bound at "
                 "16 bits per component), got 0.001");
  r.set_max_error_deg(std::numeric_limits<double>::infinity());
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "max_error_deg: must be finite and at least 0.0043 (the bound at 16 bits per "
                 "component), got inf");
  r.set_max_error_deg(-1);
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "max_error_deg: must be finite and at least 0.0043 (the bound at 16 bits per "
                 "component), got -1");
  r.set_max_error_deg(0);
  r.set_euler_sequence("YXZ");
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "euler_sequence: COMPACT frames carry no Euler angles; ask for the PROTO "
                 "encoding, got 'YXZ'");
  r.clear_euler_sequence();
  r.set_resume_from_tick(10);
  r.mutable_resume_tick_time()->set_seconds(1);
  o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->resume_from_tick, 10u);  // COMPACT streams resume too

  r.set_encoding(v1::FRAME_ENCODING_PROTO);
  o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->resume_from_tick, 10u);
  EXPECT_EQ(o->resume_tick_unix_nanos, 1'000'000'000);
  r.mutable_resume_tick_time()->set_seconds(std::numeric_limits<std::int64_t>::max());
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "resume_tick_time: is not a valid Timestamp (seconds 9223372036854775807, "
                 "nanos 0)");
  r.clear_resume_tick_time();
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "resume_tick_time: is required with resume_from_tick (the server_time of "
                 "that frame, as received)");
  r.set_resume_from_tick(0);
  r.mutable_resume_tick_time()->set_seconds(1);
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "resume_tick_time: is only for resume_from_tick, which is 0");
  r.clear_resume_tick_time();
  r.set_max_error_deg(0.3);
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "max_error_deg: applies to the COMPACT and SEGMENTS encodings only (PROTO "
                 "frames carry floats), got 0.3");
  r.set_max_error_deg(0);
  r.set_frame_interval_ticks(241);
  EXPECT_INVALID(parse_subscribe(r, 128, 10), "frame_interval_ticks: must be at most 240, got 241");
  r.set_frame_interval_ticks(0);
  r.set_encoding(static_cast<v1::FrameEncoding>(7));
  EXPECT_INVALID(parse_subscribe(r, 128, 10), "encoding: unknown encoding 7");
}

TEST(ParseSubscribe, SegmentsPickBitsOrFloatsForTheAskedError) {
  v1::SubscribeRequest r;
  r.set_room_id("lobby");
  r.set_encoding(v1::FRAME_ENCODING_SEGMENTS);
  auto o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->encoding, SubscribeOptions::Encoding::kSegments);
  EXPECT_EQ(o->component_bits, 11);  // 0.3 degrees at every point of a turn
  r.set_max_error_deg(0.001);  // finer than 16 bits can promise: floats
  o = parse_subscribe(r, 128, 10);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->component_bits, 32);
  r.set_max_error_deg(0.0001);
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "max_error_deg: must be finite and at least 0.0006 (the bound with float "
                 "orientations), got 0.0001");
  r.set_max_error_deg(0);
  r.set_euler_sequence("YXZ");
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "euler_sequence: SEGMENTS frames carry no Euler angles; ask for the PROTO "
                 "encoding, got 'YXZ'");
}

TEST(ParseSubscribe, Errors) {
  v1::SubscribeRequest r;
  EXPECT_INVALID(parse_subscribe(r, 128, 10), "room_id: must not be empty");
  EXPECT_INVALID(parse_subscribe(r, 128, 10, "subscribe"),
                 "subscribe.room_id: must not be empty");
  r.set_room_id("lobby");
  for (const char* id : {"a", "b", "c"}) r.add_object_ids(id);
  r.add_object_ids("");
  EXPECT_INVALID(parse_subscribe(r, 128, 10), "object_ids[3]: must not be empty");
  EXPECT_INVALID(parse_subscribe(r, 128, 10, "subscribe"),
                 "subscribe.object_ids[3]: must not be empty");
  r.set_object_ids(3, std::string(9, 'x'));
  EXPECT_INVALID(parse_subscribe(r, 8, 10),
                 "object_ids[3]: is 9 bytes; the maximum is 8");
  r.set_object_ids(3, "d");
  EXPECT_TRUE(parse_subscribe(r, 128, 4).ok());
  EXPECT_INVALID(parse_subscribe(r, 128, 3), "object_ids: has 4 ids; the maximum is 3");
  EXPECT_INVALID(parse_subscribe(r, 128, 3, "subscribe"),
                 "subscribe.object_ids: has 4 ids; the maximum is 3");

  r.set_euler_sequence("yxy?");
  EXPECT_INVALID(parse_subscribe(r, 128, 10),
                 "euler_sequence: 'yxy?' is not three letters; expected three "
                 "letters of x, y, z with no two adjacent the same, upper case "
                 "for intrinsic (e.g. YXZ), lower case for extrinsic (e.g. xyz)");
  r.set_euler_sequence("yyx");
  const absl::Status s = parse_subscribe(r, 128, 10, "subscribe").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(message(s).starts_with(
      "subscribe.euler_sequence: 'yyx' repeats an axis in adjacent positions;"))
      << s;
}

}  // namespace
}  // namespace rotsync::codec
