// rotsyncd's Prometheus metrics (prometheus-cpp), and the HTTP endpoint
// that serves them at /metrics.
//
// Metric families (units are in the names and help texts):
//   rotsync_tick_lateness_seconds          histogram  tick start minus its deadline
//   rotsync_tick_work_seconds              histogram  time a tick held its room
//   rotsync_ticks_total                    counter    ticks run, all rooms
//   rotsync_missed_ticks_total             counter    deadlines skipped (overrun)
//   rotsync_target_commands_applied_total  counter    commands applied by ticks
//   rotsync_rooms                          gauge      rooms, read at scrape time
//   rotsync_objects                        gauge      objects in all rooms, at scrape time
//   rotsync_moving_objects                 gauge      objects still turning, at scrape time
//   rotsync_open_streams{kind}             gauge      kind: subscribe, sync, push_targets
//   rotsync_frames_sent_total              counter    frames written to subscribers (incl. snapshots)
//   rotsync_frame_bytes_sent_total         counter    bytes of those frames
//   rotsync_coalesced_frames_total         counter    frames that merged queued ticks
//   rotsync_snapshot_frames_total          counter    full-room snapshot frames
//   rotsync_rpcs_total{method,code}        counter    finished RPCs by gRPC status name
//   rotsync_targets_accepted_total         counter    targets accepted by SetTarget & co.
//   rotsync_auth_failures_total{reason}    counter    calls refused: UNAUTHENTICATED reasons
//                                                     (auth::failure_label) and
//                                                     "permission_denied"
//   rotsync_rate_limited_total{limit}      counter    refusals and throttles by a per-client
//                                                     limit: rpcs, targets, streams, rooms,
//                                                     pending (a room's queue share)
//   rotsync_auth_key_reloads_total{result} counter    key file reloads: ok, error
//   rotsync_tls_reloads_total{result}      counter    certificate file reloads: ok, error
//
// Histogram buckets (both histograms): upper bounds 10 us * 2^k for
// k = 0..17, i.e. 10 us, 20 us, 40 us, ... 655.36 ms, 1.31072 s, plus +Inf.
// Powers of two keep a sub-millisecond tick's work time as finely resolved
// as a 16.7 ms (60 Hz) period overrun. Negative durations count as 0.
//
// Thread-safety: every Metrics member may be called from any thread at any
// time, concurrently with scrapes. on_tick() costs two histogram
// observations (each takes the histogram's own short mutex, contended only
// by a scrape) and three atomic counter updates; frame_sent(),
// snapshot_sent(), targets_accepted() and stream_*() for the three known
// kinds are atomic updates of counters resolved at construction;
// rpc_finished() for the 14 rotsync.v1 methods is one atomic pointer load
// plus a counter update (the first call per method and code creates the
// series). Anything else (an unknown stream kind or method name) goes
// through prometheus-cpp's label lookup, which takes the family's mutex.
//
// Lifetime: Metrics must outlive every MetricsServer serving it.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <absl/status/statusor.h>
#include <prometheus/collectable.h>
#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include "server/runtime/tick_driver.h"

namespace prometheus {
class Exposer;
}  // namespace prometheus

namespace rotsync::metrics {

// Totals over every room, as of the moment the source is asked.
struct StateTotals {
  std::uint64_t rooms = 0;
  std::uint64_t objects = 0;
  std::uint64_t moving = 0;
};

class Metrics final : public runtime::TickObserver {
 public:
  Metrics();
  ~Metrics() override;
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // Every family above; callers may add their own. The three state gauges
  // in it are refreshed only when collectable() is collected, so serve
  // collectable() (MetricsServer does), not the bare registry.
  std::shared_ptr<prometheus::Registry> registry() const;
  // The registry's families with the state gauges refreshed from the state
  // source first: what an Exposer should serve.
  std::shared_ptr<prometheus::Collectable> collectable() const;

  // Tick thread. Lateness and work time go to the histograms in seconds.
  void on_tick(const runtime::TickReport& report) override;

  // Asked once per scrape, on the scrape thread, with an internal mutex
  // held (so two concurrent scrapes do not call it at once); it may take
  // the registry's and rooms' locks but must not call back into Metrics.
  // Without a source the state gauges read 0. May be replaced at any time.
  void set_state_source(std::function<StateTotals()> source);

