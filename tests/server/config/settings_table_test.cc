// The settings table against ServerConfig: one row per field, names,
// examples, and each row's bounds against what validate() accepts. Driven
// by the table, so a new row is covered without a new test.
#include "server/config/settings_table.h"

#include <gtest/gtest.h>

#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <set>
#include <string>
#include <utility>

namespace rotsync::config {
namespace {

// Empty when `text` is accepted for `s` by set() and by s's own bound in
// validate(); otherwise why not.
std::string verdict(const Setting& s, const std::string& text) {
  ServerConfig c;
  if (std::string problem = s.set(c, text); !problem.empty()) return "not read: " + problem;
  const std::optional<ConfigError> error = c.validate();
  if (!error) return "";
  // validate() checks every row before any check between settings, and
  // those name two settings or more: one of them failing means s's own
  // bound passed (max-pending-commands 1 is below the per-principal
  // default, a limit of its own).
  if (error->settings.size() > 1) return "";
  // A rejection must be about this setting, not a side effect on another.
  EXPECT_EQ(error->settings.front(), &s) << s.name << "=" << text << ": " << error->message;
  EXPECT_EQ(error->message.rfind(s.flag() + " ", 0), 0u) << s.name << "=" << text << ": "
                                                         << error->message;
  return error->message;
}

std::string real_text_of(double d) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, d);
  EXPECT_EQ(ec, std::errc());
  return std::string(buf, end);
}

std::string whole_text_of(double d) { return std::to_string(static_cast<long long>(d)); }
std::string ms_text(double ms) { return std::to_string(static_cast<long long>(ms)) + "ms"; }

// The number of fields of an aggregate: the most initializers it takes.
// Converts to anything; declared only, for unevaluated use.
struct AnyField {
  template <typename T>
  operator T() const;  // NOLINT(google-explicit-constructor)
};

template <typename T, typename... Fields>
constexpr std::size_t field_count() {
  if constexpr (requires { T{Fields{}..., AnyField{}}; }) {
    return field_count<T, Fields..., AnyField>();
  } else {
    return sizeof...(Fields);
  }
}

TEST(SettingsTable, EveryServerConfigFieldHasARow) {
  EXPECT_EQ(settings().size(), field_count<ServerConfig>());
}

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
    ASSERT_TRUE(s.set) << s.name;
    ASSERT_TRUE(s.get) << s.name;
    ASSERT_TRUE(s.check) << s.name;
    EXPECT_EQ(s.kind == ValueKind::kChoice, !s.choices.empty()) << s.name;
    EXPECT_EQ(s.kind == ValueKind::kDuration, s.resolution_ms > 0) << s.name;
    if (!s.zero_means.empty()) {
      EXPECT_EQ(s.kind, ValueKind::kDuration) << s.name;
      EXPECT_EQ(s.min, 0) << s.name;
    }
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
  EXPECT_EQ(find_setting("max-connection-age-grace")->env(),
            "ROTSYNC_MAX_CONNECTION_AGE_GRACE");
}

// --help prints a group's heading once, where the group starts.
TEST(SettingsTable, EachGroupIsOneRun) {
  std::set<std::string> finished;
  std::string current;
  for (const Setting& s : settings()) {
    if (s.group == current) continue;
    if (!current.empty()) finished.insert(current);
    EXPECT_EQ(finished.count(s.group), 0u) << s.group << " again at " << s.name;
    current = s.group;
  }
  for (const char* group : {"Server", "Authentication", "TLS", "Limits", "Per-client limits",
                            "HTTP/2 and connections", "Logging", "Metrics"}) {
    bool found = false;
    for (const Setting& s : settings()) found = found || s.group == group;
    EXPECT_TRUE(found) << group;
  }
}

TEST(SettingsTable, DefaultsAndExamplesAreValidAndDiffer) {
  EXPECT_FALSE(ServerConfig{}.validate().has_value());
  ServerConfig examples;
  for (const Setting& s : settings()) {
    SCOPED_TRACE(s.name);
    const std::string def = s.get(ServerConfig{});
    EXPECT_NE(s.example, def) << "the example must differ from the default";
    ServerConfig c;
    ASSERT_EQ(s.set(c, s.example), "");
    EXPECT_EQ(s.get(c), s.example) << "example is not in get()'s form";
    EXPECT_EQ(s.check(c), "") << "example out of its own bounds";
    ServerConfig back;
    ASSERT_EQ(s.set(back, def), "") << "get() output must read back";
    EXPECT_EQ(s.get(back), def);
    ASSERT_EQ(s.set(examples, s.example), "");
  }
  // All examples together: a valid configuration (TLS with client
  // certificates, tokens, --insecure, a loopback listen address).
  const std::optional<ConfigError> error = examples.validate();
  EXPECT_FALSE(error.has_value()) << error->message;
}

