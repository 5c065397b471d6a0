// parse_request and explain_parse_failure: each way a body can fail to
// parse as a rotsync.v1 request is named with its field and offset, and
// nothing that protobuf accepts is refused.
#include "server/codec/request_parse.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <string>

#include <google/protobuf/stubs/common.h>

#include "rotsync/v1/rotsync.pb.h"

namespace rotsync::codec {
namespace {

using ::testing::HasSubstr;

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int c : b) s += static_cast<char>(c);
  return s;
}

// Protobuf logs its own complaint about bad UTF-8; keep the test output clean.
class RequestParseTest : public ::testing::Test {
  google::protobuf::LogSilencer silence_;
};

TEST_F(RequestParseTest, AcceptsWhatProtobufAccepts) {
  v1::BatchSetTargetsRequest req;
  req.set_room_id("r\xc3\xa9");
  auto* t = req.add_targets();
  t->set_object_id("a");
  t->mutable_target()->mutable_euler()->set_sequence("YXZ");
  v1::BatchSetTargetsRequest out;
  EXPECT_TRUE(parse_request(req.SerializeAsString(), &out).ok());
  EXPECT_EQ(out.targets(0).target().euler().sequence(), "YXZ");
}

TEST_F(RequestParseTest, BadUtf8NamesTheNestedField) {
  v1::BatchSetTargetsRequest req;
  req.set_room_id("r");
  req.add_targets()->set_object_id("ok");
  auto* t = req.add_targets();
  t->set_object_id("fine");
  t->mutable_target()->mutable_euler()->set_sequence("YX");
  std::string wire = req.SerializeAsString();
  // Corrupt the last byte of "YX" (the sequence is the last field written).
  wire.back() = static_cast<char>(0xFF);
  v1::BatchSetTargetsRequest out;
  const absl::Status s = parse_request(wire, &out);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("the request is not a valid rotsync.v1.BatchSetTargetsRequest: "
                        "targets[1].target.euler.sequence: must be valid UTF-8"));
  EXPECT_THAT(std::string(s.message()), HasSubstr("byte 0xFF at offset 1"));
}

TEST_F(RequestParseTest, RepeatedStringEntryIsIndexed) {
  // SubscribeRequest.object_ids (field 2): "a", then "\xc0\x80" (overlong).
  const std::string wire = bytes({0x12, 1, 'a', 0x12, 2, 0xC0, 0x80});
  v1::SubscribeRequest out;
  const absl::Status s = parse_request(wire, &out);
  EXPECT_THAT(std::string(s.message()), HasSubstr("object_ids[1]: must be valid UTF-8"));
}

TEST_F(RequestParseTest, MalformedWireFormat) {
  struct Case {
    std::string wire;
    const char* says;
  } cases[] = {
      {bytes({0x0A, 0x05, 'a'}), "field 1 (room_id) declares 5 bytes at byte 1 but 1 remain"},
      {bytes({0x08}), "field 1 (room_id): its varint is cut off at byte 1"},
      {bytes({0x80}), "a field tag is cut off at byte 0"},
      {bytes({0x0F}), "byte 0 has wire type 7, which does not exist"},
      {bytes({0x88, 0x80, 0x80, 0x80, 0x80, 0x00}), "is longer than five bytes"},
      {bytes({0x0A, 0x80, 0x80, 0x80, 0x80, 0x08}), "is not a 31-bit number"},
      {bytes({0x02, 0x00}), "starts a field with number 0"},
      {bytes({0x0C}), "byte 0 ends group 1, which was never started"},
      {bytes({0x0B, 0x08, 0x01}), "group 1 has no end"},
      {bytes({0x0D, 0x01, 0x02}), "needs 4 bytes at byte 1 but 2 remain"},
      {bytes({0x0A, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x01}),
       "its length is cut off at byte 1"},
  };
  for (const Case& c : cases) {
    v1::CreateRoomRequest out;
    const absl::Status s = parse_request(c.wire, &out);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.says;
    EXPECT_THAT(std::string(s.message()), HasSubstr(c.says));
  }
}

// Found by the request fuzz target (tests/fuzz): protobuf reads a tag of
// five bytes whatever the high bits of its last byte (it keeps the low 32
// bits), and refuses a length of more than five bytes inside a group as
// anywhere else. The explanation must agree with it both ways.
TEST_F(RequestParseTest, TagsAndLengthsAreReadAsProtobufReadsThem) {
  const std::string no_fault = "protobuf refused it, and no malformed field was found";
  // Tag 0x70000008 read as 0x08: field 1 (room_id) as a varint, unknown.
  const std::string wide_tag = bytes({0x88, 0x80, 0x80, 0x80, 0x70, 0x00});
  for (const std::string& wire : {wide_tag, "\x7b" + wide_tag + "\x7c"}) {
    v1::CreateRoomRequest out;
    EXPECT_TRUE(parse_request(wire, &out).ok()) << ::testing::PrintToString(wire);
    EXPECT_EQ(explain_parse_failure(*out.GetDescriptor(), wire), no_fault);
  }
  // Then a real fault: it is the one explained.
  v1::CreateRoomRequest out;
  const absl::Status s = parse_request(wide_tag + bytes({0x0A, 0x01, 0xFF}), &out);
  EXPECT_THAT(std::string(s.message()), HasSubstr("room_id: must be valid UTF-8"));
  // A six-byte length (of 0) in a group of field 15.
  const std::string long_length = bytes({0x7B, 0x0A, 0x80, 0x80, 0x80, 0x80, 0x80, 0x00, 0x7C});
  EXPECT_FALSE(out.ParseFromString(long_length));
  EXPECT_THAT(std::string(parse_request(long_length, &out).message()),
              HasSubstr("group 15 is malformed at byte 1"));
}

TEST_F(RequestParseTest, WrongWireTypeForAKnownFieldIsNotAnError) {
  // room_id (field 1) sent as a varint: protobuf keeps it as unknown.
  v1::CreateRoomRequest out;
  EXPECT_TRUE(parse_request(bytes({0x08, 0x05}), &out).ok());
}

TEST_F(RequestParseTest, DeepNestingIsBounded) {
  // SetTargetRequest.target(3).relative(4).quaternion(1) nests only three
  // deep, so build depth with groups of an unknown field instead.
  std::string wire;
  for (int i = 0; i < 200; ++i) wire += static_cast<char>(0x7B);  // field 15, start group
  v1::CreateRoomRequest out;
  const absl::Status s = parse_request(wire, &out);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("nested more than 100 deep"));
}

TEST_F(RequestParseTest, RandomBytesNeverCrashAndRefusalsAreExplained) {
  std::mt19937 rng(7);
  int refused = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string wire(rng() % 40, '\0');
    for (char& c : wire) c = static_cast<char>(rng());
    v1::SetTargetRequest out;
    const absl::Status s = parse_request(wire, &out);
    if (!s.ok()) {
      ++refused;
      EXPECT_THAT(std::string(s.message()), ::testing::Not(HasSubstr("no malformed field")))
          << "unexplained refusal of " << ::testing::PrintToString(wire);
    }
  }
  EXPECT_GT(refused, 1000);
}

}  // namespace
}  // namespace rotsync::codec
