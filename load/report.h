// What a rotsync-load run measured, and its three renderings: the JSON
// report (--json; a stable shape, keys below), the per-second CSV series
// (--csv) and the human summary printed at the end (ghz-like).
//
// Units: histograms hold MICROSECONDS; the JSON and the summary show
// milliseconds (keys ending in _ms), rates per second, sizes in bytes.
// Bytes are serialized message sizes (what protobuf puts on the wire inside
// gRPC's framing), not TCP bytes.
//
// A value type; no thread-safety concerns.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "load/histogram.h"
#include "load/options.h"

namespace rotsync::load {

// One second (or the last, shorter, interval) of the measured time.
struct SeriesPoint {
  double t_s = 0;           // end of the interval, from the start of measuring
  double interval_s = 0;    // its length
  std::uint64_t frames = 0;           // all subscribers
  std::uint64_t object_updates = 0;   // objects in those frames
  std::uint64_t bytes = 0;
  std::uint64_t pushes = 0;           // targets sent (intended in the interval)
  std::uint64_t visible = 0;          // push-to-visible samples recorded
  std::uint64_t errors = 0;
  double gap_p99_ms = 0;
  double push_to_visible_p99_ms = 0;
  double staleness_p99_ms = 0;
};

// The server's tick lateness between the two scrapes, from its Prometheus
// histogram (bucket upper bounds, so percentiles are upper estimates).
struct ServerTickStats {
  double ticks = 0;
  double missed_ticks = 0;
  double lateness_count = 0;
  double lateness_mean_ms = 0;
  double lateness_p50_ms = 0;  // upper bound of the bucket holding it
  double lateness_p99_ms = 0;
};

struct Report {
  LoadOptions config;
  double duration_s = 0;     // measured, as it actually ran
  double tick_hz = 0;        // of the rooms (the first room's, if they differ)
  std::uint64_t rooms = 0;
  std::uint64_t subscribers = 0;
  std::uint64_t objects = 0;
  std::uint64_t turning_objects = 0;

  std::uint64_t frames = 0;
  std::uint64_t object_updates = 0;
  std::uint64_t bytes = 0;  // the frames' gRPC messages
  // The same with gRPC's message prefix and HTTP/2's DATA frame headers, as
  // they reach the harness (TCP/IP headers and HTTP/2 control frames not
  // counted): what a subscriber's link carries for its frames.
  std::uint64_t wire_bytes = 0;
  // Frames each subscriber received while measuring, in subscriber order.
  std::vector<std::uint64_t> frames_per_subscriber;

  std::uint64_t pushes_sent = 0;
  std::uint64_t pushes_visible = 0;  // seen moving by at least one subscriber
  // A push can lag behind its intended time when the client is saturated;
  // that delay is part of push_to_visible. Worst lag seen, microseconds.
  std::uint64_t push_send_lag_max_us = 0;
  // Pushes whose intended time is in the measured window are pushes_sent.
  // A saturated push loop (a push rate above what the harness or server can
  // do) falls behind its schedule and then sends, during the window, pushes
  // that were due before it: these count what was actually sent during the
  // window, whatever its intended time, and (setTarget) the calls that
  // completed OK during it. Throughput is these over duration_s.
  std::uint64_t pushes_sent_in_window = 0;
  std::uint64_t set_targets_completed_in_window = 0;
  // Set-up and clean-up calls the server refused for the principal's call
  // or target rate, and that were made again (not errors of the run).
  std::uint64_t setup_retries = 0;

  Histogram gap;              // frame inter-arrival, per subscriber, us
  Histogram push_to_visible;  // intended send time to first moving frame, us
  Histogram staleness;        // frame server_time to receipt, us
  // --reference: per object and tick, the angle between the first latency
  // subscriber's decoded orientation and the PROTO reference's, in
  // millionths of a degree; and the bound its frames stated.
  Histogram decoded_error_udeg;
  // --resume: streams reopened, and their first frames: COALESCED
  // (caught up) or SNAPSHOT.
  std::uint64_t resumes = 0, resumes_coalesced = 0, resumes_snapshot = 0;
  double decoded_error_bound_deg = 0;

