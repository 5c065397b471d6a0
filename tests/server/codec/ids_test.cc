#include "server/codec/ids.h"

#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::codec {
namespace {

constexpr std::uint32_t kMax = 128;

TEST(CheckId, AcceptsUtf8WithinTheLimit) {
  EXPECT_TRUE(check_id("lobby-1", "room_id", kMax).ok());
  EXPECT_TRUE(check_id("caf\xC3\xA9 \xE6\x97\xA5\xE6\x9C\xAC", "room_id", kMax).ok());
  EXPECT_TRUE(check_id("\xF0\x9F\x8E\x89", "room_id", kMax).ok());  // U+1F389
  EXPECT_TRUE(check_id("a.b/c d", "room_id", kMax).ok());
  EXPECT_TRUE(check_id(std::string(kMax, 'x'), "room_id", kMax).ok());
}

TEST(CheckId, RejectsEmpty) {
  EXPECT_INVALID(check_id("", "room_id", kMax), "room_id: must not be empty");
}

TEST(CheckId, RejectsOversized) {
  EXPECT_INVALID(check_id(std::string(kMax + 1, 'x'), "object_id", kMax),
                 "object_id: is 129 bytes; the maximum is 128");
  EXPECT_INVALID(check_id(std::string(300, 'x'), "object_id", kMax),
                 "object_id: is 300 bytes; the maximum is 128");
  // The limit counts bytes, not characters.
  EXPECT_INVALID(check_id("\xC3\xA9\xC3\xA9", "object_id", 3),
                 "object_id: is 4 bytes; the maximum is 3");
}

TEST(CheckId, RejectsInvalidUtf8) {
  EXPECT_INVALID(check_id("a\xFF", "object_id", kMax),
                 "object_id: must be valid UTF-8, got \"a\\xff\" (byte 0xFF at "
                 "offset 1)");
  EXPECT_INVALID(check_id("a\xC3", "object_id", kMax),
                 "object_id: must be valid UTF-8, got \"a\\xc3\" (a character "
                 "cut off at the end)");
  // Overlong, surrogate, beyond U+10FFFF, stray continuation byte.
  for (const char* bad : {"\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80",
                          "\xF4\x90\x80\x80", "\x80", "\xF8\x88\x80\x80\x80"}) {
    const absl::Status s = check_id(bad, "object_id", kMax);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(testing::message(s).find("must be valid UTF-8"), std::string::npos);
  }
}

TEST(CheckId, RejectsControlCharacters) {
  EXPECT_INVALID(check_id("a\n", "object_id", kMax),
                 "object_id: must not contain control characters, got \"a\\n\" "
                 "(U+000A at byte 1)");
  EXPECT_INVALID(check_id(std::string("x\0y", 3), "object_id", kMax),
                 "object_id: must not contain control characters, got "
                 "\"x\\x00y\" (U+0000 at byte 1)");
  EXPECT_INVALID(check_id("ab\x7F", "room_id", kMax),
                 "room_id: must not contain control characters, got \"ab\\x7f\" "
                 "(U+007F at byte 2)");
  // C1: U+0085 (NEL), two bytes in UTF-8.
  EXPECT_INVALID(check_id("\xC3\xA9\xC2\x85", "room_id", kMax),
                 "room_id: must not contain control characters, got "
                 "\"\\xc3\\xa9\\xc2\\x85\" (U+0085 at byte 2)");
  EXPECT_TRUE(check_id("\xC2\xA0", "room_id", kMax).ok());  // U+00A0, not C1
}

TEST(CheckId, NamesNestedPaths) {
  const FieldPath root("targets");
  EXPECT_INVALID(check_id("", root.index(3).child("object_id"), kMax),
                 "targets[3].object_id: must not be empty");
}

TEST(CheckLabel, AllowsEmptyButNotBadBytes) {
  EXPECT_TRUE(check_label("", "owner", kMax).ok());
  EXPECT_TRUE(check_label("team red", "owner", kMax).ok());
  EXPECT_INVALID(check_label(std::string(9, 'o'), "owner", 8),
                 "owner: is 9 bytes; the maximum is 8");
  EXPECT_INVALID(check_label("\t", "owner", kMax),
                 "owner: must not contain control characters, got \"\\t\" "
                 "(U+0009 at byte 0)");
}

}  // namespace
}  // namespace rotsync::codec
