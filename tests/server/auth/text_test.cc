#include "server/auth/text.h"

#include <string>

#include <gtest/gtest.h>

namespace rotsync::auth {
namespace {

TEST(IdProblem, AcceptsTheApiIdRule) {
  EXPECT_EQ(id_problem("alice"), "");
  EXPECT_EQ(id_problem("caf\xC3\xA9 \xE6\x97\xA5"), "");
  EXPECT_EQ(id_problem("\xF0\x9F\x8E\x89"), "");  // U+1F389
  EXPECT_EQ(id_problem(std::string(128, 'x')), "");
  EXPECT_EQ(id_problem("*"), "");
}

TEST(IdProblem, SaysWhatIsWrong) {
  EXPECT_EQ(id_problem(""), "must not be empty");
  EXPECT_EQ(id_problem(std::string(129, 'x')), "is 129 bytes; the maximum is 128");
  EXPECT_EQ(id_problem("\xC3\xA9\xC3\xA9", 3), "is 4 bytes; the maximum is 3");
  for (const char* bad : {"a\xFF", "a\xC3", "\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80",
                          "\xF4\x90\x80\x80", "\x80", "\xF8\x88\x80\x80\x80"}) {
    EXPECT_EQ(id_problem(bad), "must be valid UTF-8") << bad;
  }
  EXPECT_EQ(id_problem("a\n"), "must not contain control characters");
  EXPECT_EQ(id_problem(std::string("x\0y", 3)), "must not contain control characters");
  EXPECT_EQ(id_problem("ab\x7F"), "must not contain control characters");
  EXPECT_EQ(id_problem("a\xC2\x85"), "must not contain control characters");  // U+0085
}

TEST(Quote, QuotesAndEscapes) {
  EXPECT_EQ(quote("k1"), "'k1'");
  EXPECT_EQ(quote(""), "''");
  EXPECT_EQ(quote("o'neil"), "'o\\'neil'");
  EXPECT_EQ(quote("a\\b"), "'a\\\\b'");
  EXPECT_EQ(quote("a\nb\x1B[31m"), "'a\\x0ab\\x1b[31m'");
  EXPECT_EQ(quote(std::string("a\0b", 3)), "'a\\x00b'");
  EXPECT_EQ(quote("x\xC2\x85y"), "'x\\xc2\\x85y'");  // C1 control: both bytes
  EXPECT_EQ(quote("a\xFF\xC3"), "'a\\xff\\xc3'");     // not UTF-8
  EXPECT_EQ(quote("caf\xC3\xA9"), "'caf\xC3\xA9'");    // UTF-8 kept
}

TEST(Quote, TruncatesOnACharacterBoundary) {
  EXPECT_EQ(quote(std::string(64, 'a')), "'" + std::string(64, 'a') + "'");
  EXPECT_EQ(quote(std::string(65, 'a')), "'" + std::string(64, 'a') + "'...");
  EXPECT_EQ(quote(std::string(1000, 'a')).size(), 64u + 5u);
  // A two-byte character that would cross the limit is left out whole.
  EXPECT_EQ(quote("abc\xC3\xA9", 4), "'abc'...");
  EXPECT_EQ(quote("abc\xC3\xA9", 5), "'abc\xC3\xA9'");
  EXPECT_EQ(quote("hello", 3), "'hel'...");
}

}  // namespace
}  // namespace rotsync::auth
