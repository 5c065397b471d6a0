#include "server/config/server_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "server/config/settings_table.h"

namespace rotsync::config {
namespace {

// The message, or "" when valid.
std::string rejected(const ServerConfig& c) {
  const std::optional<ConfigError> e = c.validate();
  if (!e) return "";
  EXPECT_FALSE(e->settings.empty()) << e->message;
  return e->message;
}

// The names of the settings the error is about, or {} when valid.
std::vector<std::string> named(const ServerConfig& c) {
  const std::optional<ConfigError> e = c.validate();
  std::vector<std::string> names;
  if (e) {
    for (const Setting* s : e->settings) names.push_back(s->name);
  }
  return names;
}

using Names = std::vector<std::string>;

TEST(ServerConfig, DefaultsAreValid) { EXPECT_EQ(rejected(ServerConfig{}), ""); }

TEST(ServerConfig, TickRateBounds) {
  ServerConfig c;
  for (double ok : {1.0, 60.0, 240.0}) {
    c.tick_hz = ok;
    EXPECT_EQ(rejected(c), "") << ok;
  }
  for (double bad : {0.0, 0.5, 240.5, -60.0, std::nan(""), double{INFINITY}}) {
    c.tick_hz = bad;
    const std::string m = rejected(c);
    EXPECT_NE(m.find("--tick-hz"), std::string::npos) << bad << ": " << m;
    EXPECT_NE(m.find("240"), std::string::npos) << m;
  }
  c.tick_hz = 500;
  EXPECT_EQ(rejected(c), "--tick-hz is 500; it must be from 1 to 240 (hertz)");
}

TEST(ServerConfig, ReportsTheSettingAtFault) {
  ServerConfig c;
  c.max_queued_frames = 0;
  const std::optional<ConfigError> e = c.validate();
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->settings.size(), 1u);
  EXPECT_EQ(e->settings.front(), find_setting("max-queued-frames"));
  EXPECT_EQ(e->message, "--max-queued-frames is 0; it must be from 1 to 64");
}

TEST(ServerConfig, ListenAddresses) {
  ServerConfig c;
  for (const char* ok : {"127.0.0.1:50051", "0.0.0.0:0", "[::1]:50051", "localhost:1"}) {
    c.listen = ok;
    EXPECT_EQ(rejected(c), "") << ok;
  }
  for (const char* bad : {"", "127.0.0.1", ":50051", "127.0.0.1:70000", "::1:50051",
                          "host:port", "127.0.0.1:-1"}) {
    c.listen = bad;
    EXPECT_EQ(named(c), Names{"listen"}) << bad << ": " << rejected(c);
  }
  c = ServerConfig{};
  c.metrics_listen = "";
  EXPECT_EQ(rejected(c), "");  // metrics off
  c.metrics_listen = "nope";
  EXPECT_NE(rejected(c).find("--metrics-listen"), std::string::npos);
}

TEST(ServerConfig, LimitsAndLogging) {
  ServerConfig c;
  c.max_rooms = 0;
  EXPECT_NE(rejected(c).find("--max-rooms"), std::string::npos);
  c = ServerConfig{};
  c.max_message_bytes = 10;
  EXPECT_NE(rejected(c).find("--max-message-bytes"), std::string::npos);
  c = ServerConfig{};
  c.log_level = "verbose";
  const std::string m = rejected(c);
  EXPECT_NE(m.find("--log-level"), std::string::npos);
  EXPECT_NE(m.find("'verbose'"), std::string::npos);
  c = ServerConfig{};
  c.shutdown_grace = std::chrono::milliseconds(-1);
  EXPECT_NE(rejected(c).find("--shutdown-grace-ms"), std::string::npos);
}

// --- checks between settings ----------------------------------------------------

TEST(CrossChecks, DemoRoomFitsTheIdLimit) {
  ServerConfig c;
  c.demo_room = "abcde";
  c.max_id_bytes = 4;
  EXPECT_EQ(rejected(c), "--demo-room is 'abcde'; it must be at most --max-id-bytes (4) bytes");
  EXPECT_EQ(named(c), (Names{"demo-room", "max-id-bytes"}));
  c.max_id_bytes = 5;
  EXPECT_EQ(rejected(c), "");
}

}  // namespace
}  // namespace rotsync::config
