#include "server/config/server_config.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rotsync::config {
namespace {

// The setting named in the message, or "" when valid.
std::string rejected(const ServerConfig& c) {
  const absl::Status s = c.validate();
  if (s.ok()) return "";
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  return std::string(s.message());
}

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
    const std::string m = rejected(c);
    EXPECT_NE(m.find("--listen"), std::string::npos) << bad << ": " << m;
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

}  // namespace
}  // namespace rotsync::config
