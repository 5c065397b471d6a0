// One rotsync-load run: set up rooms and objects (or find existing ones),
// open the subscriber streams, push targets open-loop, measure, tear down.
//
// What is measured (all per subscriber, merged over subscribers):
//   * frame gap: time between consecutive frames of one stream (the first,
//     the snapshot, starts the clock);
//   * staleness: receipt (system_clock) minus the frame's server_time, the
//     tick's scheduled time; meaningful on one host only (same clock);
//   * push-to-visible: from a push's INTENDED send time (t0 + k / rate, so
//     a slow client or server cannot hide latency by sending late) to the
//     first frame that shows the object closer to the new target than the
//     subscriber's previous view of it, among frames whose server_time is
//     not before the push was actually sent (so motion toward an older
//     target is not credited to the new one).
// Every push goes to a turning object chosen round-robin over all rooms.
//
// Threads: the caller's thread runs the schedule (progress, collection,
// scrapes); one thread sends pushes; gRPC's callback threads run the stream
// reactors (no thread per stream). run_load() returns only after every
// stream it opened has ended (or, if gRPC does not release one within
// seconds, reports it as an error).
//
// Network: only options.server (gRPC) and options.metrics (HTTP GET).
#pragma once

#include <atomic>
#include <ostream>

#include "absl/status/statusor.h"
#include "load/options.h"
#include "load/report.h"

namespace rotsync::load {

// Blocks for about warmup + duration plus setup and teardown. `progress`
// gets one line a second (when options.progress). `stop`, if not null, is
// polled every 50 ms: when it becomes true the measured time ends early
// (the report covers what ran) and teardown proceeds as usual.
// Errors (no report): INVALID_ARGUMENT for bad options; the setup's status
// when rooms or objects cannot be created or found (what was created is
// deleted again).
absl::StatusOr<Report> run_load(const LoadOptions& options, std::ostream& progress,
                                const std::atomic<bool>* stop = nullptr);

}  // namespace rotsync::load
