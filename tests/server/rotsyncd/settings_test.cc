// The settings table against config::ServerConfig: names, examples, and the
// bounds --help states against the bounds validate() enforces.
#include "server/rotsyncd/settings.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "tests/server/rotsyncd/test_support.h"

namespace rotsync::rotsyncd {
namespace {

using config::ServerConfig;

// Empty when `text` is accepted for `s` (read and validated); otherwise why not.
std::string verdict(const Setting& s, const std::string& text) {
  ServerConfig c;
  if (!s.set(c, text)) return "not read";
  const absl::Status status = c.validate();
  if (status.ok()) return "";
  const std::string message(status.message());
  // A rejection must be about this setting, not a side effect on another.
  EXPECT_EQ(message.rfind(s.flag() + " ", 0), 0u) << s.name << "=" << text << ": " << message;
  return message;
}

std::string real_text(double d) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, d);
  EXPECT_EQ(ec, std::errc());
  return std::string(buf, end);
}

std::string whole_text(double d) { return std::to_string(static_cast<long long>(d)); }

TEST(SettingsTable, NamesAreUniqueAndWellFormed) {
  std::set<std::string> names;
  std::set<std::string> envs;
  for (const Setting& s : settings()) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_TRUE(envs.insert(s.env()).second) << s.env();
    for (const char c : s.name) {
      EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-') << s.name;
    }
    // The words the command line and the environment keep for themselves.
    EXPECT_NE(s.name, "config");
    EXPECT_NE(s.name, "help");
    EXPECT_NE(s.name, "print-config");
    EXPECT_FALSE(s.group.empty() || s.value_name.empty() || s.help.empty() ||
                 s.bounds.empty())
        << s.name;
    ASSERT_NE(s.set, nullptr) << s.name;
    ASSERT_NE(s.get, nullptr) << s.name;
    EXPECT_EQ(find_setting(s.name), &s);
  }
  EXPECT_EQ(find_setting("no-such-setting"), nullptr);
  EXPECT_EQ(find_setting("tick_hz"), nullptr);
}

TEST(SettingsTable, FlagAndEnvironmentNames) {
  const Setting* s = find_setting("max-objects-per-room");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->flag(), "--max-objects-per-room");
  EXPECT_EQ(s->env(), "ROTSYNC_MAX_OBJECTS_PER_ROOM");
}

TEST(SettingsTable, EveryServerConfigFieldHasARow) {
  // One row per field: if a field is added without a row, this count (kept
  // next to ServerConfig's field list by hand) is the reminder.
  EXPECT_EQ(settings().size(), 16u);
}

TEST(SettingsTable, DefaultsAndExamplesAreValidAndDiffer) {
  EXPECT_TRUE(ServerConfig{}.validate().ok());
  for (const Setting& s : settings()) {
    const std::string def = s.get(ServerConfig{});
    EXPECT_NE(s.example, def) << s.name << ": the example must differ from the default";
    EXPECT_EQ(verdict(s, s.example), "") << s.name;
    EXPECT_EQ(verdict(s, def), "") << s.name;  // get() output reads back
    ServerConfig c;
    ASSERT_TRUE(s.set(c, s.example));
    EXPECT_EQ(s.get(c), s.example) << s.name << ": example is not in get()'s form";
  }
}

TEST(SettingsTable, NumericBoundsAreWhatValidateAccepts) {
  int numeric = 0;
  for (const Setting& s : settings()) {
    if (s.kind == ValueKind::kWhole) {
      ++numeric;
      EXPECT_EQ(verdict(s, whole_text(s.min)), "") << s.name << " min";
      EXPECT_EQ(verdict(s, whole_text(s.max)), "") << s.name << " max";
      EXPECT_NE(verdict(s, whole_text(s.min - 1)), "") << s.name << " min-1";
      EXPECT_NE(verdict(s, whole_text(s.max + 1)), "") << s.name << " max+1";
      EXPECT_NE(s.bounds.find(whole_text(s.min)), std::string::npos) << s.bounds;
      EXPECT_NE(s.bounds.find(whole_text(s.max)), std::string::npos) << s.bounds;
    } else if (s.kind == ValueKind::kReal) {
      ++numeric;
      const double inf = std::numeric_limits<double>::infinity();
      EXPECT_EQ(verdict(s, real_text(s.min)), "") << s.name << " min";
      EXPECT_EQ(verdict(s, real_text(s.max)), "") << s.name << " max";
      EXPECT_NE(verdict(s, real_text(std::nextafter(s.min, -inf))), "") << s.name;
      EXPECT_NE(verdict(s, real_text(std::nextafter(s.max, inf))), "") << s.name;
      EXPECT_NE(verdict(s, "nan"), "") << s.name;
      EXPECT_NE(verdict(s, "inf"), "") << s.name;
      EXPECT_NE(s.bounds.find(real_text(s.min)), std::string::npos) << s.bounds;
      EXPECT_NE(s.bounds.find(real_text(s.max)), std::string::npos) << s.bounds;
    } else {
      EXPECT_EQ(s.min, 0) << s.name;
      EXPECT_EQ(s.max, 0) << s.name;
    }
  }
  EXPECT_GE(numeric, 10);
}

TEST(SettingsTable, WholeNumbersArePlainDecimal) {
  const Setting* s = find_setting("max-rooms");
  ASSERT_NE(s, nullptr);
  for (const char* bad : {"", "-1", "+5", " 5", "5 ", "0x10", "1e3", "1.0", "5k",
                          "99999999999999999999"}) {
    ServerConfig c;
    EXPECT_FALSE(s->set(c, bad)) << "'" << bad << "'";
  }
  ServerConfig c;
  EXPECT_TRUE(s->set(c, "010"));  // decimal, not octal
  EXPECT_EQ(c.max_rooms, 10u);
}

TEST(SettingsTable, ChoicesAndText) {
  const Setting* format = find_setting("log-format");
  ASSERT_NE(format, nullptr);
  ServerConfig c;
  EXPECT_TRUE(format->set(c, "json"));
  EXPECT_EQ(c.log_format, config::LogFormat::kJson);
  EXPECT_TRUE(format->set(c, "human"));
  EXPECT_EQ(c.log_format, config::LogFormat::kHuman);
  EXPECT_FALSE(format->set(c, "JSON"));
  EXPECT_FALSE(format->set(c, ""));
  for (const char* level : {"trace", "debug", "info", "warn", "error", "critical", "off"}) {
    EXPECT_EQ(verdict(*find_setting("log-level"), level), "") << level;
  }
  EXPECT_NE(verdict(*find_setting("log-level"), "warning"), "");
}

}  // namespace
}  // namespace rotsync::rotsyncd
