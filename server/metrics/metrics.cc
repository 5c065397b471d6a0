#include "server/metrics/metrics.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include <absl/status/status.h>
#include <prometheus/exposer.h>
#include <prometheus/metric_family.h>

namespace rotsync::metrics {
namespace {

// Same order as the service's rpcs in proto/rotsync/v1/rotsync.proto.
constexpr std::array<std::string_view, Metrics::kMethods> kMethodNames = {
    "CreateRoom",   "GetRoom",   "ListRooms",      "DeleteRoom",      "CreateObject",
    "GetObject",    "ListObjects", "DeleteObject", "SetObjectSpeed",  "SetTarget",
    "BatchSetTargets", "PushTargets", "Subscribe", "Sync",
};

// Indexed by grpc::StatusCode / absl::StatusCode number.
constexpr std::array<std::string_view, Metrics::kCodes> kCodeNames = {
    "OK",
    "CANCELLED",
    "UNKNOWN",
    "INVALID_ARGUMENT",
    "DEADLINE_EXCEEDED",
    "NOT_FOUND",
    "ALREADY_EXISTS",
    "PERMISSION_DENIED",
    "RESOURCE_EXHAUSTED",
    "FAILED_PRECONDITION",
    "ABORTED",
    "OUT_OF_RANGE",
    "UNIMPLEMENTED",
    "INTERNAL",
    "UNAVAILABLE",
    "DATA_LOSS",
    "UNAUTHENTICATED",
};
constexpr std::size_t kUnknownCode = 2;

constexpr std::array<std::string_view, 3> kStreamKindNames = {"subscribe", "sync",
                                                              "push_targets"};
constexpr std::size_t kNoIndex = ~std::size_t{0};

template <std::size_t N>
std::size_t index_of(const std::array<std::string_view, N>& names, std::string_view name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) return i;
  }
  return kNoIndex;
}

prometheus::Histogram::BucketBoundaries duration_buckets() {
  // From whole microseconds, so each bound is the double nearest its
  // decimal value (8e-05, not 8.000000000000001e-05) and renders short.
  prometheus::Histogram::BucketBoundaries bounds;
  for (int k = 0; k <= 17; ++k) {
    bounds.push_back(static_cast<double>(std::int64_t{10} << k) / 1e6);
  }
  return bounds;
}

double seconds(core::Nanos d) {
  // A clock read racing the deadline can give a few nanoseconds below 0;
  // a histogram sum must not shrink.
  return std::max(0.0, std::chrono::duration<double>(d).count());
}

prometheus::Counter& add_counter(prometheus::Registry& registry, const std::string& name,
                                 const std::string& help) {
  return prometheus::BuildCounter().Name(name).Help(help).Register(registry).Add({});
}

prometheus::Gauge& add_gauge(prometheus::Registry& registry, const std::string& name,
                             const std::string& help) {
  return prometheus::BuildGauge().Name(name).Help(help).Register(registry).Add({});
}

prometheus::Histogram& add_duration_histogram(prometheus::Registry& registry,
                                              const std::string& name,
                                              const std::string& help) {
  return prometheus::BuildHistogram()
      .Name(name)
      .Help(help)
      .Register(registry)
      .Add({}, duration_buckets());
}

}  // namespace

// What an Exposer holds (weakly): owns everything a scrape touches, so a
// scrape in flight stays valid even while Metrics is being destroyed.
class Metrics::ScrapeView final : public prometheus::Collectable {
 public:
  explicit ScrapeView(std::shared_ptr<prometheus::Registry> registry)
      : registry_(std::move(registry)),
        rooms_(add_gauge(*registry_, "rotsync_rooms",
                         "Rooms on this server (count, read at scrape time).")),
        objects_(add_gauge(*registry_, "rotsync_objects",
                           "Objects in all rooms (count, read at scrape time).")),
        moving_(add_gauge(*registry_, "rotsync_moving_objects",
                          "Objects still turning toward their target (count, read at "
                          "scrape time).")) {}

  void set_source(std::function<StateTotals()> source) {
    std::lock_guard lock(mu_);
    source_ = std::move(source);
  }

  std::vector<prometheus::MetricFamily> Collect() const override {
    {
      std::lock_guard lock(mu_);
      if (source_) {
        const StateTotals totals = source_();
        rooms_.Set(static_cast<double>(totals.rooms));
        objects_.Set(static_cast<double>(totals.objects));
        moving_.Set(static_cast<double>(totals.moving));
      }
    }
    return registry_->Collect();
  }

 private:
  const std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Gauge& rooms_;
  prometheus::Gauge& objects_;
  prometheus::Gauge& moving_;
  mutable std::mutex mu_;
  std::function<StateTotals()> source_;  // guarded by mu_
};