  // kind: "subscribe", "sync" or "push_targets" (others get a series too,
  // on the slow path).
  void stream_opened(std::string_view kind);
  void stream_closed(std::string_view kind);

  // One frame written to a subscriber stream; `coalesced`: it carried more
  // than one tick's changes because the stream was behind.
  void frame_sent(std::size_t bytes, bool coalesced);
  // A snapshot frame: counted as a frame (and its bytes) and as a snapshot.
  void snapshot_sent(std::size_t bytes);

  // A finished RPC. method: the short rpc name ("SetTarget"); code: the
  // gRPC status code number, labelled with its canonical name ("OK",
  // "INVALID_ARGUMENT", ...); numbers outside 0..16 are labelled "UNKNOWN".
  void rpc_finished(std::string_view method, int code);

  void targets_accepted(std::size_t n);

  // Refusals (rare: each goes through prometheus-cpp's label lookup).
  void auth_failure(std::string_view reason);
  void rate_limited(std::string_view limit);
  void auth_keys_reloaded(bool ok);
  void tls_reloaded(bool ok);

  // The rpc names of rotsync.v1.RotsyncService, whose counters are cached.
  static constexpr std::size_t kMethods = 14;
  static constexpr std::size_t kCodes = 17;  // gRPC status codes 0..16

 private:
  class ScrapeView;
  static constexpr std::size_t kStreamKinds = 3;

  prometheus::Counter& rpc_counter(std::size_t method, std::size_t code);

  std::shared_ptr<prometheus::Registry> registry_;
  std::shared_ptr<ScrapeView> scrape_;

  prometheus::Histogram* tick_lateness_;
  prometheus::Histogram* tick_work_;
  prometheus::Counter* ticks_;
  prometheus::Counter* missed_ticks_;
  prometheus::Counter* commands_applied_;

  prometheus::Family<prometheus::Gauge>* open_streams_family_;
  std::array<prometheus::Gauge*, kStreamKinds> open_streams_{};

  prometheus::Counter* frames_sent_;
  prometheus::Counter* frame_bytes_sent_;
  prometheus::Counter* coalesced_frames_;
  prometheus::Counter* snapshot_frames_;
  prometheus::Counter* targets_accepted_;

  prometheus::Family<prometheus::Counter>* auth_failures_family_;
  prometheus::Family<prometheus::Counter>* rate_limited_family_;
  prometheus::Family<prometheus::Counter>* key_reloads_family_;
  prometheus::Family<prometheus::Counter>* tls_reloads_family_;

  prometheus::Family<prometheus::Counter>* rpcs_family_;
  // Created on first use so a scrape lists only the (method, code) pairs
  // that happened; Family::Add returns the same counter to racing callers,
  // so publishing the pointer needs no lock of ours.
  std::array<std::array<std::atomic<prometheus::Counter*>, kCodes>, kMethods> rpcs_{};
};

// Serves a Metrics over HTTP at /metrics until destroyed.
class MetricsServer {
 public:
  // address: "host:port" with a numeric IPv4 address, a bracketed IPv6
  // address or a host name (resolved once, here; IPv4 preferred); port 0
  // picks a free port (see port()). INVALID_ARGUMENT for a malformed
  // address, UNAVAILABLE when it cannot be served (port in use, not a
  // local address, unresolvable name, IPv6 with Debian's civetweb, which
  // is built without it). Never throws.
  static absl::StatusOr<std::unique_ptr<MetricsServer>> start(const std::string& address,
                                                              Metrics& metrics);

  ~MetricsServer();  // stops serving (within milliseconds); waits for scrapes in progress
  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;

  std::uint16_t port() const { return port_; }

 private:
  MetricsServer(std::unique_ptr<prometheus::Exposer> exposer, std::uint16_t bound_port,
                int wake_family, std::string wake_ip);

  std::unique_ptr<prometheus::Exposer> exposer_;
  std::uint16_t port_;
  int wake_family_;      // AF_INET or AF_INET6
  std::string wake_ip_;  // numeric address that reaches the listener

};

}  // namespace rotsync::metrics
