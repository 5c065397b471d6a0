#include "server/rotsyncd/settings.h"

#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace rotsync::rotsyncd {
namespace {

using config::ServerConfig;

// Whole numbers are plain decimal: no sign, no base prefix, no spaces (CLI11
// and strtoul would read "010" as 8 and "-1" as 4294967295).
template <typename T>
bool parse_whole(std::string_view text, T& out) {
  if (text.empty()) return false;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') return false;
  const auto [end, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && end == last;
}

bool parse_real(std::string_view text, double& out) {
  if (text.empty() || text.front() == '+') return false;
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(text.data(), last, out);
  return ec == std::errc() && end == last;
}

std::string real_text(double value) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  return ec == std::errc() ? std::string(buf, end) : std::to_string(value);
}

std::string whole_text(double value) {
  return std::to_string(static_cast<long long>(value));
}

std::string range(double min, double max, std::string_view unit, bool whole) {
  std::string s = "from " + (whole ? whole_text(min) : real_text(min)) + " to " +
                  (whole ? whole_text(max) : real_text(max));
  if (!unit.empty()) s += " (" + std::string(unit) + ")";
  return s;
}

template <std::uint32_t ServerConfig::*Field>
Setting whole(std::string name, std::string group, std::string value_name,
              std::string help, std::uint32_t min, std::uint32_t max,
              std::string example, std::string_view unit = "") {
  Setting s;
  s.name = std::move(name);
  s.group = std::move(group);
  s.value_name = std::move(value_name);
  s.help = std::move(help);
  s.kind = ValueKind::kWhole;
  s.min = min;
  s.max = max;
  s.bounds = range(min, max, unit, true);
  s.example = std::move(example);
  s.set = [](ServerConfig& c, std::string_view text) {
    return parse_whole(text, c.*Field);
  };
  s.get = [](const ServerConfig& c) { return std::to_string(c.*Field); };
  return s;
}

template <std::string ServerConfig::*Field>
Setting text(std::string name, std::string group, std::string value_name,
             std::string help, std::string bounds, std::string example) {
  Setting s;
  s.name = std::move(name);
  s.group = std::move(group);
  s.value_name = std::move(value_name);
  s.help = std::move(help);
  s.kind = ValueKind::kText;
  s.bounds = std::move(bounds);
  s.example = std::move(example);
  s.set = [](ServerConfig& c, std::string_view t) {
    c.*Field = std::string(t);
    return true;
  };
  s.get = [](const ServerConfig& c) { return c.*Field; };
  return s;
}

std::vector<Setting> make_table() {
  std::vector<Setting> t;

  t.push_back(text<&ServerConfig::listen>(
      "listen", "Server", "HOST:PORT",
      "gRPC listen address (0.0.0.0:50051 to listen beyond this machine).",
      "host:port; port 0 to 65535, IPv6 hosts in brackets", "0.0.0.0:50051"));
  {
    Setting s;
    s.name = "tick-hz";
    s.group = "Server";
    s.value_name = "HZ";
    s.help = "Default tick rate of new rooms.";
    s.kind = ValueKind::kReal;
    s.min = config::kMinTickHz;
    s.max = config::kMaxTickHz;
    s.bounds = range(s.min, s.max, "hertz", false);
    s.example = "120";
    s.set = [](ServerConfig& c, std::string_view v) { return parse_real(v, c.tick_hz); };
    s.get = [](const ServerConfig& c) { return real_text(c.tick_hz); };
    t.push_back(std::move(s));
  }
  t.push_back(whole<&ServerConfig::tick_threads>(
      "tick-threads", "Server", "N", "Tick threads rooms are spread over; 0: one per core.",
      0, 256, "0"));
  {
    Setting s;
    s.name = "shutdown-grace-ms";
    s.group = "Server";
    s.value_name = "MS";
    s.help = "On SIGTERM/SIGINT, how long open streams get to end before exit.";
    s.kind = ValueKind::kWhole;
    s.min = 0;
    s.max = 600'000;
    s.bounds = range(s.min, s.max, "milliseconds", true);
    s.example = "1500";
    s.set = [](ServerConfig& c, std::string_view v) {
      std::int64_t ms = 0;
      if (!parse_whole(v, ms)) return false;
      c.shutdown_grace = std::chrono::milliseconds(ms);
      return true;
    };
    s.get = [](const ServerConfig& c) { return std::to_string(c.shutdown_grace.count()); };
    t.push_back(std::move(s));
  }
  t.push_back(text<&ServerConfig::demo_room>(
      "demo-room", "Server", "ID",
      "Create a room of turning objects with this id at start, to try clients "
      "without a producer; empty: none.",
      "a room id of at most --max-id-bytes bytes, no control characters; or empty",
      "demo"));

  t.push_back(whole<&ServerConfig::max_rooms>(
      "max-rooms", "Limits", "N", "Rooms the server holds at once.", 1, 1'000'000, "50"));
  t.push_back(whole<&ServerConfig::max_objects_per_room>(
      "max-objects-per-room", "Limits", "N", "Objects one room holds.", 1, 10'000'000, "5000"));
  t.push_back(whole<&ServerConfig::max_streams>(
      "max-streams", "Limits", "N",
      "Open streams (Subscribe, Sync and PushTargets together).", 1, 1'000'000, "500"));
  t.push_back(whole<&ServerConfig::max_message_bytes>(
      "max-message-bytes", "Limits", "BYTES", "Largest request message accepted.", 1024,
      1u << 30, "1048576", "bytes"));
  t.push_back(whole<&ServerConfig::max_id_bytes>(
      "max-id-bytes", "Limits", "BYTES", "Longest room id, object id or owner.", 1, 4096,
      "64", "bytes"));
  t.push_back(whole<&ServerConfig::max_batch_targets>(
      "max-batch-targets", "Limits", "N",
      "Targets in one BatchSetTargets request or PushTargets message.", 1, 10'000'000,
      "1000"));
  t.push_back(whole<&ServerConfig::max_queued_frames>(
      "max-queued-frames", "Limits", "N",
      "Frames a slow subscriber may have queued before it gets one coalesced frame "
      "instead.",
      1, 64, "16"));
  t.push_back(whole<&ServerConfig::idle_frame_interval_ms>(
      "idle-frame-interval-ms", "Limits", "MS",
      "An idle subscriber (nothing it watches changed) gets an empty frame at most this "
      "often, as a heartbeat; 0: every tick.",
      0, 3'600'000, "250", "milliseconds"));

  t.push_back(text<&ServerConfig::log_level>(
      "log-level", "Logging", "LEVEL", "Least severe log level written.",
      "one of trace, debug, info, warn, error, critical, off", "debug"));
  {
    Setting s;
    s.name = "log-format";
    s.group = "Logging";
    s.value_name = "FORMAT";
    s.help = "Log lines: human (timestamp, level, message) or json (one object a line).";
    s.kind = ValueKind::kChoice;
    s.bounds = "one of human, json";
    s.example = "json";
    s.set = [](ServerConfig& c, std::string_view v) {
      if (v == "human") {
        c.log_format = config::LogFormat::kHuman;
      } else if (v == "json") {
        c.log_format = config::LogFormat::kJson;
      } else {
        return false;
      }
      return true;
    };
    s.get = [](const ServerConfig& c) {
      return std::string(c.log_format == config::LogFormat::kJson ? "json" : "human");
    };
    t.push_back(std::move(s));
  }

  t.push_back(text<&ServerConfig::metrics_listen>(
      "metrics-listen", "Metrics", "HOST:PORT",
      "Prometheus metrics address, served at http://HOST:PORT/metrics; empty: no "
      "metrics.",
      "host:port or empty; port 0 to 65535, IPv6 hosts in brackets", ""));
  return t;
}

}  // namespace

std::string Setting::env() const {
  std::string e = "ROTSYNC_";
  for (const char c : name) {
    e += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return e;
}

std::span<const Setting> settings() {
  static const std::vector<Setting> table = make_table();
  return table;
}

const Setting* find_setting(std::string_view name) {
  for (const Setting& s : settings()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace rotsync::rotsyncd