Metrics::Metrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      scrape_(std::make_shared<ScrapeView>(registry_)) {
  auto& r = *registry_;
  tick_lateness_ = &add_duration_histogram(
      r, "rotsync_tick_lateness_seconds",
      "Seconds from a tick's deadline to the start of its work, per room tick.");
  tick_work_ = &add_duration_histogram(
      r, "rotsync_tick_work_seconds",
      "Seconds a tick held its room (apply commands, step, encode the frame).");
  ticks_ = &add_counter(r, "rotsync_ticks_total", "Room ticks run (count, all rooms).");
  missed_ticks_ = &add_counter(
      r, "rotsync_missed_ticks_total",
      "Tick deadlines skipped because a room's tick ran a period or more late (count).");
  commands_applied_ = &add_counter(r, "rotsync_target_commands_applied_total",
                                   "Target commands applied by room ticks (count).");

  open_streams_family_ = &prometheus::BuildGauge()
                              .Name("rotsync_open_streams")
                              .Help("Open streaming RPCs by kind (count).")
                              .Register(r);
  for (std::size_t i = 0; i < kStreamKinds; ++i) {
    open_streams_[i] = &open_streams_family_->Add({{"kind", std::string(kStreamKindNames[i])}});
  }

  frames_sent_ = &add_counter(r, "rotsync_frames_sent_total",
                              "Frames written to subscriber streams, snapshots included "
                              "(count).");
  frame_bytes_sent_ = &add_counter(r, "rotsync_frame_bytes_sent_total",
                                   "Serialized bytes of the frames written to subscriber "
                                   "streams (bytes).");
  coalesced_frames_ = &add_counter(r, "rotsync_coalesced_frames_total",
                                   "Frames that merged several ticks for a stream that "
                                   "fell behind (count).");
  snapshot_frames_ = &add_counter(r, "rotsync_snapshot_frames_total",
                                  "Full-room snapshot frames written to subscriber "
                                  "streams (count).");
  targets_accepted_ = &add_counter(r, "rotsync_targets_accepted_total",
                                   "Targets accepted from clients (count).");

  auth_failures_family_ =
      &prometheus::BuildCounter()
           .Name("rotsync_auth_failures_total")
           .Help("Calls refused for their credentials (reason: missing, expired, bad_signature, "
                 "...) or their permissions (permission_denied) (count).")
           .Register(r);
  rate_limited_family_ = &prometheus::BuildCounter()
                              .Name("rotsync_rate_limited_total")
                              .Help("Calls refused and stream messages held back by a "
                                    "per-client limit (limit: rpcs, targets, streams, rooms, "
                                    "pending) (count).")
                              .Register(r);
  key_reloads_family_ = &prometheus::BuildCounter()
                             .Name("rotsync_auth_key_reloads_total")
                             .Help("Reloads of the token key file (result: ok, error; an "
                                   "error keeps the keys in use) (count).")
                             .Register(r);
  tls_reloads_family_ = &prometheus::BuildCounter()
                             .Name("rotsync_tls_reloads_total")
                             .Help("Reloads of the TLS certificate files (result: ok, error; "
                                   "an error keeps the certificate in use) (count).")
                             .Register(r);

  rpcs_family_ = &prometheus::BuildCounter()
                      .Name("rotsync_rpcs_total")
                      .Help("Finished RPCs by method and gRPC status code name (count).")
                      .Register(r);
}

Metrics::~Metrics() = default;

std::shared_ptr<prometheus::Registry> Metrics::registry() const { return registry_; }

std::shared_ptr<prometheus::Collectable> Metrics::collectable() const { return scrape_; }

void Metrics::on_tick(const runtime::TickReport& report) {
  tick_lateness_->Observe(seconds(report.stats.lateness));
  tick_work_->Observe(seconds(report.work));
  ticks_->Increment();
  if (report.stats.missed != 0) {
    missed_ticks_->Increment(static_cast<double>(report.stats.missed));
  }
  if (report.stats.commands != 0) {
    commands_applied_->Increment(static_cast<double>(report.stats.commands));
  }
}

void Metrics::set_state_source(std::function<StateTotals()> source) {
  scrape_->set_source(std::move(source));
}

void Metrics::stream_opened(std::string_view kind) {
  if (const std::size_t i = index_of(kStreamKindNames, kind); i != kNoIndex) {
    open_streams_[i]->Increment();
  } else {
    open_streams_family_->Add({{"kind", std::string(kind)}}).Increment();
  }
}

void Metrics::stream_closed(std::string_view kind) {
  if (const std::size_t i = index_of(kStreamKindNames, kind); i != kNoIndex) {
    open_streams_[i]->Decrement();
  } else {
    open_streams_family_->Add({{"kind", std::string(kind)}}).Decrement();
  }
}

