// Reading rotsyncd's Prometheus endpoint (server/metrics/metrics.h): one
// plain HTTP/1.0 GET of http://HOST:PORT/metrics, and the few series the
// load report needs.
//
// Units: as the server exports them (seconds, counts).
// Thread-safety: free functions on values; scrape() blocks the caller for
// at most its timeout.
#pragma once

#include <chrono>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "load/report.h"

namespace rotsync::load {

struct ServerMetrics {
  double ticks_total = 0;         // rotsync_ticks_total
  double missed_ticks_total = 0;  // rotsync_missed_ticks_total
  // rotsync_tick_lateness_seconds: cumulative (le, count) pairs in file
  // order (ascending le, +Inf last), and the _sum / _count series.
  std::vector<std::pair<double, double>> lateness_buckets;
  double lateness_sum_s = 0;
  double lateness_count = 0;
};

// Parses Prometheus text exposition; unknown lines are ignored.
ServerMetrics parse_metrics(std::string_view text);

// GET /metrics from host:port (a numeric IPv4 address or a name). Errors:
// INVALID_ARGUMENT for a malformed address, UNAVAILABLE when it cannot be
// reached or answers with something other than 200, DEADLINE_EXCEEDED past
// the timeout.
absl::StatusOr<ServerMetrics> scrape_metrics(
    const std::string& host_port, std::chrono::milliseconds timeout = std::chrono::seconds(3));

// What happened between two scrapes of the same server.
ServerTickStats tick_stats_between(const ServerMetrics& before, const ServerMetrics& after);

}  // namespace rotsync::load
