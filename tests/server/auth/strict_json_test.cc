#include "server/auth/strict_json.h"

#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::message;

TEST(StrictJson, ParsesJson) {
  const absl::StatusOr<nlohmann::json> j =
      parse_strict_json(R"({"a":1,"b":[{"a":2},{"a":3}],"c":{"a":{"a":4}}})");
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ((*j)["b"][1]["a"], 3);
  EXPECT_EQ((*j)["c"]["a"]["a"], 4);  // the same name in different objects
  EXPECT_TRUE(parse_strict_json("[]").ok());
  EXPECT_TRUE(parse_strict_json(" \"s\" ").ok());
}

TEST(StrictJson, RefusesDuplicateMembersAtAnyDepth) {
  EXPECT_INVALID(parse_strict_json(R"({"alg":"HS256","alg":"none"})"),
                 "has a duplicate member 'alg'");
  EXPECT_INVALID(parse_strict_json(R"({"keys":[{"kid":"a"},{"kid":"b","kid":"c"}]})"),
                 "has a duplicate member 'kid'");
  EXPECT_INVALID(parse_strict_json(R"({"a":{"b":{"c":1,"c":1}}})"),
                 "has a duplicate member 'c'");
  // Escapes are decoded before the comparison: "\u0061" is "a".
  EXPECT_INVALID(parse_strict_json(R"({"a":1,"\u0061":2})"), "has a duplicate member 'a'");
  // The name is quoted safely.
  EXPECT_INVALID(parse_strict_json(R"({"x\n":1,"x\n":2})"),
                 "has a duplicate member 'x\\x0a'");
}

TEST(StrictJson, RefusesWhatIsNotJson) {
  EXPECT_INVALID(parse_strict_json(R"({"a":1,})"),
                 "is not valid JSON (syntax error at byte 8)");
  EXPECT_INVALID(parse_strict_json(R"({"a":1} x)"),
                 "is not valid JSON (syntax error at byte 9)");
  EXPECT_INVALID(parse_strict_json("{} // comment"),
                 "is not valid JSON (syntax error at byte 4)");
  EXPECT_INVALID(parse_strict_json(""), "is not valid JSON (syntax error at byte 1)");
  EXPECT_INVALID(parse_strict_json("[1e400]"), "is not valid JSON (a number out of range)");
  EXPECT_EQ(parse_strict_json("\"\xFF\"").status().code(),
            absl::StatusCode::kInvalidArgument);  // not UTF-8
  EXPECT_EQ(parse_strict_json(R"("\ud800")").status().code(),
            absl::StatusCode::kInvalidArgument);  // a lone surrogate
}

TEST(StrictJson, NeverQuotesTheText) {
  for (const char* text : {R"({"k":"SECRETSECRET)", R"({"k":"SECRETSECRET",})",
                           R"({"k":SECRETSECRET})", R"(["SECRETSECRET" "x"])"}) {
    const absl::Status s = parse_strict_json(text).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << text;
    EXPECT_EQ(message(s).find("SECRET"), std::string::npos) << message(s);
  }
}

TEST(StrictJson, BoundsNesting) {
  const auto nested = [](std::size_t depth) {
    return std::string(depth, '[') + std::string(depth, ']');
  };
  EXPECT_TRUE(parse_strict_json(nested(kMaxJsonDepth)).ok());
  EXPECT_INVALID(parse_strict_json(nested(kMaxJsonDepth + 1)),
                 "is nested deeper than 64 levels");
  EXPECT_INVALID(parse_strict_json(nested(100000)), "is nested deeper than 64 levels");
}

}  // namespace
}  // namespace rotsync::auth
