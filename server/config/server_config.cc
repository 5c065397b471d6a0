#include "server/config/server_config.h"

#include <charconv>
#include <cmath>
#include <string>

namespace rotsync::config {
namespace {

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// The shortest text that reads back as `value` ("500", "0.5", "nan").
std::string number(double value) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  return ec == std::errc() ? std::string(buf, end) : std::to_string(value);
}

absl::Status out_of_range(const std::string& setting, const std::string& value,
                          const std::string& bounds) {
  return absl::InvalidArgumentError(setting + " is " + value + "; it must be " +
                                    bounds);
}

template <typename T>
absl::Status check_range(T value, T lo, T hi, const std::string& setting) {
  if (value < lo || value > hi) {
    return out_of_range(setting, std::to_string(value),
                        "from " + std::to_string(lo) + " to " + std::to_string(hi));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status check_host_port(const std::string& value, const std::string& setting,
                             bool allow_empty) {
  if (value.empty()) {
    if (allow_empty) return absl::OkStatus();
    return absl::InvalidArgumentError(setting + " must not be empty (host:port)");
  }
  const auto colon = value.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    return absl::InvalidArgumentError(setting + " is " + quoted(value) +
                                      "; expected host:port, e.g. 127.0.0.1:50051");
  }
  const std::string host = value.substr(0, colon);
  const std::string port = value.substr(colon + 1);
  if (host.front() == '[' ? host.back() != ']' : host.find(':') != std::string::npos) {
    return absl::InvalidArgumentError(setting + " is " + quoted(value) +
                                      "; an IPv6 host goes in brackets, e.g. [::1]:50051");
  }
  unsigned n = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), n);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || n > 65535) {
    return absl::InvalidArgumentError(setting + " is " + quoted(value) + "; the port " +
                                      quoted(port) + " is not a number from 0 to 65535");
  }
  return absl::OkStatus();
}

absl::Status ServerConfig::validate() const {
  if (auto s = check_host_port(listen, "--listen", false); !s.ok()) return s;
  if (!std::isfinite(tick_hz) || tick_hz < kMinTickHz || tick_hz > kMaxTickHz) {
    return out_of_range("--tick-hz", number(tick_hz), "from 1 to 240 (hertz)");
  }
  if (auto s = check_range<std::uint32_t>(max_rooms, 1, 1'000'000, "--max-rooms"); !s.ok()) return s;
  if (auto s = check_range<std::uint32_t>(max_objects_per_room, 1, 10'000'000,
                                          "--max-objects-per-room");
      !s.ok()) {
    return s;
  }
  if (auto s = check_range<std::uint32_t>(max_streams, 1, 1'000'000, "--max-streams"); !s.ok()) return s;
  if (auto s = check_range<std::uint32_t>(max_message_bytes, 1024, 1u << 30,
                                          "--max-message-bytes");
      !s.ok()) {
    return s;
  }
  if (auto s = check_range<std::uint32_t>(max_id_bytes, 1, 4096, "--max-id-bytes"); !s.ok()) return s;
  if (auto s = check_range<std::uint32_t>(max_batch_targets, 1, 10'000'000,
                                          "--max-batch-targets");
      !s.ok()) {
    return s;
  }
  if (auto s = check_range<std::uint32_t>(max_queued_frames, 1, 64, "--max-queued-frames"); !s.ok()) return s;
  if (auto s = check_range<std::uint32_t>(idle_frame_interval_ms, 0, 3'600'000,
                                          "--idle-frame-interval-ms");
      !s.ok()) {
    return s;
  }
  static const char* const kLevels[] = {"trace", "debug", "info", "warn",
                                        "error", "critical", "off"};
  bool level_ok = false;
  for (const char* l : kLevels) level_ok = level_ok || log_level == l;
  if (!level_ok) {
    return absl::InvalidArgumentError(
        "--log-level is " + quoted(log_level) +
        "; it must be one of trace, debug, info, warn, error, critical, off");
  }
  if (auto s = check_host_port(metrics_listen, "--metrics-listen", true); !s.ok()) return s;
  if (shutdown_grace.count() < 0 || shutdown_grace > std::chrono::minutes(10)) {
    return out_of_range("--shutdown-grace-ms", std::to_string(shutdown_grace.count()),
                        "from 0 to 600000 (milliseconds)");
  }
  if (auto s = check_range<std::uint32_t>(tick_threads, 0, 256, "--tick-threads"); !s.ok()) return s;
  if (demo_room.size() > max_id_bytes) {
    return out_of_range("--demo-room", quoted(demo_room),
                        "at most --max-id-bytes (" + std::to_string(max_id_bytes) + ") bytes");
  }
  for (const unsigned char c : demo_room) {
    if (c < 0x20 || c == 0x7f) {
      return absl::InvalidArgumentError("--demo-room must not contain control characters");
    }
  }
  return absl::OkStatus();
}

}  // namespace rotsync::config
