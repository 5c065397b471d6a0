// watch: prints a room's frames as they come, until --count, --duration,
// SIGINT or SIGTERM, or the end of the stream.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <CLI/CLI.hpp>

#include "cli/args.h"
#include "cli/rpc_common.h"
#include "cli/rpc_output.h"
#include "cli/rpc_subcommands.h"
#include "cli/run.h"
#include "rotsync/client/client.h"
#include "rotsync/math/euler.h"

namespace rotsync::cli::rpc_internal {

using client::Client;

namespace {

// Stops a watch on SIGINT, SIGTERM or after --duration. The signals are
// blocked in every thread (the constructor runs before gRPC starts its
// threads, which inherit the mask) and taken by one thread with
// sigtimedwait, which then cancels the subscription: no signal handler, and
// nothing async-signal-unsafe runs in one.
class WatchStopper {
 public:
  WatchStopper() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
  }
  WatchStopper(const WatchStopper&) = delete;
  WatchStopper& operator=(const WatchStopper&) = delete;

  ~WatchStopper() { finish(); }

  // Ends the waiting thread and joins it; stop() is not called after this
  // returns.
  void finish() {
    if (!thread_.joinable()) return;
    if (!fired_.exchange(true)) {
      // The watch ended first: wake the waiting thread with a signal
      // directed at it alone (it is blocked there, so sigtimedwait takes it).
      pthread_kill(thread_.native_handle(), SIGTERM);
    }
    thread_.join();
  }

