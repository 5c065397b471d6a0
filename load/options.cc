#include "load/options.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

namespace rotsync::load {

std::string default_server() {
  const char* env = std::getenv("ROTSYNC_SERVER");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string("127.0.0.1:50051");
}

std::uint32_t LoadOptions::turning_per_room() const noexcept {
  return static_cast<std::uint32_t>(std::lround(turning * static_cast<double>(objects)));
}

std::string LoadOptions::validate() const {
  if (server.empty()) return "--server: must not be empty";
  if (max_error_deg != 0 && encoding == "proto") {
    return "--max-error-deg: only with --encoding compact or segments";
  }
  if (reference && (encoding == "proto" || latency_subscribers == 0 || subscribers == 0)) {
    return "--reference: needs --encoding compact or segments and a latency subscriber";
  }
  if (resume_s > 0 && push_mode == PushMode::kSync) {
    return "--resume: Subscribe streams only, not with --push-mode sync";
  }
  if (push_rate > 0 && turning_per_room() == 0) {
    return "--turning: no object would turn (turning x objects rounds to 0) but "
           "--push-rate is positive";
  }
  if (push_mode == PushMode::kSync && push_rate > 0 && subscribers == 0) {
    return "--push-mode sync: pushes ride on the subscribers' streams, so "
           "--subscribers must be at least 1";
  }
  if (room_prefix.empty()) return "--room-prefix: must not be empty";
  if (!token.empty() && !token_file.empty()) {
    return "--token, --token-file: give one of them, not both";
  }
  if (tls_cert.empty() != tls_key.empty()) {
    return "--tls-cert, --tls-key: a client certificate needs both";
  }
  if (!tls_server_name.empty() && !uses_tls()) {
    return "--tls-server-name: needs TLS: add --tls-ca FILE (or --tls)";
  }
  return {};
}

void add_flags(CLI::App& app, LoadOptions& o) {
  app.add_option("--server", o.server,
                 "rotsyncd's gRPC address, HOST:PORT; default $ROTSYNC_SERVER, else "
                 "127.0.0.1:50051")
      ->capture_default_str();
  const std::string creds = "Credentials";
  CLI::Option* token =
      app.add_option("--token", o.token,
                     "Bearer token for every call and stream; visible to other users in ps: "
                     "prefer $ROTSYNC_TOKEN (used when neither --token nor --token-file is "
                     "given) or --token-file")
          ->group(creds);
  app.add_option("--token-file", o.token_file,
                 "Read the bearer token from FILE (re-read when it changes)")
      ->excludes(token)
      ->group(creds);
  app.add_flag("--tls", o.tls, "TLS, checking the server against the system's CAs")
      ->group(creds);
  app.add_option("--tls-ca", o.tls_ca, "TLS, checking the server against the CAs in FILE (PEM)")
      ->group(creds);
  app.add_option("--tls-cert", o.tls_cert, "Client certificate chain for mTLS (PEM)")
      ->group(creds);
  app.add_option("--tls-key", o.tls_key, "Private key of --tls-cert (PEM)")->group(creds);
  app.add_option("--tls-server-name", o.tls_server_name,
                 "The name the server's certificate must carry, when not the address's host")
      ->group(creds);
  app.add_flag("--allow-plaintext-token", o.allow_plaintext_token,
               "Send the token without TLS beyond loopback")
      ->group(creds);
  app.add_option("--metrics", o.metrics,
                 "rotsyncd's metrics endpoint, HOST:PORT (scraped at the start and "
                 "end of the measured time); empty: do not scrape")
      ->capture_default_str();
  app.add_option("--rooms", o.rooms, "Rooms")->check(CLI::Range(1u, 100'000u))->capture_default_str();
  app.add_option("--objects", o.objects, "Objects per room")
      ->check(CLI::Range(1u, 10'000'000u))
      ->capture_default_str();
  app.add_option("--turning", o.turning, "Fraction of each room's objects that get new targets")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--subscribers", o.subscribers, "Subscriber streams per room")
      ->check(CLI::Range(0u, 100'000u))
      ->capture_default_str();
  app.add_option("--latency-subscribers", o.latency_subscribers,
                 "Per room, subscribers that check every frame's objects for the pushes it "
                 "shows (push-to-visible); the others count objects without decoding them")
      ->check(CLI::Range(0u, 100'000u))
      ->capture_default_str();
  app.add_option("--encoding", o.encoding,
                 "Frame encoding the subscribers ask for: proto (ids, floats), compact "
                 "(indexes, smallest-three orientations) or segments (each turn once, as "
                 "its closed form)")
      ->check(CLI::IsMember({"proto", "compact", "segments"}))
      ->capture_default_str();
  app.add_option("--max-error-deg", o.max_error_deg,
                 "COMPACT and SEGMENTS: the largest orientation error allowed, degrees; 0: "
                 "the server's default (0.3)")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  app.add_option("--frame-interval-ticks", o.frame_interval_ticks,
                 "Frames at ticks that are multiples of this (3 at 60 Hz: 20 frames a second)")
      ->check(CLI::Range(1u, 240u))
      ->capture_default_str();
  app.add_option("--connections", o.connections,
                 "gRPC channels (separate TCP connections) the streams are spread over")
      ->check(CLI::Range(1u, 10'000u))
      ->capture_default_str();
  app.add_option("--push-rate", o.push_rate,
                 "New targets per second, all rooms together, sent open-loop; 0: none")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  app.add_option_function<std::string>(
         "--push-mode",
         [&o](std::string v) {
           for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
           o.push_mode = v == "push" ? PushMode::kPush
                         : v == "sync" ? PushMode::kSync
                                       : PushMode::kSetTarget;
         },
         "setTarget (unary), push (a PushTargets stream per room) or sync (on the "
         "subscribers' Sync streams)")
      ->check(CLI::IsMember({"setTarget", "push", "sync"}, CLI::ignore_case))
      ->default_str("setTarget");
  app.add_option("--duration", o.duration_s, "Measured time, seconds (after the warm-up)")
      ->check(CLI::Range(0.1, 86'400.0))
      ->capture_default_str();
  app.add_option("--warmup", o.warmup_s, "Warm-up, seconds: load runs, nothing is recorded")
      ->check(CLI::Range(0.0, 3'600.0))
      ->capture_default_str();
  app.add_option("--tick-hz", o.tick_hz, "Tick rate of the rooms it creates, hertz")
      ->check(CLI::Range(1.0, 240.0))
      ->capture_default_str();
  app.add_option("--speed", o.speed_rad_per_s,
                 "Maximum angular speed of the objects it creates, rad/s")
      ->check(CLI::Range(0.001, 1000.0))
      ->capture_default_str();
  app.add_option("--room-prefix", o.room_prefix, "Room ids are PREFIX0, PREFIX1, ...")
      ->capture_default_str();
  app.add_flag("--use-existing", o.use_existing,
               "Use rooms PREFIX0.. as they are (their objects, their tick rate) "
               "instead of creating and deleting them");
  app.add_flag("--start-turning", o.start_turning,
               "Before the warm-up, give every turning object a random target, so all of "
               "them move from the start (with a low --speed, for the whole run)");
  app.add_flag("--reference", o.reference,
               "Per room, one more subscriber, PROTO, that the first latency subscriber's "
               "decoded orientations (COMPACT, or SEGMENTS evaluated) are compared with at "
               "every tick both have: the report's decoded error. Not counted in frames or "
               "bytes");
  app.add_option("--resume", o.resume_s,
                 "Every S seconds of the measured time, each subscriber ends its stream and "
                 "opens another with resume_from_tick (its last frame): the report counts "
                 "the resumes and whether their first frames were catch-ups; 0: never")
      ->check(CLI::Range(0.0, 3'600.0))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of the random targets")->capture_default_str();
  app.add_option("--max-in-flight", o.max_in_flight,
                 "Unary SetTarget calls outstanding at once; beyond, pushes wait "
                 "(their latency still counts from the intended time)")
      ->check(CLI::Range(1u, 1'000'000u))
      ->capture_default_str();
  app.add_option("--server-pid", o.server_pid,
                 "rotsyncd's process id, when it runs on this host: its CPU time over the "
                 "measured time is read from /proc and reported per delivered update")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 40));
  app.add_flag("!--no-progress", o.progress, "No progress line on stderr");
  app.add_option("--json", o.json_path, "Write the report as JSON to FILE");
  app.add_option("--csv", o.csv_path, "Write the per-second series as CSV to FILE");
  app.add_option("--html", o.html_path,
                 "Write one self-contained HTML page (inline SVG charts) to FILE");
  app.add_option("--sweep", o.sweep,
                 "Raise subscribers or objects (per room) step by step, from --subscribers "
                 "or --objects, until the objective breaks; report the last load that held")
      ->check(CLI::IsMember({"subscribers", "objects"}));
  app.add_option("--sweep-factor", o.sweep_factor, "Each sweep step multiplies the dimension by this")
      ->check(CLI::Range(1.01, 100.0))
      ->capture_default_str();
  app.add_option("--sweep-max", o.sweep_max, "The sweep stops raising beyond this value")
      ->check(CLI::Range(1u, 10'000'000u))
      ->capture_default_str();
  app.add_option("--sweep-steps", o.sweep_steps, "At most this many sweep steps")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  app.add_option("--objective-min-fps", o.objective_min_fps,
                 "Objective: every subscriber's frame rate at least this fraction of the tick rate")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--objective-max-gap", o.objective_max_gap_periods,
                 "Objective: p99 frame gap at most this many tick periods")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--objective-max-errors", o.objective_max_errors,
                 "Objective: at most this many errors")
      ->capture_default_str();
}

}  // namespace rotsync::load
