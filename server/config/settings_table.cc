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

Setting boolean(About about, bool ServerConfig::*field) {
  Setting s = from(std::move(about), ValueKind::kBool);
  s.bounds = "true or false (the flag alone: true)";
  s.set = [field](ServerConfig& c, std::string_view t) { return read_bool(t, c.*field); };
  s.get = [field](const ServerConfig& c) { return bool_text(c.*field); };
  s.check = [](const ServerConfig&) { return std::string(); };
  return s;
}

Setting list(About about, std::vector<std::string> ServerConfig::*field) {
  Setting s = from(std::move(about), ValueKind::kList);
  s.bounds = "entries separated by commas (in the config file, an array of strings); "
             "empty: none";
  s.set = [field](ServerConfig& c, std::string_view t) { return read_list(t, c.*field); };
  s.get = [field](const ServerConfig& c) { return list_text(c.*field); };
  s.check = [field, flag = s.flag()](const ServerConfig& c) {
    const std::string problem = list_problem(c.*field);
    return problem.empty() ? problem : flag + " " + problem;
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
            "gRPC listen address. Beyond loopback (0.0.0.0:50051, every interface) only "
            "with authentication configured (--auth-keys, --tls-client-auth) or --insecure.",
            "[::1]:50051"},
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

  // --- Authentication -----------------------------------------------------------
  add(text({"auth-keys", "Authentication", "FILE",
            "A JWK Set file of the keys bearer tokens are verified with; calls must then "
            "carry a valid token (authorization: Bearer ...). Empty: tokens off.",
            "/etc/rotsync/keys.jwks"},
           &C::auth_keys, "a file path; or empty"));
  add(text({"auth-audience", "Authentication", "AUD",
            "The audience (aud) a token must carry.", "game-eu"},
           &C::auth_audience, "1 to 128 bytes", [](const C& c) {
             if (!c.auth_audience.empty() && c.auth_audience.size() <= 128) return std::string();
             return "--auth-audience is " + quoted(c.auth_audience) +
                    "; it must be 1 to 128 bytes";
           }));
  add(list({"auth-issuers", "Authentication", "LIST",
            "Issuers (iss) whose tokens are accepted; empty: any issuer.",
            "https://auth.example.com,https://login.example.org"},
           &C::auth_issuers));
  add(duration({"auth-leeway", "Authentication", "DURATION",
                "Clock skew allowed when checking a token's exp, nbf and iat.", "1m"},
               &C::auth_leeway, seconds(0), minutes(5)));
  add(duration({"auth-max-ttl", "Authentication", "DURATION",
                "Longest token lifetime (exp - iat) accepted.", "1h"},
               &C::auth_max_ttl, seconds(1), hours(24 * 30)));
  add(whole({"auth-cache-size", "Authentication", "N",
             "Verified tokens remembered, so a token is verified once, not per call; 0: "
             "verify every call.",
             "500"},
            &C::auth_cache_size, 0, 1'000'000));
  add(duration({"auth-reload-interval", "Authentication", "DURATION",
                "How often the key file is checked for changes (it is also re-read on "
                "SIGHUP).",
                "500ms"},
               &C::auth_reload_interval, milliseconds(0), hours(1), "only on SIGHUP"));
  add(list({"auth-backend-principals", "Authentication", "LIST",
            "Client certificates whose SAN entry or CN is listed are backends (needs "
            "--tls-client-auth request or require).",
            "matchmaker,replay.internal"},
           &C::auth_backend_principals));

  // --- TLS --------------------------------------------------------------------
  add(text({"tls-cert", "TLS", "FILE",
            "PEM certificate chain; with --tls-key, gRPC is served over TLS. Empty: "
            "plaintext.",
            "/etc/rotsync/server.pem"},
           &C::tls_cert, "a file path; or empty"));
  add(text({"tls-key", "TLS", "FILE", "PEM private key of --tls-cert.",
            "/etc/rotsync/server.key"},
           &C::tls_key, "a file path; or empty"));
  add(text({"tls-client-ca", "TLS", "FILE",
            "PEM certificates of the CAs that sign client certificates.",
            "/etc/rotsync/clients.pem"},
           &C::tls_client_ca, "a file path; or empty"));
  add(choice({"tls-client-auth", "TLS", "MODE",
              "Client certificates: none asked for; request (checked when given; a call "
              "without one needs a token); require (the handshake refuses clients without one).",
              "require"},
             &C::tls_client_auth,
             {{"none", TlsClientAuth::kNone},
              {"request", TlsClientAuth::kRequest},
              {"require", TlsClientAuth::kRequire}}));
  add(duration({"tls-reload-interval", "TLS", "DURATION",
                "How often the certificate and key files are re-read.", "5m"},
               &C::tls_reload_interval, seconds(1), hours(1)));
  add(boolean({"insecure", "TLS", "true|false",
               "Allow --listen beyond loopback with no authentication configured: anyone "
               "who can reach the port is served.",
               "true"},
              &C::insecure));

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
  add(whole({"segments-keyframe-ms", "Limits", "MS",
             "SEGMENTS subscribers are sent every object's motion again (a keyframe) at "
             "least this often, in small batches; 0: never.",
             "2000"},
            &C::segments_keyframe_ms, 0, 3'600'000, "milliseconds"));
  add(whole({"max-pending-commands", "Limits", "N",
             "Commands a room queues for its next tick.", "2000000"},
            &C::max_pending_commands, 1, 100'000'000));
  add(whole({"max-pending-commands-per-principal", "Limits", "N",
             "Of a room's queued commands, how many may come from one principal (at most "
             "--max-pending-commands).",
             "100000"},
            &C::max_pending_commands_per_principal, 1, 100'000'000));

  // --- Per-client limits ----------------------------------------------------------
  // Per principal: a token's subject, a certificate's name, or all anonymous
  // callers together.
  add(real({"limit-rpcs-per-s", "Per-client limits", "RATE",
            "Calls a principal may start per second, sustained (a token bucket refilled at "
            "this rate).",
            "250.5"},
           &C::limit_rpcs_per_s, 0.001, 1e9, "per second"));
  add(whole({"limit-rpc-burst", "Per-client limits", "N",
             "Calls a principal may start at once: the size of that bucket.", "500"},
            &C::limit_rpc_burst, 1, 1'000'000'000));
  add(real({"limit-targets-per-s", "Per-client limits", "RATE",
            "Targets a principal may set per second, sustained.", "50000"},
           &C::limit_targets_per_s, 0.001, 1e9, "per second"));
  add(whole({"limit-target-burst", "Per-client limits", "N",
             "Targets a principal may set at once: the size of that bucket.", "100000"},
            &C::limit_target_burst, 1, 1'000'000'000));
  add(real({"limit-updates-per-s", "Per-client limits", "RATE",
            "Object updates the server may write to a principal's streams per second, "
            "sustained (each object entry of a frame, snapshot or catch-up counts one). A "
            "stream over it is sent fewer frames, each coalescing what it missed.",
            "200000"},
           &C::limit_updates_per_s, 1, 1e9, "per second"));
  add(whole({"limit-update-burst", "Per-client limits", "N",
             "Object updates written to a principal's streams at once: the size of that "
             "bucket (a frame larger than it waits for a full bucket).",
             "500000"},
            &C::limit_update_burst, 1, 1'000'000'000));
  add(whole({"limit-streams", "Per-client limits", "N", "Open streams per principal.", "50"},
            &C::limit_streams, 1, 1'000'000));
  add(whole({"limit-rooms", "Per-client limits", "N",
             "Rooms a principal has created and not deleted.", "10"},
            &C::limit_rooms, 1, 1'000'000));
  add(duration({"limit-stream-throttle", "Per-client limits", "DURATION",
                "A stream held back by its target limit this long without a break ends "
                "with RESOURCE_EXHAUSTED.",
                "30s"},
               &C::limit_stream_throttle, milliseconds(100), minutes(10)));

  // --- HTTP/2 and connections -----------------------------------------------------
  add(whole({"max-concurrent-streams", "HTTP/2 and connections", "N",
             "Calls open at once on one connection (HTTP/2 SETTINGS_MAX_CONCURRENT_STREAMS).",
             "100"},
            &C::max_concurrent_streams, 1, 1'000'000));
  add(duration({"keepalive-time", "HTTP/2 and connections", "DURATION",
                "The server pings a connection idle this long.", "30s"},
               &C::keepalive_time, seconds(1), hours(2)));
  add(duration({"keepalive-timeout", "HTTP/2 and connections", "DURATION",
                "And closes it if the ping is not answered in this time.", "5s"},
               &C::keepalive_timeout, seconds(1), minutes(10)));
  add(duration({"min-ping-interval", "HTTP/2 and connections", "DURATION",
                "Client pings closer together than this without data are strikes.", "5s"},
               &C::min_ping_interval, seconds(1), hours(1)));
  add(whole({"max-ping-strikes", "HTTP/2 and connections", "N",
             "Strikes before the connection is closed with GOAWAY ENHANCE_YOUR_CALM.", "5"},
            &C::max_ping_strikes, 1, 100));
  add(duration({"max-connection-idle", "HTTP/2 and connections", "DURATION",
                "A connection with no call for this long is closed.", "15m"},
               &C::max_connection_idle, milliseconds(0), hours(24), "off"));
  add(duration({"max-connection-age", "HTTP/2 and connections", "DURATION",
                "Connections are closed (GOAWAY) after this long, so that clients "
                "reconnect and a load balancer can spread them again.",
                "1h"},
               &C::max_connection_age, milliseconds(0), hours(24 * 30), "off"));
  add(duration({"max-connection-age-grace", "HTTP/2 and connections", "DURATION",
                "Then calls still open on it get this long.", "30s"},
               &C::max_connection_age_grace, milliseconds(0), hours(24), "calls run on"));
  add(whole({"max-header-bytes", "HTTP/2 and connections", "BYTES",
             "Largest request metadata (headers) accepted.", "8192"},
            &C::max_header_bytes, 1024, 1'048'576, "bytes"));
  add(duration({"handshake-timeout", "HTTP/2 and connections", "DURATION",
                "A connection must finish its TLS and HTTP/2 handshake in this time "
                "(against slow-loris clients).",
                "3s"},
               &C::handshake_timeout, milliseconds(100), minutes(5)));
  add(whole({"memory-quota-mb", "HTTP/2 and connections", "MB",
             "Memory gRPC's transports may use (its resource quota).", "512"},
            &C::memory_quota_mb, 16, 1'048'576, "mebibytes"));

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