  // Calls stop() (once) on a signal, or after `duration` if set.
  void start(std::optional<std::chrono::duration<double>> duration,
             std::function<void()> stop) {
    thread_ = std::thread([this, duration, stop = std::move(stop)] {
      timespec ts{};
      if (duration) {
        const auto ns =
            std::chrono::duration_cast<std::chrono::nanoseconds>(*duration);
        ts.tv_sec = static_cast<std::time_t>(ns.count() / 1'000'000'000);
        ts.tv_nsec = static_cast<long>(ns.count() % 1'000'000'000);
      }
      for (;;) {
        const int r = duration ? sigtimedwait(&signals_, nullptr, &ts)
                               : sigwaitinfo(&signals_, nullptr);
        if (r >= 0 || errno == EAGAIN) break;  // a signal, or the duration
        // EINTR: interrupted by some other signal; wait again. (With a
        // duration this restarts the wait; other signals are not expected.)
      }
      if (!fired_.exchange(true)) {
        stopped_ = true;
        stop();
      }
    });
  }

  // True when a signal or the duration (not the stream) ended the watch.
  bool stopped() const noexcept { return stopped_.load(); }

 private:
  sigset_t signals_{};
  std::thread thread_;
  std::atomic<bool> fired_{false};
  std::atomic<bool> stopped_{false};
};

}  // namespace

void add_watch(CLI::App& app, const Env& env) {
  struct Options {
    Common common;
    std::string room;
    Words objects;
    std::string euler;
    std::string count;
    std::string duration;
    std::string encoding = "proto";
    std::string max_error_deg;
    std::string interval;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("watch", "Print a room's frames as they come");
  add_notes(cmd,
            "One line per frame: first a snapshot of every (requested) "
            "object, then a delta\nper tick with the objects that turned, "
            "or a coalesced frame after falling behind:\n"
            "  tick 1234 delta 2 objects: a (x y z w) b (x y z w); removed: c\n"
            "--json prints one JSON document per frame: {\"room_id\", "
            "\"tick\", \"server_time\"\n(RFC 3339), \"kind\" (snapshot, "
            "delta, coalesced), \"objects\": [{\"id\", \"quat\":\n{x, y, z, "
            "w}, \"euler\" (with --euler: {sequence, angles, gimbal_lock, "
            "unit})}],\n\"removed\": [ids]}; with --encoding compact or segments also "
            "\"component_bits\" and\n\"max_error_deg\", and each turning object of a "
            "segments frame a \"turn\":\n{origin_tick, arrival_tick, start, target, "
            "fraction_per_step}.\n"
            "Ends after --count frames, after --duration seconds, on SIGINT "
            "or SIGTERM\n(exit status 0), or when the server ends the stream "
            "(deleted room: NOT_FOUND).");
  cmd->add_option("room", o->room, "The room's id")
      ->required()
      ->option_text("ROOM REQUIRED");
  cmd->add_option("--objects", o->objects,
                  "Only these objects (comma-separated ids); default all, "
                  "including later ones")
      ->delimiter(',')
      ->option_text("A,B,...");
  cmd->add_option("--euler", o->euler,
                  "Also print Euler angles (degrees) in this sequence, e.g. "
                  "YXZ")
      ->option_text("SEQ");
  cmd->add_option("--encoding", o->encoding,
                  "proto (ids, floats), compact (smallest-three by index) or segments "
                  "(each turn once; objects at their frame's tick, turns with their "
                  "arrival)")
      ->check(CLI::IsMember({"proto", "compact", "segments"}))
      ->option_text("ENC");
  cmd->add_option("--max-error-deg", o->max_error_deg,
                  "compact and segments: the largest orientation error, degrees "
                  "(default 0.3)")
      ->option_text("DEG");
  cmd->add_option("--frame-interval-ticks", o->interval,
                  "A frame every N ticks, with everything changed since the last")
      ->option_text("N");
  cmd->add_option("--count", o->count, "Stop after N frames")->option_text("N");
  cmd->add_option("--duration", o->duration, "Stop after S seconds")
      ->option_text("S");
  add_common(cmd, o->common);
  set_body(cmd, env, [o, env] {
    std::uint64_t count = 0;  // 0: no limit
    if (!o->count.empty()) {
      count = parse_count(o->count, "--count", UINT64_MAX);
      if (count == 0) throw UsageError("--count", "must be at least 1, got '0'");
    }
    std::optional<std::chrono::duration<double>> duration;
    if (!o->duration.empty()) {
      const double s = parse_number(o->duration, "--duration");
      if (!(std::isfinite(s) && s > 0 && s < 1e9)) {
        throw UsageError("--duration",
                         "must be a number of seconds above 0 and below 1e9, "
                         "got '" + o->duration + "'");
      }
      duration = std::chrono::duration<double>(s);
    }
    if (!o->euler.empty()) {
      auto seq = math::EulerSequence::parse(o->euler);
      if (!seq) throw UsageError("--euler", seq.error().message);
    }
    for (const std::string& id : o->objects) {
      if (id.empty()) throw UsageError("--objects", "an empty object id");
    }
    client::SubscribeOptions options{.object_ids = o->objects, .euler_sequence = o->euler};
    options.encoding = o->encoding == "compact"    ? client::FrameEncoding::kCompact
                       : o->encoding == "segments" ? client::FrameEncoding::kSegments
                                                   : client::FrameEncoding::kProto;
    if (!o->max_error_deg.empty()) {
      if (options.encoding == client::FrameEncoding::kProto) {
        throw UsageError("--max-error-deg", "only with --encoding compact or segments");
      }
      options.max_error_deg = parse_number(o->max_error_deg, "--max-error-deg");
    }
    if (!o->interval.empty()) {
      options.frame_interval_ticks =
          static_cast<std::uint32_t>(parse_count(o->interval, "--frame-interval-ticks", 240));
    }

    WatchStopper stopper;  // before any gRPC thread exists
    const Client c = connect(o->common);
    client::Subscription sub = c.subscribe(o->room, std::move(options));
    stopper.start(duration, [&sub] { sub.cancel(); });
    // However the loop ends, the stopper must be done with `sub` before
    // `sub` goes away.
    struct Disarm {
      WatchStopper& stopper;
      ~Disarm() { stopper.finish(); }
    } disarm{stopper};
    std::uint64_t seen = 0;
    while (std::optional<client::Frame> frame = sub.next()) {
      print(env, o->common.json, json_frame(*frame), human_frame(*frame));
      if (count != 0 && ++seen >= count) return;  // sub cancels as it goes
    }
    stopper.finish();
    if (stopper.stopped()) return;
    or_fail(sub.status());
  });
}

}  // namespace rotsync::cli::rpc_internal
