#include "load/runner.h"

#include <unistd.h>

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include <google/protobuf/arena.h>

#include "absl/status/status.h"
#include "load/metrics_scrape.h"
#include "load/proc_stat.h"
#include "load/run_state.h"
#include "load/streams.h"
#include "rotsync/client/client.h"
#include "rotsync/v1/rotsync.grpc.pb.h"

namespace rotsync::load {
namespace {

namespace v1 = ::rotsync::v1;
using namespace internal;  // NOLINT: this file is the run those types serve
using std::chrono::microseconds;

const absl::Status& status_of(const absl::Status& s) { return s; }
template <typename T>
absl::Status status_of(const absl::StatusOr<T>& r) {
  return r.status();
}

// Whether the server refused a call for the principal's call or target
// rate (rotsyncd's messages name the setting), which passes with time,
// unlike its stream and room limits.
bool over_a_rate(const absl::Status& s) {
  if (s.code() != absl::StatusCode::kResourceExhausted) return false;
  const std::string m(s.message());
  return m.find("--limit-rpcs-per-s") != std::string::npos ||
         m.find("--limit-targets-per-s") != std::string::npos;
}

struct UnaryCall {
  grpc::ClientContext context;
  v1::SetTargetRequest request;
  v1::SetTargetResponse response;
};

class Run {
 public:
  Run(const LoadOptions& options, std::ostream& progress, const std::atomic<bool>* stop)
      : o_(options), progress_(progress), stop_(stop) {
    report_.config = options;
  }