void Metrics::frame_sent(std::size_t bytes, bool coalesced) {
  frames_sent_->Increment();
  frame_bytes_sent_->Increment(static_cast<double>(bytes));
  if (coalesced) coalesced_frames_->Increment();
}

void Metrics::snapshot_sent(std::size_t bytes) {
  frames_sent_->Increment();
  frame_bytes_sent_->Increment(static_cast<double>(bytes));
  snapshot_frames_->Increment();
}

prometheus::Counter& Metrics::rpc_counter(std::size_t method, std::size_t code) {
  std::atomic<prometheus::Counter*>& slot = rpcs_[method][code];
  // Acquire pairs with the release below: the counter was constructed by
  // whichever thread created the series.
  prometheus::Counter* counter = slot.load(std::memory_order_acquire);
  if (counter == nullptr) {
    counter = &rpcs_family_->Add({{"method", std::string(kMethodNames[method])},
                                  {"code", std::string(kCodeNames[code])}});
    slot.store(counter, std::memory_order_release);
  }
  return *counter;
}

void Metrics::rpc_finished(std::string_view method, int code) {
  const std::size_t c = code >= 0 && static_cast<std::size_t>(code) < kCodes
                            ? static_cast<std::size_t>(code)
                            : kUnknownCode;
  if (const std::size_t m = index_of(kMethodNames, method); m != kNoIndex) {
    rpc_counter(m, c).Increment();
  } else {
    rpcs_family_->Add({{"method", std::string(method)}, {"code", std::string(kCodeNames[c])}})
        .Increment();
  }
}

void Metrics::auth_failure(std::string_view reason) {
  auth_failures_family_->Add({{"reason", std::string(reason)}}).Increment();
}

void Metrics::rate_limited(std::string_view limit) {
  rate_limited_family_->Add({{"limit", std::string(limit)}}).Increment();
}

void Metrics::auth_keys_reloaded(bool ok) {
  key_reloads_family_->Add({{"result", ok ? "ok" : "error"}}).Increment();
}

void Metrics::tls_reloaded(bool ok) {
  tls_reloads_family_->Add({{"result", ok ? "ok" : "error"}}).Increment();
}

void Metrics::targets_accepted(std::size_t n) {
  targets_accepted_->Increment(static_cast<double>(n));
}

namespace {

bool is_host_name(std::string_view host) {
  if (host.empty() || host.size() > 253) return false;
  return std::all_of(host.begin(), host.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
           ch == '.' || ch == '-';
  });
}

bool looks_numeric_v4(std::string_view host) {
  return std::all_of(host.begin(), host.end(),
                     [](char ch) { return (ch >= '0' && ch <= '9') || ch == '.'; });
}

struct Endpoint {
  int family;          // AF_INET or AF_INET6
  std::string ip;      // numeric, no brackets
  std::uint16_t port;
};

// civetweb reads "listening_ports" as a comma-separated list with option
// suffixes ('s' for TLS, 'r' for redirect, a leading '+' for dual stack),
// so only a strictly checked host:port is handed on, with a host name
// resolved here (the shutdown wake-up below needs a numeric address).
absl::StatusOr<Endpoint> parse_endpoint(const std::string& address) {
  const auto bad = [&](std::string_view why) {
    return absl::InvalidArgumentError("metrics address \"" + address + "\" " +
                                      std::string(why) +
                                      "; expected host:port, e.g. 127.0.0.1:9464");
  };
  const auto colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0) return bad("has no host");
  const std::string host = address.substr(0, colon);
  const std::string port = address.substr(colon + 1);
  unsigned n = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), n);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || n > 65535) {
    return bad("has no port from 0 to 65535");
  }
  const auto port16 = static_cast<std::uint16_t>(n);
  if (host.front() == '[') {
    in6_addr a6{};
    const std::string ip = host.size() >= 3 ? host.substr(1, host.size() - 2) : "";
    if (host.back() != ']' || inet_pton(AF_INET6, ip.c_str(), &a6) != 1) {
      return bad("has a malformed IPv6 address");
    }
    return Endpoint{AF_INET6, ip, port16};
  }
  if (looks_numeric_v4(host)) {
    in_addr a4{};
    if (inet_pton(AF_INET, host.c_str(), &a4) != 1) return bad("has a malformed IPv4 address");
    return Endpoint{AF_INET, host, port16};
  }
  if (!is_host_name(host)) return bad("has a malformed host (an IPv6 address goes in brackets)");

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &found); rc != 0) {
    return absl::UnavailableError("cannot resolve the metrics host \"" + host +
                                  "\": " + gai_strerror(rc));
  }
  // IPv4 first: Debian's civetweb is built without IPv6.
  const addrinfo* pick = nullptr;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    if (a->ai_family == AF_INET) {
      pick = a;
      break;
    }
    if (a->ai_family == AF_INET6 && pick == nullptr) pick = a;
  }
  std::optional<Endpoint> endpoint;
  if (pick != nullptr) {
    char text[INET6_ADDRSTRLEN] = {};
    const void* raw = pick->ai_family == AF_INET
                          ? static_cast<const void*>(
                                &reinterpret_cast<const sockaddr_in*>(pick->ai_addr)->sin_addr)
                          : static_cast<const void*>(
                                &reinterpret_cast<const sockaddr_in6*>(pick->ai_addr)->sin6_addr);
    if (inet_ntop(pick->ai_family, raw, text, sizeof text) != nullptr) {
      endpoint = Endpoint{pick->ai_family, text, port16};
    }
  }
  freeaddrinfo(found);
  if (!endpoint) {
    return absl::UnavailableError("the metrics host \"" + host + "\" has no IP address");
  }
  return *endpoint;
}

