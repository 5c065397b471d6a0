// ServerConfig: every setting of rotsyncd, with its default.
//
// main() fills it from flags, environment and a config file (flags override
// environment override file: server/rotsyncd/flags.h) and calls validate()
// before anything starts; a bad setting stops the start with a message that
// names it. Nothing below main() reads flags, environment or files.
//
// Each field has one row in the settings table (settings_table.h): its
// name, help, bounds and text form. The bounds live there, once; validate()
// walks the table and then checks what involves several settings.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rotsync::config {

struct Setting;  // settings_table.h

enum class LogFormat { kHuman, kJson };

// Client certificates: none asked for; asked for, and checked when given
// (a call without one needs a token: authentication is configured either
// way); or required by the TLS handshake.
enum class TlsClientAuth { kNone, kRequest, kRequire };

// Why a configuration is not valid.
struct ConfigError {
  // The settings at fault, the one the message starts with first; never
  // empty. The message names each by its flag.
  std::vector<const Setting*> settings;
  // One line: "--tick-hz is 500; it must be from 1 to 240 (hertz)".
  std::string message;
};

struct ServerConfig {
  // gRPC listen address, host:port. 127.0.0.1 by default: rotsyncd only
  // listens beyond the machine when told to (0.0.0.0:50051 in a container),
  // and then only with authentication configured or `insecure`.
  std::string listen = "127.0.0.1:50051";
  // Default tick rate of new rooms, hertz.
  double tick_hz = 60;
  // Limits.
  std::uint32_t max_rooms = 1000;
  std::uint32_t max_objects_per_room = 100'000;
  std::uint32_t max_streams = 20'000;       // Subscribe + Sync + PushTargets
  std::uint32_t max_message_bytes = 4 << 20;  // largest request accepted
  std::uint32_t max_id_bytes = 128;           // room and object ids, owners
  std::uint32_t max_batch_targets = 100'000;  // per BatchSetTargets / message
  // Frames a slow subscriber may have queued (behind the one being written)
  // before it is sent a coalesced frame instead: 8 is 133 ms at 60 Hz, slack
  // for a client's scheduling jitter. Frames are shared between streams, so
  // a deeper queue costs a reference per frame, not a copy.
  std::uint32_t max_queued_frames = 8;
  // An idle stream (its room's ticks change nothing it watches) is sent an
  // empty frame only when it has been sent nothing for this long: a
  // heartbeat, not 60 empty writes a second per stream. Milliseconds,
  // rounded up to whole ticks of the room; 0: an empty frame every tick.
  std::uint32_t idle_frame_interval_ms = 1000;
  // SEGMENTS streams are sent every object's motion again (a keyframe)
  // within about this long, so that nothing a client got wrong lasts.
  // Milliseconds, rounded up to whole ticks of the room; 0: never.
  std::uint32_t segments_keyframe_ms = 5000;
  // Commands (SetTarget and the like) a room queues for its next tick, and
  // of those, how many may come from one principal.
  std::uint32_t max_pending_commands = 1'000'000;
  std::uint32_t max_pending_commands_per_principal = 250'000;
  // Logging.
  std::string log_level = "info";  // trace debug info warn error critical off
  LogFormat log_format = LogFormat::kHuman;
  // Prometheus metrics listen address, host:port; empty disables.
  std::string metrics_listen = "127.0.0.1:9464";
  // On SIGTERM/SIGINT: how long open streams get to end before exit.
  std::chrono::milliseconds shutdown_grace{5000};
  // Tick threads (rooms are spread over them); 0 = one per core.
  std::uint32_t tick_threads = 1;
  // A room of turning objects created at start (./scripts/run); empty: none.
  std::string demo_room;

  // Authentication by bearer token (JWT).
  std::string auth_keys;               // JWK Set file of verification keys; empty: tokens off
  std::string auth_audience = "rotsync";     // the `aud` a token must carry
  std::vector<std::string> auth_issuers;     // accepted `iss`; empty: any
  std::chrono::seconds auth_leeway{30};      // clock skew allowed on exp, nbf, iat
  std::chrono::seconds auth_max_ttl{std::chrono::hours(24)};  // longest exp - iat
  std::uint32_t auth_cache_size = 10'000;    // verified tokens kept; 0: verify every call
  // How often the key file is checked for changes; 0: only on SIGHUP.
  std::chrono::milliseconds auth_reload_interval{2000};
  // Client certificates whose SAN entry or CN is listed here are backends.
  std::vector<std::string> auth_backend_principals;

  // TLS. Paths of PEM files; empty: plaintext (tls_cert, tls_key), no
  // client certificates (tls_client_ca).
  std::string tls_cert;       // certificate chain
  std::string tls_key;        // its private key
  std::string tls_client_ca;  // CAs that sign client certificates
  TlsClientAuth tls_client_auth = TlsClientAuth::kNone;
  std::chrono::seconds tls_reload_interval{10};  // certificate files re-read this often
  // Listen beyond loopback with no authentication configured.
  bool insecure = false;

  // Per-client limits, per principal (a token's subject, a certificate's
  // name, or all anonymous callers together): token buckets of calls and of
  // targets (refill per second, burst), of object updates written to the
  // principal's streams (refill per second, burst), open streams, rooms
  // created.
  double limit_rpcs_per_s = 1000;
  std::uint32_t limit_rpc_burst = 2000;
  double limit_targets_per_s = 200'000;
  std::uint32_t limit_target_burst = 200'000;
  double limit_updates_per_s = 1'000'000;
  std::uint32_t limit_update_burst = 1'000'000;
  std::uint32_t limit_streams = 100;
  std::uint32_t limit_rooms = 100;
  // A stream held back by its target limit this long without a break ends
  // with RESOURCE_EXHAUSTED.
  std::chrono::milliseconds limit_stream_throttle{5000};

  // HTTP/2 and connections.
  std::uint32_t max_concurrent_streams = 1000;  // per connection
  std::chrono::milliseconds keepalive_time{60'000};     // ping a connection idle this long
  std::chrono::milliseconds keepalive_timeout{20'000};  // close it if unanswered this long
  std::chrono::milliseconds min_ping_interval{10'000};  // closer client pings are strikes
  std::uint32_t max_ping_strikes = 2;                   // then GOAWAY ENHANCE_YOUR_CALM
  std::chrono::milliseconds max_connection_idle{0};     // 0: off
  std::chrono::milliseconds max_connection_age{0};      // 0: off
  std::chrono::milliseconds max_connection_age_grace{0};  // 0: calls run on
  std::uint32_t max_header_bytes = 16384;               // request metadata
  std::chrono::milliseconds handshake_timeout{10'000};  // TLS and HTTP/2 handshake
  std::uint32_t memory_quota_mb = 2048;                 // gRPC's resource quota

  // nullopt when valid; otherwise the first problem: each setting's own
  // bound in table order, then the checks between settings.
  std::optional<ConfigError> validate() const;
};

// Bounds of tick_hz, shared by its row and the codec (CreateRoom's rate).
inline constexpr double kMinTickHz = 1;
inline constexpr double kMaxTickHz = 240;

}  // namespace rotsync::config