TEST(SettingsTable, NumericBoundsAreWhatValidateAccepts) {
  int numeric = 0;
  const double inf = std::numeric_limits<double>::infinity();
  for (const Setting& s : settings()) {
    SCOPED_TRACE(s.name);
    if (s.kind == ValueKind::kWhole) {
      ++numeric;
      EXPECT_EQ(verdict(s, whole_text_of(s.min)), "") << "min";
      EXPECT_EQ(verdict(s, whole_text_of(s.max)), "") << "max";
      EXPECT_NE(verdict(s, whole_text_of(s.min - 1)), "") << "min-1";
      EXPECT_NE(verdict(s, whole_text_of(s.max + 1)), "") << "max+1";
      EXPECT_NE(s.bounds.find(whole_text_of(s.min)), std::string::npos) << s.bounds;
      EXPECT_NE(s.bounds.find(whole_text_of(s.max)), std::string::npos) << s.bounds;
    } else if (s.kind == ValueKind::kReal) {
      ++numeric;
      EXPECT_EQ(verdict(s, real_text_of(s.min)), "") << "min";
      EXPECT_EQ(verdict(s, real_text_of(s.max)), "") << "max";
      EXPECT_NE(verdict(s, real_text_of(std::nextafter(s.min, -inf))), "");
      EXPECT_NE(verdict(s, real_text_of(std::nextafter(s.max, inf))), "");
      EXPECT_NE(verdict(s, "nan"), "");
      EXPECT_NE(verdict(s, "inf"), "");
      for (const double bound : {s.min, s.max}) {
        ServerConfig c;
        ASSERT_EQ(s.set(c, real_text_of(bound)), "");
        EXPECT_NE(s.bounds.find(s.get(c)), std::string::npos) << s.bounds;
      }
    } else if (s.kind == ValueKind::kDuration) {
      ++numeric;
      const auto step = static_cast<double>(s.resolution_ms);
      EXPECT_EQ(verdict(s, ms_text(s.min)), "") << "min";
      EXPECT_EQ(verdict(s, ms_text(s.max)), "") << "max";
      EXPECT_NE(verdict(s, ms_text(s.min - step)), "") << "min-step";
      EXPECT_NE(verdict(s, ms_text(s.max + step)), "") << "max+step";
      if (step > 1) {
        // Not rounded to the field's resolution: refused.
        EXPECT_NE(verdict(s, ms_text(s.min + 1)), "") << "min+1ms";
      }
      // Bounds in get()'s form: set to the bound, read back.
      for (const double bound : {s.min, s.max}) {
        ServerConfig c;
        ASSERT_EQ(s.set(c, ms_text(bound)), "");
        EXPECT_NE(s.bounds.find(s.get(c)), std::string::npos) << s.bounds;
      }
      // "0" without a unit only where 0 means off.
      EXPECT_EQ(verdict(s, "0") == "", !s.zero_means.empty()) << verdict(s, "0");
      if (!s.zero_means.empty()) {
        EXPECT_NE(s.bounds.find("0: " + s.zero_means), std::string::npos) << s.bounds;
      }
    } else {
      EXPECT_EQ(s.min, 0);
      EXPECT_EQ(s.max, 0);
    }
  }
  EXPECT_GE(numeric, 30);
}

TEST(SettingsTable, ChoicesAreExactlyTheirWords) {
  int choices = 0;
  for (const Setting& s : settings()) {
    if (s.kind != ValueKind::kChoice) continue;
    SCOPED_TRACE(s.name);
    ++choices;
    for (const std::string& word : s.choices) {
      EXPECT_EQ(verdict(s, word), "") << word;
      ServerConfig c;
      ASSERT_EQ(s.set(c, word), "");
      EXPECT_EQ(s.get(c), word);
      EXPECT_NE(s.bounds.find(word), std::string::npos) << s.bounds;
      std::string upper = word;
      for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      EXPECT_NE(verdict(s, upper), "") << upper;
    }
    EXPECT_NE(verdict(s, ""), "");
  }
  EXPECT_EQ(choices, 2);  // log-format, tls-client-auth
}

