// The text forms of setting values: every route reads these.
#include "server/config/value_text.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace rotsync::config {
namespace {

using std::chrono::milliseconds;

TEST(ValueText, WholeNumbersAreDecimalDigits) {
  std::uint64_t v = 0;
  EXPECT_EQ(read_whole("0", v), "");
  EXPECT_EQ(v, 0u);
  EXPECT_EQ(read_whole("010", v), "");
  EXPECT_EQ(v, 10u);
  EXPECT_EQ(read_whole("18446744073709551615", v), "");
  EXPECT_EQ(v, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(read_whole("99999999999999999999999", v), "");  // saturated
  EXPECT_EQ(v, std::numeric_limits<std::uint64_t>::max());
  for (const char* bad : {"", "-1", "+1", " 1", "1 ", "1e3", "0x10", "1_000", "1.0"}) {
    EXPECT_EQ(read_whole(bad, v), "not a whole number (decimal digits only)") << bad;
  }
}

TEST(ValueText, RealNumbers) {
  double d = 0;
  EXPECT_EQ(read_real("1.2e2", d), "");
  EXPECT_EQ(d, 120);
  EXPECT_EQ(read_real("-0.5", d), "");
  EXPECT_EQ(d, -0.5);
  for (const char* bad : {"", "+1", " 1", "1 ", "0x10", "1,5", "abc"}) {
    EXPECT_EQ(read_real(bad, d), "not a number") << bad;
  }
  EXPECT_EQ(real_text(60), "60");
  EXPECT_EQ(real_text(0.001), "0.001");
  EXPECT_EQ(real_text(200000), "200000");
  EXPECT_EQ(real_text(1e9), "1000000000");
  EXPECT_EQ(real_text(1e300), "1e+300");
  EXPECT_EQ(real_text(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(real_text(-std::numeric_limits<double>::infinity()), "-inf");
  for (const double x : {1e-300, 5e-324, 1.7976931348623157e308, 123456.789, 1e21}) {
    double back = 0;
    EXPECT_EQ(read_real(real_text(x), back), "") << real_text(x);
    EXPECT_EQ(back, x) << real_text(x);
  }
  EXPECT_EQ(real_text(59.94005994005994), "59.94005994005994");
  EXPECT_EQ(read_real(real_text(0.1 + 0.2), d), "");
  EXPECT_EQ(d, 0.1 + 0.2);  // shortest form, exact
}

TEST(ValueText, Booleans) {
  bool b = false;
  EXPECT_EQ(read_bool("true", b), "");
  EXPECT_TRUE(b);
  EXPECT_EQ(read_bool("0", b), "");
  EXPECT_FALSE(b);
  EXPECT_EQ(read_bool("1", b), "");
  EXPECT_TRUE(b);
  EXPECT_EQ(read_bool("false", b), "");
  EXPECT_FALSE(b);
  for (const char* bad : {"", "yes", "on", "True", "FALSE", " 1", "01"}) {
    EXPECT_NE(read_bool(bad, b), "") << bad;
  }
  EXPECT_EQ(bool_text(true), "true");
  EXPECT_EQ(bool_text(false), "false");
}

TEST(ValueText, DurationsNeedAUnit) {
  struct Case {
    const char* text;
    std::int64_t ms;
  };
  for (const Case& c : {Case{"1500ms", 1500}, Case{"30s", 30'000}, Case{"5m", 300'000},
                        Case{"24h", 86'400'000}, Case{"7d", 604'800'000}, Case{"0s", 0},
                        Case{"0ms", 0}, Case{"007s", 7000}}) {
    milliseconds d{-1};
    EXPECT_EQ(read_duration(c.text, false, d), "") << c.text;
    EXPECT_EQ(d.count(), c.ms) << c.text;
  }
  milliseconds d{-1};
  EXPECT_EQ(read_duration("0", true, d), "");
  EXPECT_EQ(d.count(), 0);
  EXPECT_EQ(read_duration("0", false, d), "a duration needs a unit (ms, s, m, h or d), e.g. 0s");
  EXPECT_EQ(read_duration("30", true, d), "a duration needs a unit (ms, s, m, h or d), e.g. 30s");
  EXPECT_EQ(read_duration("1.5s", false, d), "not a whole number of units (1.5s is 1500ms)");
  EXPECT_EQ(read_duration("30sec", false, d), "unknown unit 'sec' (ms, s, m, h or d)");
  EXPECT_EQ(read_duration("30S", false, d), "unknown unit 'S' (ms, s, m, h or d)");
  EXPECT_EQ(read_duration("30 s", false, d), "unknown unit ' s' (ms, s, m, h or d)");
  EXPECT_EQ(read_duration("1h30m", false, d), "unknown unit 'h30m' (ms, s, m, h or d)");
  for (const char* bad : {"", "s", "-5s", "+5s", " 5s"}) {
    EXPECT_EQ(read_duration(bad, true, d).rfind("not a duration", 0), 0u) << bad;
  }
  EXPECT_EQ(read_duration("106751991167d", false, d), "");  // what 64-bit ms hold
  EXPECT_EQ(read_duration("106751991168d", false, d), "too long a duration");
  EXPECT_EQ(read_duration("99999999999999999999999ms", false, d), "too long a duration");
}

TEST(ValueText, DurationsAreWrittenInTheirLargestExactUnit) {
  EXPECT_EQ(duration_text(milliseconds(0), true), "0");
  EXPECT_EQ(duration_text(milliseconds(0), false), "0s");
  EXPECT_EQ(duration_text(milliseconds(1500), false), "1500ms");
  EXPECT_EQ(duration_text(milliseconds(30'000), false), "30s");
  EXPECT_EQ(duration_text(milliseconds(60'000), false), "1m");
  EXPECT_EQ(duration_text(milliseconds(90 * 60'000), false), "90m");
  EXPECT_EQ(duration_text(milliseconds(3'601'000), false), "3601s");
  EXPECT_EQ(duration_text(std::chrono::hours(24), false), "24h");  // not 1d
  EXPECT_EQ(duration_text(std::chrono::hours(36), false), "36h");
  EXPECT_EQ(duration_text(std::chrono::hours(48), false), "2d");
  EXPECT_EQ(duration_text(std::chrono::hours(24 * 30), false), "30d");
  EXPECT_EQ(duration_text(milliseconds(-5), false), "-5ms");
  for (const std::int64_t ms : {std::int64_t{1}, std::int64_t{999}, std::int64_t{1000},
                                std::int64_t{86'400'000}, std::int64_t{172'800'000},
                                std::numeric_limits<std::int64_t>::max()}) {
    milliseconds back{-1};
    EXPECT_EQ(read_duration(duration_text(milliseconds(ms), false), false, back), "") << ms;
    EXPECT_EQ(back.count(), ms);
  }
}

TEST(ValueText, ListsAreCommaSeparated) {
  std::vector<std::string> v{"old"};
  EXPECT_EQ(read_list("", v), "");
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(read_list("a", v), "");
  EXPECT_EQ(v, std::vector<std::string>{"a"});
  EXPECT_EQ(read_list(" a , b", v), "");
  EXPECT_EQ(v, (std::vector<std::string>{" a ", " b"}));  // nothing trimmed
  EXPECT_EQ(read_list("https://a.example/x?y=1,spiffe://b", v), "");
  EXPECT_EQ(v, (std::vector<std::string>{"https://a.example/x?y=1", "spiffe://b"}));
  for (const char* bad : {",", "a,", ",a", "a,,b"}) {
    std::vector<std::string> kept{"kept"};
    EXPECT_NE(read_list(bad, kept), "") << bad;
    EXPECT_EQ(kept, std::vector<std::string>{"kept"}) << "unchanged on error";
  }
  EXPECT_EQ(list_text({}), "");
  EXPECT_EQ(list_text({"a", "b c"}), "a,b c");
  EXPECT_EQ(list_problem({"a", "b"}), "");
  EXPECT_EQ(list_problem({"a", ""}), "has an empty entry");
  EXPECT_EQ(list_problem({"a,b"}), "has an entry with a comma ('a,b')");
}

}  // namespace
}  // namespace rotsync::config