std::string listening_ports(const Endpoint& e) {
  return (e.family == AF_INET6 ? "[" + e.ip + "]" : e.ip) + ":" + std::to_string(e.port);
}

// Where a connection reaches the listener: loopback for a wildcard bind.
std::string wake_ip(const Endpoint& e) {
  if (e.family == AF_INET) return e.ip == "0.0.0.0" ? "127.0.0.1" : e.ip;
  in6_addr a6{};
  inet_pton(AF_INET6, e.ip.c_str(), &a6);
  return IN6_IS_ADDR_UNSPECIFIED(&a6) ? "::1" : e.ip;
}

// Opens and drops one connection to the listener. Local, so it completes
// or is refused at once; the send timeout bounds connect() regardless.
void knock(int family, const std::string& ip, std::uint16_t port) {
  const int fd = ::socket(family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  timeval timeout{};
  timeout.tv_usec = 100'000;
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  if (family == AF_INET) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    inet_pton(AF_INET, ip.c_str(), &a.sin_addr);
    ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  } else {
    sockaddr_in6 a{};
    a.sin6_family = AF_INET6;
    a.sin6_port = htons(port);
    inet_pton(AF_INET6, ip.c_str(), &a.sin6_addr);
    ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  }
  ::close(fd);
}

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsServer>> MetricsServer::start(const std::string& address,
                                                                     Metrics& metrics) {
  absl::StatusOr<Endpoint> endpoint = parse_endpoint(address);
  if (!endpoint.ok()) return endpoint.status();
  std::unique_ptr<prometheus::Exposer> exposer;
  try {
    // One thread would serialize scrapes behind a slow client; two is
    // prometheus-cpp's default and plenty for a scraper or two.
    exposer = std::make_unique<prometheus::Exposer>(listening_ports(*endpoint), 2);
  } catch (const std::exception& e) {
    std::string message = "cannot serve metrics on " + address + ": " + e.what();
    if (endpoint->family == AF_INET6) {
      message += " (prometheus-cpp's civetweb may be built without IPv6)";
    }
    return absl::UnavailableError(message);
  }
  const std::vector<int> bound = exposer->GetListeningPorts();
  if (bound.empty() || bound.front() <= 0 || bound.front() > 65535) {
    return absl::UnavailableError("cannot serve metrics on " + address +
                                  ": no listening port reported");
  }
  exposer->RegisterCollectable(metrics.collectable());
  const auto port = static_cast<std::uint16_t>(bound.front());
  return std::unique_ptr<MetricsServer>(new MetricsServer(
      std::move(exposer), port, endpoint->family, wake_ip(*endpoint)));
}

MetricsServer::MetricsServer(std::unique_ptr<prometheus::Exposer> exposer,
                             std::uint16_t bound_port, int wake_family, std::string wake_ip)
    : exposer_(std::move(exposer)),
      port_(bound_port),
      wake_family_(wake_family),
      wake_ip_(std::move(wake_ip)) {}

MetricsServer::~MetricsServer() {
  // civetweb's listener thread polls with a 2 s timeout and only then sees
  // the stop flag, so a bare ~Exposer() takes up to 2 s; a connection wakes
  // the poll at once. Knock until the stop completes (bounded: ~4 s).
  std::atomic<bool> stopped{false};
  std::thread stopper([&] {
    exposer_.reset();
    stopped.store(true);
  });
  for (int i = 0; i < 200 && !stopped.load(); ++i) {
    knock(wake_family_, wake_ip_, port_);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stopper.join();
}

}  // namespace rotsync::metrics