TEST(SettingsTable, BooleansAndLists) {
  int booleans = 0;
  int lists = 0;
  for (const Setting& s : settings()) {
    SCOPED_TRACE(s.name);
    ServerConfig c;
    if (s.kind == ValueKind::kBool) {
      ++booleans;
      for (const auto& [text, shown] : {std::pair{"true", "true"}, std::pair{"1", "true"},
                                        std::pair{"false", "false"}, std::pair{"0", "false"}}) {
        ASSERT_EQ(s.set(c, text), "") << text;
        EXPECT_EQ(s.get(c), shown);
      }
      for (const char* bad : {"", "yes", "TRUE", "2", " true"}) {
        EXPECT_NE(s.set(c, bad), "") << bad;
      }
    } else if (s.kind == ValueKind::kList) {
      ++lists;
      ASSERT_EQ(s.set(c, " a ,b"), "");
      EXPECT_EQ(s.get(c), " a ,b");  // nothing trimmed
      EXPECT_EQ(s.check(c), "");
      ASSERT_EQ(s.set(c, ""), "");
      EXPECT_EQ(s.get(c), "");
      for (const char* bad : {",", "a,", ",a", "a,,b"}) EXPECT_NE(s.set(c, bad), "") << bad;
    }
  }
  EXPECT_EQ(booleans, 1);  // insecure
  EXPECT_EQ(lists, 2);     // auth-issuers, auth-backend-principals
}

TEST(SettingsTable, WholeNumbersArePlainDecimal) {
  const Setting* s = find_setting("max-rooms");
  ASSERT_NE(s, nullptr);
  for (const char* bad : {"", "-1", "+5", " 5", "5 ", "0x10", "1e3", "1.0", "5k"}) {
    ServerConfig c;
    EXPECT_NE(s->set(c, bad), "") << "'" << bad << "'";
  }
  ServerConfig c;
  EXPECT_EQ(s->set(c, "99999999999999999999"), "out of range; it must be from 1 to 1000000");
  EXPECT_EQ(s->set(c, "010"), "");  // decimal, not octal
  EXPECT_EQ(c.max_rooms, 10u);
}

TEST(SettingsTable, ChoicesAndText) {
  const Setting* format = find_setting("log-format");
  ASSERT_NE(format, nullptr);
  ServerConfig c;
  EXPECT_EQ(format->set(c, "json"), "");
  EXPECT_EQ(c.log_format, LogFormat::kJson);
  EXPECT_EQ(format->set(c, "human"), "");
  EXPECT_EQ(c.log_format, LogFormat::kHuman);
  EXPECT_EQ(format->set(c, "JSON"), "not one of human, json");
  const Setting* auth = find_setting("tls-client-auth");
  ASSERT_NE(auth, nullptr);
  EXPECT_EQ(auth->set(c, "request"), "");
  EXPECT_EQ(c.tls_client_auth, TlsClientAuth::kRequest);
  EXPECT_EQ(auth->set(c, "require"), "");
  EXPECT_EQ(c.tls_client_auth, TlsClientAuth::kRequire);
  for (const char* level : {"trace", "debug", "info", "warn", "error", "critical", "off"}) {
    EXPECT_EQ(verdict(*find_setting("log-level"), level), "") << level;
  }
  EXPECT_NE(verdict(*find_setting("log-level"), "warning"), "");
  EXPECT_EQ(verdict(*find_setting("auth-audience"), std::string(128, 'a')), "");
  EXPECT_EQ(verdict(*find_setting("auth-audience"), std::string(129, 'a')),
            "--auth-audience is '" + std::string(129, 'a') + "'; it must be 1 to 128 bytes");
  EXPECT_NE(verdict(*find_setting("auth-audience"), ""), "");
}

TEST(SettingsTable, DurationsInTheirFieldsUnits) {
  ServerConfig c;
  EXPECT_EQ(find_setting("auth-max-ttl")->set(c, "2d"), "");
  EXPECT_EQ(c.auth_max_ttl, std::chrono::hours(48));
  EXPECT_EQ(find_setting("auth-max-ttl")->get(c), "2d");
  EXPECT_EQ(find_setting("auth-leeway")->set(c, "1500ms"), "not a whole number of seconds");
  EXPECT_EQ(find_setting("auth-leeway")->set(c, "2000ms"), "");
  EXPECT_EQ(c.auth_leeway, std::chrono::seconds(2));
  EXPECT_EQ(find_setting("auth-leeway")->get(ServerConfig{}), "30s");
  EXPECT_EQ(find_setting("auth-max-ttl")->get(ServerConfig{}), "24h");
  EXPECT_EQ(find_setting("keepalive-time")->get(ServerConfig{}), "1m");
  EXPECT_EQ(find_setting("max-connection-idle")->get(ServerConfig{}), "0");
  EXPECT_EQ(find_setting("limit-stream-throttle")->set(c, "1500ms"), "");
  EXPECT_EQ(c.limit_stream_throttle, std::chrono::milliseconds(1500));
  EXPECT_EQ(find_setting("limit-stream-throttle")->get(c), "1500ms");
  EXPECT_EQ(find_setting("auth-leeway")->bounds, "from 0s to 5m");
  EXPECT_EQ(find_setting("auth-reload-interval")->bounds, "from 0 to 1h; 0: only on SIGHUP");
}

}  // namespace
}  // namespace rotsync::config