  // CPU seconds (user + system) over the measured time: rotsyncd's (with
  // --server-pid) and the harness's own (to tell when it was the limit).
  std::optional<double> server_cpu_s;
  std::optional<double> client_cpu_s;
  // rotsyncd's resident memory (with --server-pid): before the run created
  // anything, and at the end of the measured time (streams still open).
  std::optional<std::uint64_t> server_rss_before_bytes;
  std::optional<std::uint64_t> server_rss_bytes;
  std::optional<std::uint64_t> server_peak_rss_bytes;

  std::optional<ServerTickStats> server;  // nullopt: not scraped
  std::string server_error;               // why not, if it was asked for

  std::map<std::string, std::uint64_t> errors;  // by gRPC status code name
  std::vector<SeriesPoint> series;

  double frames_per_second() const noexcept;
  double fps_per_subscriber_mean() const noexcept;
  double fps_per_subscriber_min() const noexcept;
  double object_updates_per_second() const noexcept;
  double bytes_per_second() const noexcept;
  // wire_bytes per object update, and kbit/s (1,000 bits) per subscriber.
  double wire_bytes_per_update() const noexcept;
  double kbit_per_s_per_subscriber() const noexcept;
  std::uint64_t error_count() const noexcept;
};

// The report as JSON. Keys (stable; new keys may be added):
//   config {server, metrics, rooms, objects, turning, subscribers,
//           latency_subscribers, connections, push_rate, push_mode, duration_s, warmup_s,
//           tick_hz, speed_rad_per_s, room_prefix, use_existing,
//           start_turning, seed,
//           max_in_flight, server_pid, progress, json, csv, html, sweep,
//           sweep_factor, sweep_max, sweep_steps, objective_min_fps,
//           objective_max_gap_periods, objective_max_errors,
//           tls, tls_client_certificate, token (booleans: whether they were
//           used; the token and the files are never written)}
//   duration_s, rooms, subscribers, objects, turning_objects, tick_hz,
//   frames, frames_per_second,
//   frames_per_second_per_subscriber {mean, min},
//   object_updates, object_updates_per_second, bytes, bytes_per_second,
//   pushes {sent, visible, visible_samples, send_lag_max_ms, sent_in_window,
//           set_targets_completed_in_window},
//   gap_ms, push_to_visible_ms, staleness_ms
//       each {count, min, mean, p50, p90, p99, p999, max},
//   decoded_error_deg (--reference; else null) {samples, p50, p99, max, bound},
//   resumes {calls, coalesced, snapshot},
//   missed_ticks (null when not scraped),
//   server {ticks, missed_ticks, tick_lateness_ms {count, mean, p50, p99}}
//       or null, server_error (string, "" when fine),
//   setup_retries (set-up calls over the server's rate limits, made again),
//   cpu {server_s, client_s, server_ns_per_object_update} (null when not
//       known),
//   server_memory {rss_before_bytes, rss_bytes, peak_rss_bytes} (each null
//       when not known),
//   errors {CODE_NAME: count}, series [SeriesPoint as objects]
nlohmann::json to_json(const Report& report);

// Header line plus one row per SeriesPoint:
// t_s,interval_s,frames,frames_per_s,object_updates_per_s,bytes_per_s,
// pushes,visible,errors,gap_p99_ms,push_to_visible_p99_ms,staleness_p99_ms
std::string to_csv(const std::vector<SeriesPoint>& series);

// The end-of-run summary: counts, rates, percentiles, and an ASCII
// histogram of the gaps and of push-to-visible.
void print_summary(std::ostream& out, const Report& report);

// `rows` lines "  <upper bound ms> [<count>] |####", linear from min to max
// like ghz's; "  (no samples)" when empty.
std::string ascii_histogram(const Histogram& h, int rows = 10, int width = 40);

// Microseconds as milliseconds.
inline double us_to_ms(std::uint64_t us) noexcept { return static_cast<double>(us) / 1000.0; }

}  // namespace rotsync::load
