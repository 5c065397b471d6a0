// The parameters of one rotsync-load run, their defaults and bounds, and the
// CLI11 flags that set them.
//
// Units: durations in seconds, rates in hertz (pushes: targets per second,
// summed over every room), speeds in radians per second.
//
// A value type; no thread-safety concerns.
#pragma once

#include <cstdint>
#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace rotsync::load {

enum class PushMode {
  kSetTarget,  // one unary SetTarget per target
  kPush,       // one PushTargets client stream per room
  kSync,       // the subscribers are Sync streams; pushes ride on them
};

// "setTarget", "push", "sync". Inline: the report library (rotsync_load_stats,
// below rotsync_load) names the mode too.
constexpr const char* push_mode_name(PushMode mode) noexcept {
  switch (mode) {
    case PushMode::kSetTarget:
      return "setTarget";
    case PushMode::kPush:
      return "push";
    case PushMode::kSync:
      return "sync";
  }
  return "?";
}

// $ROTSYNC_SERVER when it is set and not empty, else "127.0.0.1:50051".
std::string default_server();

struct LoadOptions {
  std::string server = default_server();
  // The server's Prometheus endpoint (host:port, path /metrics); empty: do
  // not scrape (the report's missed_ticks is then null).
  std::string metrics = "127.0.0.1:9464";
  std::uint32_t rooms = 1;
  std::uint32_t objects = 100;      // per room
  double turning = 1.0;             // fraction of each room's objects pushed to
  std::uint32_t subscribers = 10;   // per room
  // Per room, the subscribers that look inside every frame for the pushes
  // it shows (push-to-visible); the others read each frame's header and
  // count its objects without decoding them (all subscribers of a room get
  // the same frames, so a few observers time every push, and the harness's
  // CPU per frame stays small for the rest).
  std::uint32_t latency_subscribers = 4;
  std::uint32_t connections = 1;    // gRPC channels (TCP connections) in all
  // What every subscriber asks for (SubscribeRequest): the encoding
  // ("proto" or "compact"), COMPACT's precision (0: the server's default,
  // 0.3 degrees), and the send interval in ticks.
  std::string encoding = "proto";
  double max_error_deg = 0;
  std::uint32_t frame_interval_ticks = 1;
  double push_rate = 100;           // targets per second, all rooms together
  PushMode push_mode = PushMode::kSetTarget;
  double duration_s = 10;           // measured time, after the warm-up
  double warmup_s = 2;              // load runs, nothing is recorded
  double tick_hz = 60;              // of the rooms it creates
  double speed_rad_per_s = 3.0;     // max angular speed of created objects
  std::string room_prefix = "rotsync-load-";
  bool use_existing = false;        // rooms <prefix>0.. must exist; nothing is created
  // Before the warm-up, give every turning object one random target
  // (BatchSetTargets), so all of them move from the start; with a low
  // --speed they keep moving through the run whatever the push rate.
  bool start_turning = false;
  // Per room, a PROTO subscriber the first latency subscriber's decoded
  // orientations are compared with, tick by tick (COMPACT and SEGMENTS).
  bool reference = false;
  // Every this many seconds of the measured time, each Subscribe stream
  // reconnects resuming from its last frame (0: never).
  double resume_s = 0;
  std::uint64_t seed = 1;           // of the random targets
  std::uint32_t max_in_flight = 10'000;  // unary SetTarget calls at once
  // rotsyncd's process id on this host, to read its CPU time from /proc;
  // 0: unknown (the report's server CPU is then null).
  std::int64_t server_pid = 0;
  bool progress = true;             // the once-a-second line on stderr
  std::string json_path;
  std::string csv_path;
  std::string html_path;

  // Credentials, as the rotsync CLI takes them: a bearer token on every
  // call and stream (--token, or --token-file, re-read when it changes;
  // main() falls back to $ROTSYNC_TOKEN), and TLS (--tls with the system's
  // CAs, --tls-ca FILE, --tls-cert/--tls-key for mTLS, --tls-server-name).
  // A token is never sent in clear beyond loopback unless
  // allow_plaintext_token. The token itself is never written to a report:
  // the report says whether one was used.
  std::string token;
  std::string token_file;
  bool tls = false;
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string tls_server_name;
  bool allow_plaintext_token = false;
  bool uses_tls() const noexcept { return tls || !tls_ca.empty() || !tls_cert.empty(); }
  bool uses_token() const noexcept { return !token.empty() || !token_file.empty(); }

  // --sweep (load/sweep.h): empty for a single run.
  std::string sweep;  // "subscribers" or "objects"
  double sweep_factor = 2.0;
  std::uint32_t sweep_max = 100'000;
  std::uint32_t sweep_steps = 12;
  double objective_min_fps = 0.95;      // fraction of the tick rate
  double objective_max_gap_periods = 2.0;
  std::uint64_t objective_max_errors = 0;

  // Total subscribers and objects.
  std::uint64_t total_subscribers() const noexcept {
    return std::uint64_t{rooms} * subscribers;
  }
  std::uint64_t total_objects() const noexcept { return std::uint64_t{rooms} * objects; }
  // Objects that get pushes, per room: round(turning * objects).
  std::uint32_t turning_per_room() const noexcept;

  // Empty when the combination is usable; else one line naming the flag.
  std::string validate() const;
};

// Adds every flag above to `app`, bound to `options` (which must outlive
// the parse). Bounds are checked by CLI11 at parse time; call validate()
// after the parse for the checks that span flags.
void add_flags(CLI::App& app, LoadOptions& options);

}  // namespace rotsync::load