  absl::StatusOr<Report> execute() {
    client::ConnectOptions connect;
    connect.call_timeout = std::chrono::milliseconds(10'000);
    connect.wait_for_ready = false;
    connect.connect_timeout = std::chrono::milliseconds(5'000);
    if (o_.uses_token()) {
      connect.token = o_.token_file.empty() ? client::static_token(o_.token)
                                            : client::token_file(o_.token_file);
    }
    connect.allow_plaintext_token = o_.allow_plaintext_token;
    if (o_.uses_tls()) {
      client::TlsFiles files;
      files.root_ca_path = o_.tls_ca;
      files.cert_chain_path = o_.tls_cert;
      files.private_key_path = o_.tls_key;
      auto creds = client::tls_credentials(files);
      if (!creds.ok()) return creds.status();
      credentials_ = *std::move(creds);
      connect.credentials = credentials_;
      connect.tls_server_name = o_.tls_server_name;
    }
    // The raw stubs and reactors below use the same token source.
    shared_.token = connect.token;
    shared_.subscription = {o_.encoding == "compact", o_.encoding == "segments",
                            o_.max_error_deg, o_.frame_interval_ticks};
    auto client = client::Client::connect(o_.server, std::move(connect));
    if (!client.ok()) return client.status();
    client_ = std::make_unique<client::Client>(*std::move(client));
    if (o_.server_pid > 0) {
      if (auto m = process_memory(static_cast<pid_t>(o_.server_pid))) {
        report_.server_rss_before_bytes = m->rss_bytes;
      }
    }
    if (absl::Status s = setup(); !s.ok()) {
      cleanup_rooms();
      return s;
    }
    if (const std::uint64_t n = setup_retries_.load(); n > 0 && o_.progress) {
      progress_ << "[setup] " << n
                << " calls were over the server's per-client rate limits and were made "
                   "again (raise --limit-rpcs-per-s for a faster set-up)\n"
                << std::flush;
    }
    if (o_.start_turning) {
      if (absl::Status s = start_turning(); !s.ok()) {
        cleanup_rooms();
        return s;
      }
    }
    open_channels();
    start_streams();
    measure();
    teardown();
    cleanup_rooms();
    finish_report();
    return std::move(report_);
  }

 private:
  bool stop_requested() const { return stop_ != nullptr && stop_->load(); }

  // Whether a steady-clock time is within the measured window.
  bool in_window(std::int64_t steady_us_now) const {
    return steady_us_now >= shared_.measure_start_us.load() &&
           steady_us_now < shared_.measure_end_us.load();
  }

  // A set-up or clean-up call, made again while the server says the
  // principal is over its call or target rate: creating thousands of
  // objects one call each runs into rotsyncd's per-client limits (1,000
  // calls a second by default, shared by every anonymous caller). Waits
  // 10 ms, doubling up to 500 ms, for at most 60 s; any other outcome
  // returns at once. The measured pushes are never retried: there, being
  // refused is a result.
  template <typename Call>
  auto with_backoff(Call call) -> decltype(call()) {
    auto wait = std::chrono::milliseconds(10);
    const auto give_up = SteadyClock::now() + std::chrono::seconds(60);
    for (;;) {
      auto r = call();
      if (!over_a_rate(status_of(r)) || SteadyClock::now() > give_up || stop_requested()) {
        return r;
      }
      setup_retries_.fetch_add(1, std::memory_order_relaxed);
      std::this_thread::sleep_for(wait);
      wait = std::min(wait * 2, std::chrono::milliseconds(500));
    }
  }

  absl::Status setup() {
    for (std::uint32_t r = 0; r < o_.rooms; ++r) {
      auto room = std::make_unique<Room>();
      room->id = o_.room_prefix + std::to_string(r);
      room->index = r;
      std::vector<std::string> ids;
      if (o_.use_existing) {
        auto got = with_backoff([&] { return client_->get_room(room->id); });
        if (!got.ok()) return annotate(got.status(), "room " + room->id);
        if (r == 0) report_.tick_hz = got->tick_hz;
        auto objects = with_backoff([&] { return client_->list_objects(room->id, 1000); });
        if (!objects.ok()) return annotate(objects.status(), "objects of " + room->id);
        for (const client::Object& obj : *objects) ids.push_back(obj.object_id);
      } else {
        auto created = with_backoff([&] { return client_->create_room(room->id, o_.tick_hz); });
        if (!created.ok()) {
          return annotate(created.status(),
                          "creating room " + room->id +
                              (created.status().code() == absl::StatusCode::kAlreadyExists
                                   ? " (use --use-existing or another --room-prefix)"
                                   : ""));
        }
        room->created = true;
        if (r == 0) report_.tick_hz = created->tick_hz;
        rooms_.push_back(std::move(room));
        Room& added = *rooms_.back();
        for (std::uint32_t i = 0; i < o_.objects; ++i) {
          char id[32];
          std::snprintf(id, sizeof id, "o%06u", i);
          ids.emplace_back(id);
        }
        if (absl::Status s = create_objects(added.id, ids); !s.ok()) return s;
        add_slots(added, ids);
        continue;
      }
      rooms_.push_back(std::move(room));
      add_slots(*rooms_.back(), ids);
    }
    return absl::OkStatus();
  }

  // One unary call per object, several at once: a big room is created
  // in seconds rather than minutes. The first error wins.
  absl::Status create_objects(const std::string& room_id, const std::vector<std::string>& ids) {
    const std::size_t workers = std::min<std::size_t>(8, ids.size());
    std::atomic<std::size_t> next{0};
    std::mutex mu;
    absl::Status first_error;
    std::vector<std::thread> threads;
    for (std::size_t w = 0; w < workers; ++w) {
      threads.emplace_back([&] {
        for (;;) {
          const std::size_t i = next.fetch_add(1);
          if (i >= ids.size() || stop_requested()) return;
          {
            std::lock_guard lock(mu);
            if (!first_error.ok()) return;
          }
          client::ObjectCreate spec;
          spec.object_id = ids[i];
          spec.max_speed_rad_per_s = o_.speed_rad_per_s;
          auto obj = with_backoff([&] { return client_->create_object(room_id, spec); });
          if (!obj.ok()) {
            std::lock_guard lock(mu);
            if (first_error.ok()) {
              first_error = annotate(obj.status(), "creating object " + ids[i] + " in " + room_id);
            }
            return;
          }
        }
      });
    }
    for (auto& t : threads) t.join();
    if (first_error.ok() && stop_requested()) return absl::CancelledError("interrupted during setup");
    return first_error;
  }

  // One random target per turning object, in batches well under the
  // server's default --max-batch-targets and message size.
  absl::Status start_turning() {
    std::mt19937_64 rng(o_.seed ^ 0x9e3779b97f4a7c15ull);  // not the pushes' sequence
    constexpr std::size_t kBatch = 5'000;
    for (auto& room : rooms_) {
      client::TargetList batch;
      for (std::size_t i = 0; i < room->slots.size(); ++i) {
        const Quat q = random_quat(rng);
        batch.emplace_back(room->slots[i]->object_id,
                           client::Target::quaternion(math::Quat(q.w, q.x, q.y, q.z)));
        if (batch.size() == kBatch || i + 1 == room->slots.size()) {
          auto done = with_backoff([&] { return client_->batch_set_targets(room->id, batch); });
          if (!done.ok()) return annotate(done.status(), "initial targets for " + room->id);
          batch.clear();
        }
      }
    }
    return absl::OkStatus();
  }

  static absl::Status annotate(const absl::Status& s, const std::string& what) {
    return absl::Status(s.code(), what + ": " + std::string(s.message()));
  }

  void add_slots(Room& room, const std::vector<std::string>& ids) {
    const auto turning = static_cast<std::size_t>(
        std::lround(o_.turning * static_cast<double>(ids.size())));
    report_.objects += ids.size();
    for (std::size_t i = 0; i < turning && i < ids.size(); ++i) {
      auto slot = std::make_unique<PushSlot>();
      slot->object_id = ids[i];
      room.slot_of.emplace(ids[i], static_cast<std::uint32_t>(room.slots.size()));
      room.slots.push_back(std::move(slot));
    }
    report_.turning_objects += room.slots.size();
  }

  void open_channels() {
    for (std::uint32_t i = 0; i < o_.connections; ++i) {
      grpc::ChannelArguments args;
      // Separate subchannels (TCP connections) per channel: without these,
      // channels to one address share a subchannel from the global pool.
      args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
      args.SetInt("rotsync_load.channel_index", static_cast<int>(i));
      args.SetMaxReceiveMessageSize(-1);  // snapshots of big rooms
      if (!o_.tls_server_name.empty()) args.SetSslTargetNameOverride(o_.tls_server_name);
      auto channel = grpc::CreateCustomChannel(
          o_.server, credentials_ ? credentials_ : grpc::InsecureChannelCredentials(), args);
      stubs_.push_back(v1::RotsyncService::NewStub(channel));
      channels_.push_back(std::move(channel));
    }
  }

  v1::RotsyncService::Stub& stub_for(std::size_t n) { return *stubs_[n % stubs_.size()]; }
  grpc::Channel& channel_for(std::size_t n) { return *channels_[n % channels_.size()]; }

  void start_streams() {
    // The rooms' PushTargets streams first: under the server's per-principal
    // stream limit (--limit-streams), the subscribers beyond it are then
    // the ones refused, not a room's one pusher.
    if (o_.push_mode == PushMode::kPush && o_.push_rate > 0) {
      for (std::size_t r = 0; r < rooms_.size(); ++r) {
        auto pusher = std::make_unique<TargetStreamer>(shared_, *rooms_[r]);
        pusher->start(stub_for(r));
        target_streams_.push_back(std::move(pusher));
      }
    }
    std::size_t n = 0;
    for (auto& room : rooms_) {
      for (std::uint32_t s = 0; s < o_.subscribers; ++s, ++n) {
        const Subscriber::Depth depth = s < o_.latency_subscribers ? Subscriber::Depth::kPushes
                                                                   : Subscriber::Depth::kFrames;
        // --reference: the room's first subscriber (a latency one) keeps
        // its decoded states for the comparison.
        const bool tested = o_.reference && s == 0;
        if (o_.push_mode == PushMode::kSync) {
          auto sub = std::make_unique<SyncStreamer>(shared_, *room, depth);
          if (tested) sub->keep_states(kKeptStates, false);
          sub->start(channel_for(n));
          room->subscribers.push_back(sub.get());
          subscribers_.push_back(std::move(sub));
        } else {
          auto sub = std::make_unique<SubscribeReader>(shared_, *room, depth);
          if (tested) sub->keep_states(kKeptStates, false);
          sub->start(channel_for(n));
          room->subscribers.push_back(sub.get());
          subscribers_.push_back(std::move(sub));
        }
        if (tested) {
          // Its reference: PROTO, on the same connection, not in the report.
          auto ref = std::make_unique<SubscribeReader>(shared_, *room, Subscriber::Depth::kPushes);
          ref->keep_states(kKeptStates, true);
          ref->start(channel_for(n));
          pairs_.push_back(ReferencePair{ref.get(), subscribers_.back().get(), {}, {}});
          references_.push_back(std::move(ref));
        }
      }
    }
    // The snapshots: connection set-up is not part of the warm-up.
    const auto deadline = SteadyClock::now() + std::chrono::seconds(10);
    while (shared_.first_frames.load() <
               static_cast<int>(subscribers_.size() + references_.size()) &&
           SteadyClock::now() < deadline && !stop_requested() &&
           shared_.errors.total() < subscribers_.size()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // --- pushing --------------------------------------------------------------

  void push_loop(SteadyClock::time_point t0, SteadyClock::time_point end) {
    std::mt19937_64 rng(o_.seed);
    std::vector<std::pair<Room*, PushSlot*>> all;
    // Interleave rooms so consecutive pushes spread over rooms.
    std::size_t most = 0;
    for (auto& room : rooms_) most = std::max(most, room->slots.size());
    for (std::size_t i = 0; i < most; ++i) {
      for (auto& room : rooms_) {
        if (i < room->slots.size()) all.emplace_back(room.get(), room->slots[i].get());
      }
    }
    if (all.empty()) return;
    const double period_us = 1e6 / o_.push_rate;
    for (std::uint64_t k = 0;; ++k) {
      const auto intended =
          t0 + microseconds(static_cast<std::int64_t>(static_cast<double>(k) * period_us));
      if (intended >= end) break;
      while (SteadyClock::now() < intended) {
        if (stop_pushing_.load()) return;
        std::this_thread::sleep_until(std::min(intended, SteadyClock::now() + std::chrono::milliseconds(50)));
      }
      if (stop_pushing_.load()) return;
      auto [room, slot] = all[k % all.size()];
      const Quat q = random_quat(rng);
      const std::int64_t intended_us = steady_us(intended);
      const std::uint64_t push_id = k + 1;
      if (o_.push_mode == PushMode::kSetTarget) {
        while (in_flight_.load() >= static_cast<int>(o_.max_in_flight)) {
          if (stop_pushing_.load()) return;
          std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
      }
      const bool measured = intended_us >= shared_.measure_start_us.load() &&
                            intended_us < shared_.measure_end_us.load();
      const std::int64_t now_us = steady_us(SteadyClock::now());
      const std::uint64_t lag = positive_us(now_us - intended_us);
      if (in_window(now_us)) sent_in_window_.fetch_add(1, std::memory_order_relaxed);
      if (measured) {
        pushes_sent_.fetch_add(1, std::memory_order_relaxed);
        std::uint64_t prev = send_lag_max_us_.load();
        while (prev < lag && !send_lag_max_us_.compare_exchange_weak(prev, lag)) {
        }
      }
      const PendingTarget pending{slot, push_id, q};
      switch (o_.push_mode) {
        case PushMode::kSetTarget: {
          room->publish(*slot, push_id, q, intended_us, wall_now_us());
          send_unary(*room, pending, k);
          break;
        }
        case PushMode::kPush: {
          room->publish(*slot, push_id, q, intended_us, 0);
          target_streams_[room->index]->push(pending);
          break;
        }
        case PushMode::kSync: {
          room->publish(*slot, push_id, q, intended_us, 0);
          const std::uint64_t n = room->sync_round_robin.fetch_add(1);
          room->subscribers[n % room->subscribers.size()]->push(pending);
          break;
        }
      }
    }
  }

  void send_unary(Room& room, const PendingTarget& t, std::uint64_t k) {
    auto* call = new UnaryCall;
    call->request.set_room_id(room.id);
    call->request.set_object_id(t.slot->object_id);
    v1::ObjectTarget scratch;
    fill_target(scratch, t);
    *call->request.mutable_target() = scratch.target();
    call->context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    authorize(shared_, call->context);
    in_flight_.fetch_add(1);
    stub_for(k).async()->SetTarget(&call->context, &call->request, &call->response,
                                   [this, call](grpc::Status status) {
                                     if (!status.ok()) {
                                       shared_.errors.add(code_name(status.error_code()));
                                     } else if (in_window(steady_us(SteadyClock::now()))) {
                                       completed_in_window_.fetch_add(1, std::memory_order_relaxed);
                                     }
                                     delete call;
                                     std::lock_guard lock(in_flight_mu_);
                                     in_flight_.fetch_sub(1);
                                     in_flight_cv_.notify_all();
                                   });
  }

  // --- measuring ------------------------------------------------------------

  // --reference: per room, a PROTO stream and the subscriber compared with
  // it (the collector thread owns the states).
  static constexpr std::size_t kKeptStates = 512;
  struct ReferencePair {
    Subscriber* reference;
    Subscriber* tested;
    std::map<std::uint64_t, Subscriber::TickState> reference_states;
    std::deque<Subscriber::TickState> pending;
  };

  // Drains every subscriber into `interval`; per-subscriber frame counts
  // are added to frames_per_subscriber when `measured`.
  void drain_all(Interval& interval, bool measured) {
    for (std::size_t i = 0; i < subscribers_.size(); ++i) {
      const std::uint64_t frames = subscribers_[i]->drain(interval);
      if (measured) report_.frames_per_subscriber[i] += frames;
    }
    // The references' frames and bytes are not the run's.
    Interval ignored;
    for (auto& r : references_) r->drain(ignored);
    for (ReferencePair& pair : pairs_) compare(pair, measured);
  }

  // --reference: the tested stream's states against the reference's at the
  // same tick (the reference's last frame at or before it: a PROTO stream
  // sends nothing for a tick that changed nothing). Outside the measured
  // time, states are dropped.
  void compare(ReferencePair& pair, bool measured) {
    for (Subscriber::TickState& st : pair.reference->take_states()) {
      pair.reference_states[st.tick] = std::move(st);
    }
    for (Subscriber::TickState& st : pair.tested->take_states()) {
      pair.pending.push_back(std::move(st));
    }
    if (!measured) {
      pair.pending.clear();
      return;
    }
    auto& ref = pair.reference_states;
    while (!pair.pending.empty() && !ref.empty()) {
      const Subscriber::TickState& t = pair.pending.front();
      if (ref.rbegin()->first < t.tick) break;  // the reference has not got there yet
      auto it = ref.upper_bound(t.tick);
      if (it != ref.begin()) {
        const Subscriber::TickState& r = (--it)->second;
        for (std::size_t i = 0; i < t.q.size() && i < r.q.size(); ++i) {
          if (std::isnan(t.q[i].x) || std::isnan(r.q[i].x)) continue;
          const double dot = static_cast<double>(t.q[i].x) * static_cast<double>(r.q[i].x) +
                             static_cast<double>(t.q[i].y) * static_cast<double>(r.q[i].y) +
                             static_cast<double>(t.q[i].z) * static_cast<double>(r.q[i].z) +
                             static_cast<double>(t.q[i].w) * static_cast<double>(r.q[i].w);
          const double deg = 2 * std::acos(std::min(1.0, std::abs(dot))) * 57.29577951308232;
          report_.decoded_error_udeg.record(static_cast<std::uint64_t>(std::llround(deg * 1e6)));
        }
        report_.decoded_error_bound_deg = std::max(report_.decoded_error_bound_deg, t.max_error_deg);
      }
      pair.pending.pop_front();
    }
    // The reference's states a pending one may still need: from the oldest
    // pending tick's predecessor on.
    const std::uint64_t keep_from = pair.pending.empty() ? (ref.empty() ? 0 : ref.rbegin()->first)
                                                         : pair.pending.front().tick;
    auto first_kept = ref.upper_bound(keep_from);
    if (first_kept != ref.begin()) --first_kept;
    ref.erase(ref.begin(), first_kept);
  }

  bool sleep_until(SteadyClock::time_point t) {
    while (SteadyClock::now() < t) {
      if (stop_requested()) return false;
      std::this_thread::sleep_until(std::min(t, SteadyClock::now() + std::chrono::milliseconds(50)));
    }
    return !stop_requested();
  }

  // One line: the last interval's rates, the p99 gap over the phase so far
  // (the warm-up shows its last second), the last interval's p99
  // push-to-visible ("-" while nothing was measured) and the errors so far.
  void progress_line(bool warmup, double t, const Interval& last, double interval_s,
                     const Histogram& gap_so_far) {
    if (!o_.progress) return;
    char when[64];
    if (warmup) {
      std::snprintf(when, sizeof when, "warm-up %5.1fs", t);
    } else {
      std::snprintf(when, sizeof when, "%6.1f/%.1fs", t, o_.duration_s);
    }
    char p2v[32];
    if (last.push_to_visible.empty()) {
      std::snprintf(p2v, sizeof p2v, "%7s   ", "-");
    } else {
      std::snprintf(p2v, sizeof p2v, "%7.2f ms", us_to_ms(last.push_to_visible.percentile(99)));
    }
    char ended[48] = "";
    if (const int n = shared_.streams_ended_early.load(); n > 0) {
      std::snprintf(ended, sizeof ended, "  streams ended: %d", n);
    }
    char line[320];
    std::snprintf(line, sizeof line,
                  "[%s] frames/s %9.1f  updates/s %11.0f  p99 gap %7.2f ms  p99 "
                  "push-to-visible %s  errors %llu%s\n",
                  when, interval_s > 0 ? static_cast<double>(last.frames) / interval_s : 0.0,
                  interval_s > 0 ? static_cast<double>(last.updates) / interval_s : 0.0,
                  us_to_ms(gap_so_far.percentile(99)), p2v,
                  static_cast<unsigned long long>(shared_.errors.total()), ended);
    progress_ << line << std::flush;
  }

  void measure() {
    report_.frames_per_subscriber.assign(subscribers_.size(), 0);
    const auto t_start = SteadyClock::now();
    const auto warmup = microseconds(static_cast<std::int64_t>(o_.warmup_s * 1e6));
    const auto duration = microseconds(static_cast<std::int64_t>(o_.duration_s * 1e6));
    const auto measure_start = t_start + warmup;
    const auto measure_end = measure_start + duration;
    shared_.measure_start_us.store(steady_us(measure_start));
    shared_.measure_end_us.store(steady_us(measure_end));

    if (o_.push_rate > 0) {
      pusher_ = std::thread([this, t_start, measure_end] { push_loop(t_start, measure_end); });
    }

    // Warm-up: drain and show, keep nothing.
    bool running = true;
    auto last = t_start;
    for (int k = 1; running; ++k) {
      const auto t = std::min(t_start + std::chrono::seconds(k), measure_start);
      running = sleep_until(t);
      Interval interval;
      drain_all(interval, false);
      if (t < measure_start || o_.warmup_s > 0) {
        progress_line(true, std::chrono::duration<double>(t - t_start).count(), interval,
                      std::chrono::duration<double>(t - last).count(), interval.gap);
      }
      last = t;
      if (t >= measure_start) break;
    }
    const std::uint64_t errors_at_start = shared_.errors.total();
    const auto server_cpu_start =
        o_.server_pid > 0 ? process_cpu_seconds(static_cast<pid_t>(o_.server_pid)) : std::nullopt;
    const auto client_cpu_start = process_cpu_seconds(::getpid());
    if (!o_.metrics.empty()) {
      auto m = scrape_metrics(o_.metrics);
      if (m.ok()) {
        metrics_before_ = *m;
      } else {
        report_.server_error = std::string(m.status().message());
      }
    }

    Interval total;
    std::uint64_t errors_seen = errors_at_start;
    auto actual_end = measure_start;
    last = measure_start;
    auto last_resume = measure_start;
    for (int k = 1; running; ++k) {
      auto t = std::min(measure_start + std::chrono::seconds(k), measure_end);
      running = sleep_until(t);
      if (running && o_.resume_s > 0 && t < measure_end &&
          t - last_resume >= std::chrono::duration<double>(o_.resume_s)) {
        for (auto& sub : subscribers_) sub->resume();
        last_resume = t;
      }
      if (!running) t = std::min(SteadyClock::now(), measure_end);
      Interval interval;
      drain_all(interval, true);
      SeriesPoint p;
      p.t_s = std::chrono::duration<double>(t - measure_start).count();
      p.interval_s = std::chrono::duration<double>(t - last).count();
      p.frames = interval.frames;
      p.object_updates = interval.updates;
      p.bytes = interval.bytes;
      p.visible = interval.push_to_visible.count();
      const std::uint64_t pushes_now = pushes_sent_.load();
      p.pushes = pushes_now - pushes_reported_;
      pushes_reported_ = pushes_now;
      const std::uint64_t errors_now = shared_.errors.total();
      p.errors = errors_now - errors_seen;
      errors_seen = errors_now;
      p.gap_p99_ms = us_to_ms(interval.gap.percentile(99));
      p.push_to_visible_p99_ms = us_to_ms(interval.push_to_visible.percentile(99));
      p.staleness_p99_ms = us_to_ms(interval.staleness.percentile(99));
      report_.series.push_back(p);
      Interval copy_for_line;
      copy_for_line.frames = interval.frames;
      copy_for_line.updates = interval.updates;
      copy_for_line.push_to_visible = interval.push_to_visible;
      total.merge_and_reset(interval);
      progress_line(false, p.t_s, copy_for_line, p.interval_s, total.gap);
      last = t;
      actual_end = t;
      if (t >= measure_end) break;
    }
    // The end scrape and CPU readings first, as close to the end as can be.
    if (!o_.metrics.empty() && report_.server_error.empty()) {
      auto m = scrape_metrics(o_.metrics);
      if (m.ok()) {
        report_.server = tick_stats_between(metrics_before_, *m);
      } else {
        report_.server_error = std::string(m.status().message());
      }
    }
    if (server_cpu_start) {
      if (auto now = process_cpu_seconds(static_cast<pid_t>(o_.server_pid))) {
        report_.server_cpu_s = *now - *server_cpu_start;
      }
    }
    if (o_.server_pid > 0) {
      if (auto m = process_memory(static_cast<pid_t>(o_.server_pid))) {
        report_.server_rss_bytes = m->rss_bytes;
        report_.server_peak_rss_bytes = m->peak_rss_bytes;
      }
    }
    if (client_cpu_start) {
      if (auto now = process_cpu_seconds(::getpid())) report_.client_cpu_s = *now - *client_cpu_start;
    }
    // Pushes intended after an early stop were never due.
    shared_.measure_end_us.store(steady_us(actual_end));
    // A push sent just before the end shows up a tick or two later: wait
    // that long and keep only those push-to-visible samples, so the last
    // pushes are not reported as never visible. Frames and gaps of this
    // tail are outside the measured time and dropped.
    if (o_.push_rate > 0 && !stop_requested()) {
      const double periods_s = 3.0 / std::max(report_.tick_hz, 1.0);
      std::this_thread::sleep_for(microseconds(
          static_cast<std::int64_t>(std::max(periods_s, 0.05) * 1e6)));
      Interval tail;
      drain_all(tail, false);
      total.push_to_visible.merge(tail.push_to_visible);
    }
    report_.duration_s = std::chrono::duration<double>(actual_end - measure_start).count();
    report_.frames = total.frames;
    report_.object_updates = total.updates;
    report_.bytes = total.bytes;
    report_.wire_bytes = total.wire_bytes;
    report_.gap = std::move(total.gap);
    report_.staleness = std::move(total.staleness);
    report_.push_to_visible = std::move(total.push_to_visible);
    report_.resumes = shared_.resumes.load();
    report_.resumes_coalesced = shared_.resumes_coalesced.load();
    report_.resumes_snapshot = shared_.resumes_snapshot.load();

  }

  // --- teardown -------------------------------------------------------------

  void teardown() {
    stop_pushing_.store(true);
    if (pusher_.joinable()) pusher_.join();
    report_.pushes_sent = pushes_sent_.load();
    report_.pushes_sent_in_window = sent_in_window_.load();
    report_.set_targets_completed_in_window = completed_in_window_.load();
    report_.pushes_visible = shared_.pushes_visible.load();
    report_.push_send_lag_max_us = send_lag_max_us_.load();
    {
      std::unique_lock lock(in_flight_mu_);
      in_flight_cv_.wait_for(lock, std::chrono::seconds(10), [&] { return in_flight_.load() == 0; });
    }
    shared_.stopping.store(true);
    for (auto& t : target_streams_) t->close();
    for (auto& s : subscribers_) s->cancel();
    for (auto& r : references_) r->cancel();
    if (!target_streams_.empty() && !shared_.streams.wait_all(std::chrono::seconds(5))) {
      for (auto& t : target_streams_) t->cancel();
    }
    if (!shared_.streams.wait_all(std::chrono::seconds(10))) {
      // gRPC still holds some reactors: they must outlive it, so leak them
      // rather than free memory gRPC may still touch.
      shared_.errors.add("CLIENT_STREAMS_NOT_CLOSED");
      for (auto& s : subscribers_) s.release();
      for (auto& r : references_) r.release();
      for (auto& t : target_streams_) t.release();
    }
    if (in_flight_.load() != 0) shared_.errors.add("CLIENT_CALLS_NOT_FINISHED");
  }

  void cleanup_rooms() {
    if (!client_) return;
    for (auto& room : rooms_) {
      if (!room->created) continue;
      if (absl::Status s = with_backoff([&] { return client_->delete_room(room->id); });
          !s.ok()) {
        shared_.errors.add(std::string(code_name(static_cast<int>(s.code()))) + " (cleanup)");
      }
      room->created = false;
    }
  }

  void finish_report() {
    report_.setup_retries = setup_retries_.load();
    report_.rooms = rooms_.size();
    report_.subscribers = subscribers_.size();
    report_.errors = shared_.errors.snapshot();
  }

  const LoadOptions& o_;
  std::ostream& progress_;
  const std::atomic<bool>* stop_;
  Report report_;
  Shared shared_;
  std::unique_ptr<client::Client> client_;
  std::shared_ptr<grpc::ChannelCredentials> credentials_;  // null: plaintext
  std::atomic<std::uint64_t> setup_retries_{0};
  std::vector<std::unique_ptr<Room>> rooms_;
  std::vector<std::unique_ptr<v1::RotsyncService::Stub>> stubs_;
  std::vector<std::shared_ptr<grpc::Channel>> channels_;  // the stubs' channels
  // Destroyed before rooms_ (declared after it): reactors refer to rooms.
  std::vector<std::unique_ptr<Subscriber>> subscribers_;
  // --reference (see ReferencePair).
  std::vector<std::unique_ptr<Subscriber>> references_;
  std::vector<ReferencePair> pairs_;
  std::vector<std::unique_ptr<TargetStreamer>> target_streams_;
  std::thread pusher_;
  std::atomic<bool> stop_pushing_{false};
  std::atomic<std::uint64_t> pushes_sent_{0};
  std::atomic<std::uint64_t> sent_in_window_{0};
  std::atomic<std::uint64_t> completed_in_window_{0};
  std::uint64_t pushes_reported_ = 0;
  std::atomic<std::uint64_t> send_lag_max_us_{0};
  std::atomic<int> in_flight_{0};
  std::mutex in_flight_mu_;
  std::condition_variable in_flight_cv_;
  ServerMetrics metrics_before_;
};

}  // namespace

absl::StatusOr<Report> run_load(const LoadOptions& options, std::ostream& progress,
                                const std::atomic<bool>* stop) {
  if (std::string why = options.validate(); !why.empty()) {
    return absl::InvalidArgumentError(why);
  }
  Run run(options, progress, stop);
  return run.execute();
}

}  // namespace rotsync::load
