#include "server/config/settings_table.h"

#include <cctype>
#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/config/host_port.h"
#include "server/config/value_text.h"

namespace rotsync::config {
namespace {

using std::chrono::milliseconds;

// What every row has besides its kind.
struct About {
  std::string name;
  std::string group;
  std::string value_name;
  std::string help;
  std::string example;
};

Setting from(About about, ValueKind kind) {
  Setting s;
  s.name = std::move(about.name);
  s.group = std::move(about.group);
  s.value_name = std::move(about.value_name);
  s.help = std::move(about.help);
  s.example = std::move(about.example);
  s.kind = kind;
  return s;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string with_unit(std::string bounds, std::string_view unit) {
  if (!unit.empty()) bounds += " (" + std::string(unit) + ")";
  return bounds;
}

Setting whole(About about, std::uint32_t ServerConfig::*field, std::uint32_t min,
              std::uint32_t max, std::string_view unit = "") {
  Setting s = from(std::move(about), ValueKind::kWhole);
  s.min = min;
  s.max = max;
  s.bounds = with_unit("from " + whole_text(min) + " to " + whole_text(max), unit);
  s.set = [field, bounds = s.bounds](ServerConfig& c, std::string_view text) -> std::string {
    std::uint64_t v = 0;
    if (std::string problem = read_whole(text, v); !problem.empty()) return problem;
    if (v > std::numeric_limits<std::uint32_t>::max()) return "out of range; it must be " + bounds;
    c.*field = static_cast<std::uint32_t>(v);
    return "";
  };
  s.get = [field](const ServerConfig& c) { return whole_text(c.*field); };
  s.check = [field, flag = s.flag(), bounds = s.bounds, min, max](const ServerConfig& c) {
    const std::uint32_t v = c.*field;
    if (v >= min && v <= max) return std::string();
    return flag + " is " + whole_text(v) + "; it must be " + bounds;
  };
  return s;
}

Setting real(About about, double ServerConfig::*field, double min, double max,
             std::string_view unit) {
  Setting s = from(std::move(about), ValueKind::kReal);
  s.min = min;
  s.max = max;
  s.bounds = with_unit("from " + real_text(min) + " to " + real_text(max), unit);
  s.set = [field](ServerConfig& c, std::string_view text) { return read_real(text, c.*field); };
  s.get = [field](const ServerConfig& c) { return real_text(c.*field); };
  s.check = [field, flag = s.flag(), bounds = s.bounds, min, max](const ServerConfig& c) {
    const double v = c.*field;
    if (v >= min && v <= max) return std::string();  // false for NaN
    return flag + " is " + real_text(v) + "; it must be " + bounds;
  };
  return s;
}

template <typename Duration>
Setting duration(About about, Duration ServerConfig::*field, milliseconds min,
                 milliseconds max, std::string zero_means = "") {
  Setting s = from(std::move(about), ValueKind::kDuration);
  const bool bare_zero = !zero_means.empty();
  s.min = static_cast<double>(min.count());
  s.max = static_cast<double>(max.count());
  s.resolution_ms = std::chrono::duration_cast<milliseconds>(Duration(1)).count();
  s.zero_means = std::move(zero_means);
  s.bounds = "from " + duration_text(min, bare_zero) + " to " + duration_text(max, bare_zero);
  if (bare_zero) s.bounds += "; 0: " + s.zero_means;
  s.set = [field, bare_zero, step = s.resolution_ms](ServerConfig& c,
                                                     std::string_view text) -> std::string {
    milliseconds ms{0};
    if (std::string problem = read_duration(text, bare_zero, ms); !problem.empty()) {
      return problem;
    }
    if (ms.count() % step != 0) return "not a whole number of seconds";
    c.*field = std::chrono::duration_cast<Duration>(ms);
    return "";
  };
  s.get = [field, bare_zero](const ServerConfig& c) {
    return duration_text(std::chrono::duration_cast<milliseconds>(c.*field), bare_zero);
  };
  s.check = [field, flag = s.flag(), bounds = s.bounds, min, max,
             bare_zero](const ServerConfig& c) {
    const auto v = std::chrono::duration_cast<milliseconds>(c.*field);
    if (v >= min && v <= max) return std::string();
    return flag + " is " + duration_text(v, bare_zero) + "; it must be " + bounds;
  };
  return s;
}

// Text judged by `check` alone (set() takes anything).
Setting text(About about, std::string ServerConfig::*field, std::string bounds,
             std::function<std::string(const ServerConfig&)> check = nullptr) {
  Setting s = from(std::move(about), ValueKind::kText);
  s.bounds = std::move(bounds);
  s.set = [field](ServerConfig& c, std::string_view t) {
    c.*field = std::string(t);
    return std::string();
  };
  s.get = [field](const ServerConfig& c) { return c.*field; };
  s.check = check ? std::move(check) : [](const ServerConfig&) { return std::string(); };
  return s;
}

std::string one_of(const std::vector<std::string>& words) {
  std::string s = "one of ";
  for (std::size_t i = 0; i < words.size(); ++i) s += (i > 0 ? ", " : "") + words[i];
  return s;
}

template <typename Enum>
Setting choice(About about, Enum ServerConfig::*field,
               std::vector<std::pair<std::string, Enum>> words) {
  Setting s = from(std::move(about), ValueKind::kChoice);
  for (const auto& w : words) s.choices.push_back(w.first);
  s.bounds = one_of(s.choices);
  s.set = [field, words, bounds = s.bounds](ServerConfig& c, std::string_view t) {
    for (const auto& [word, value] : words) {
      if (t == word) {
        c.*field = value;
        return std::string();
      }
    }
    return "not " + bounds;
  };
  s.get = [field, words](const ServerConfig& c) {
    for (const auto& [word, value] : words) {
      if (c.*field == value) return word;
    }
    return std::to_string(static_cast<long long>(c.*field));
  };
  s.check = [field, words, flag = s.flag(), bounds = s.bounds](const ServerConfig& c) {
    for (const auto& w : words) {
      if (c.*field == w.second) return std::string();
    }
    return flag + " is " + std::to_string(static_cast<long long>(c.*field)) +
           "; it must be " + bounds;
  };
  return s;
}

std::vector<Setting> make_table() {
  using C = ServerConfig;
  using std::chrono::hours;
  using std::chrono::minutes;
  using std::chrono::seconds;
  std::vector<Setting> t;
  const auto add = [&t](Setting s) { t.push_back(std::move(s)); };

  // --- Server ----------------------------------------------------------------
  add(text({"listen", "Server", "HOST:PORT",
            "gRPC listen address (0.0.0.0:50051 to listen beyond this machine).",
            "0.0.0.0:50051"},
           &C::listen, "host:port; port 0 to 65535, IPv6 hosts in brackets",
           [](const C& c) { return host_port_problem(c.listen, "--listen", false); }));
  add(real({"tick-hz", "Server", "HZ", "Default tick rate of new rooms.", "120"}, &C::tick_hz,
           kMinTickHz, kMaxTickHz, "hertz"));
  add(whole({"tick-threads", "Server", "N",
             "Tick threads rooms are spread over; 0: one per core.", "0"},
            &C::tick_threads, 0, 256));
  {
    // A whole number of milliseconds (its name says so), kept for
    // compatibility rather than made a duration.
    Setting s = from({"shutdown-grace-ms", "Server", "MS",
                      "On SIGTERM/SIGINT, how long open streams get to end before exit.",
                      "1500"},
                     ValueKind::kWhole);
    s.min = 0;
    s.max = 600'000;
    s.bounds = "from 0 to 600000 (milliseconds)";
    s.set = [bounds = s.bounds](C& c, std::string_view v) -> std::string {
      std::uint64_t ms = 0;
      if (std::string problem = read_whole(v, ms); !problem.empty()) return problem;
      if (ms > std::numeric_limits<std::uint32_t>::max()) return "out of range; it must be " + bounds;
      c.shutdown_grace = milliseconds(static_cast<std::int64_t>(ms));
      return "";
    };
    s.get = [](const C& c) { return std::to_string(c.shutdown_grace.count()); };
    s.check = [bounds = s.bounds](const C& c) {
      if (c.shutdown_grace.count() >= 0 && c.shutdown_grace <= minutes(10)) return std::string();
      return "--shutdown-grace-ms is " + std::to_string(c.shutdown_grace.count()) +
             "; it must be " + bounds;
    };
    add(std::move(s));
  }
  add(text({"demo-room", "Server", "ID",
            "Create a room of turning objects with this id at start, to try clients "
            "without a producer; empty: none.",
            "demo"},
           &C::demo_room,
           "a room id of at most --max-id-bytes bytes, no control characters; or empty",
           [](const C& c) {
             for (const unsigned char ch : c.demo_room) {
               if (ch < 0x20 || ch == 0x7f) {
                 return std::string("--demo-room must not contain control characters");
               }
             }
             return std::string();
           }));

  // --- Limits -------------------------------------------------------------------
  add(whole({"max-rooms", "Limits", "N", "Rooms the server holds at once.", "50"},
            &C::max_rooms, 1, 1'000'000));
  add(whole({"max-objects-per-room", "Limits", "N", "Objects one room holds.", "5000"},
            &C::max_objects_per_room, 1, 10'000'000));
  add(whole({"max-streams", "Limits", "N",
             "Open streams (Subscribe, Sync and PushTargets together).", "500"},
            &C::max_streams, 1, 1'000'000));
  add(whole({"max-message-bytes", "Limits", "BYTES", "Largest request message accepted.",
             "1048576"},
            &C::max_message_bytes, 1024, 1u << 30, "bytes"));
  add(whole({"max-id-bytes", "Limits", "BYTES", "Longest room id, object id or owner.", "64"},
            &C::max_id_bytes, 1, 4096, "bytes"));
  add(whole({"max-batch-targets", "Limits", "N",
             "Targets in one BatchSetTargets request or PushTargets message.", "1000"},
            &C::max_batch_targets, 1, 10'000'000));
  add(whole({"max-queued-frames", "Limits", "N",
             "Frames a slow subscriber may have queued before it gets one coalesced frame "
             "instead.",
             "16"},
            &C::max_queued_frames, 1, 64));
  add(whole({"idle-frame-interval-ms", "Limits", "MS",
             "An idle subscriber (nothing it watches changed) gets an empty frame at most "
             "this often, as a heartbeat; 0: every tick.",
             "250"},
            &C::idle_frame_interval_ms, 0, 3'600'000, "milliseconds"));
  // --- Logging ------------------------------------------------------------------
  add(text({"log-level", "Logging", "LEVEL", "Least severe log level written.", "debug"},
           &C::log_level, "one of trace, debug, info, warn, error, critical, off",
           [](const C& c) {
             // Text, not a choice: the field is the spdlog level's name.
             for (const char* level : {"trace", "debug", "info", "warn", "error", "critical",
                                       "off"}) {
               if (c.log_level == level) return std::string();
             }
             return "--log-level is " + quoted(c.log_level) +
                    "; it must be one of trace, debug, info, warn, error, critical, off";
           }));
  add(choice({"log-format", "Logging", "FORMAT",
              "Log lines: human (timestamp, level, message) or json (one object a line).",
              "json"},
             &C::log_format, {{"human", LogFormat::kHuman}, {"json", LogFormat::kJson}}));

  // --- Metrics ------------------------------------------------------------------
  add(text({"metrics-listen", "Metrics", "HOST:PORT",
            "Prometheus metrics address, served at http://HOST:PORT/metrics; empty: no "
            "metrics.",
            ""},
           &C::metrics_listen, "host:port or empty; port 0 to 65535, IPv6 hosts in brackets",
           [](const C& c) {
             return host_port_problem(c.metrics_listen, "--metrics-listen", true);
           }));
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

}  // namespace rotsync::config
