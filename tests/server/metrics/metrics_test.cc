// Drives rotsync::metrics and reads the result the way Prometheus does: an
// HTTP GET of /metrics, parsed from the text exposition format.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/core/clock.h"
#include "server/metrics/metrics.h"
#include "server/runtime/room_registry.h"
#include "server/runtime/tick_driver.h"

namespace rotsync::metrics {
namespace {

using Labels = std::map<std::string, std::string>;

// A socket closed on scope exit.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

sockaddr_in loopback(std::uint16_t port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return addr;
}

bool connect_to(int fd, std::uint16_t port) {
  const sockaddr_in addr = loopback(port);
  return ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
}

struct HttpResponse {
  int status = 0;
  std::string body;
};

// HTTP/1.0 so the server closes the connection after the body: read to EOF.
// Both directions time out, so a stuck server fails the test, never hangs it.
std::optional<HttpResponse> http_get(std::uint16_t port, const std::string& path) {
  Fd fd(::socket(AF_INET, SOCK_STREAM, 0));
  if (fd.get() < 0) return std::nullopt;
  timeval timeout{};
  timeout.tv_sec = 5;
  ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(fd.get(), SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  if (!connect_to(fd.get(), port)) return std::nullopt;
  const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd.get(), request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return std::nullopt;
    sent += static_cast<std::size_t>(n);
  }
  std::string raw;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(fd.get(), buf, sizeof buf, 0);
    if (n < 0) return std::nullopt;  // timeout or error
    if (n == 0) break;
    raw.append(buf, static_cast<std::size_t>(n));
  }
  const auto header_end = raw.find("\r\n\r\n");
  if (header_end == std::string::npos || raw.compare(0, 5, "HTTP/") != 0) return std::nullopt;
  HttpResponse response;
  const auto space = raw.find(' ');
  response.status = std::atoi(raw.c_str() + space + 1);
  response.body = raw.substr(header_end + 4);
  return response;
}

struct Sample {
  std::string name;
  Labels labels;
  double value;
};

// The text exposition format, version 0.0.4: `name{k="v",...} value [ts]`,
// with \\, \" and \n escaped in label values; '#' lines are HELP/TYPE.
struct Exposition {
  std::vector<Sample> samples;
  std::map<std::string, std::string> help;
  std::map<std::string, std::string> type;

  // The sample with exactly these labels, or NaN when it is missing.
  double value(const std::string& name, const Labels& labels = {}) const {
    for (const Sample& s : samples) {
      if (s.name == name && s.labels == labels) return s.value;
    }
    return std::nan("");
  }
  bool has(const std::string& name, const Labels& labels = {}) const {
    return !std::isnan(value(name, labels));
  }
  // A histogram bucket's cumulative count, matching `le` numerically (the
  // serializer's rendering of a bound is its own business).
  double bucket(const std::string& histogram, double le) const {
    for (const Sample& s : samples) {
      if (s.name != histogram + "_bucket") continue;
      const auto it = s.labels.find("le");
      if (it == s.labels.end()) continue;
      const double bound = std::strtod(it->second.c_str(), nullptr);
      if (std::isinf(le) ? bound == le : std::fabs(bound - le) <= 1e-9 * le) return s.value;
    }
    return std::nan("");
  }
  std::size_t count(const std::string& name) const {
    std::size_t n = 0;
    for (const Sample& s : samples) n += s.name == name ? 1 : 0;
    return n;
  }
};

std::optional<Exposition> parse(const std::string& text) {
  Exposition out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    auto eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    const std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.empty()) continue;
    if (line[0] == '#') {
      // "# HELP name text" / "# TYPE name type"
      const auto kw_end = line.find(' ', 2);
      const auto name_end = line.find(' ', kw_end + 1);
      if (kw_end == std::string::npos || name_end == std::string::npos) continue;
      const std::string kw = line.substr(2, kw_end - 2);
      const std::string name = line.substr(kw_end + 1, name_end - kw_end - 1);
      if (kw == "HELP") out.help[name] = line.substr(name_end + 1);
      if (kw == "TYPE") out.type[name] = line.substr(name_end + 1);
      continue;
    }
    Sample s;
    std::size_t i = line.find_first_of("{ ");
    if (i == std::string::npos) return std::nullopt;
    s.name = line.substr(0, i);
    if (line[i] == '{') {
      ++i;
      while (i < line.size() && line[i] != '}') {
        const auto eq = line.find('=', i);
        if (eq == std::string::npos || eq + 1 >= line.size() || line[eq + 1] != '"') {
          return std::nullopt;
        }
        const std::string key = line.substr(i, eq - i);
        std::string val;
        std::size_t j = eq + 2;
        for (; j < line.size() && line[j] != '"'; ++j) {
          if (line[j] == '\\' && j + 1 < line.size()) {
            ++j;
            val += line[j] == 'n' ? '\n' : line[j];
          } else {
            val += line[j];
          }
        }
        if (j >= line.size()) return std::nullopt;
        s.labels[key] = val;
        i = j + 1;
        if (i < line.size() && line[i] == ',') ++i;
      }
      if (i >= line.size()) return std::nullopt;
      ++i;  // '}'
    }
    while (i < line.size() && line[i] == ' ') ++i;
    char* end = nullptr;
    s.value = std::strtod(line.c_str() + i, &end);
    if (end == line.c_str() + i) return std::nullopt;
    out.samples.push_back(std::move(s));
  }
  return out;
}

class MetricsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto server = MetricsServer::start("127.0.0.1:0", metrics_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = std::move(*server);
    ASSERT_NE(server_->port(), 0);
  }

  Exposition scrape() {
    const auto response = http_get(server_->port(), "/metrics");
    EXPECT_TRUE(response.has_value()) << "no HTTP response from 127.0.0.1:" << server_->port();
    if (!response) return {};
    EXPECT_EQ(response->status, 200);
    auto parsed = parse(response->body);
    EXPECT_TRUE(parsed.has_value()) << "unparseable exposition:\n" << response->body;
    return parsed ? *parsed : Exposition{};
  }

  static runtime::TickReport report(const std::string& room, core::Nanos lateness,
                                    core::Nanos work, std::uint64_t missed,
                                    std::size_t commands) {
    core::TickStats stats{};
    stats.tick = 1;
    stats.lateness = lateness;
    stats.missed = missed;
    stats.commands = commands;
    return runtime::TickReport{room, stats, work};
  }

  Metrics metrics_;
  std::unique_ptr<MetricsServer> server_;
};

using std::chrono::microseconds;
using std::chrono::milliseconds;

TEST_F(MetricsTest, FamiliesHaveTypesAndHelpWithUnits) {
  const Exposition e = scrape();
  EXPECT_EQ(e.type.at("rotsync_tick_lateness_seconds"), "histogram");
  EXPECT_EQ(e.type.at("rotsync_tick_work_seconds"), "histogram");
  EXPECT_NE(e.help.at("rotsync_tick_lateness_seconds").find("Seconds"), std::string::npos);
  EXPECT_NE(e.help.at("rotsync_tick_work_seconds").find("Seconds"), std::string::npos);
  EXPECT_NE(e.help.at("rotsync_frame_bytes_sent_total").find("bytes"), std::string::npos);
  for (const char* counter :
       {"rotsync_ticks_total", "rotsync_missed_ticks_total",
        "rotsync_target_commands_applied_total", "rotsync_frames_sent_total",
        "rotsync_frame_bytes_sent_total", "rotsync_coalesced_frames_total",
        "rotsync_snapshot_frames_total", "rotsync_targets_accepted_total"}) {
    EXPECT_EQ(e.type.at(counter), "counter") << counter;
    EXPECT_EQ(e.value(counter), 0) << counter;
  }
  // prometheus-cpp lists a labelled family only once it has a series.
  EXPECT_EQ(e.type.count("rotsync_rpcs_total"), 0u);
  for (const char* gauge : {"rotsync_rooms", "rotsync_objects", "rotsync_moving_objects"}) {
    EXPECT_EQ(e.type.at(gauge), "gauge") << gauge;
    EXPECT_EQ(e.value(gauge), 0) << gauge;  // no state source yet
  }
  EXPECT_EQ(e.type.at("rotsync_open_streams"), "gauge");
  // 18 finite bounds, 10 us * 2^k, plus +Inf.
  EXPECT_EQ(e.count("rotsync_tick_lateness_seconds_bucket"), 19u);
  EXPECT_EQ(e.bucket("rotsync_tick_lateness_seconds", 10e-6), 0);
  EXPECT_EQ(e.bucket("rotsync_tick_lateness_seconds", 1.31072), 0);
  EXPECT_EQ(e.bucket("rotsync_tick_lateness_seconds", INFINITY), 0);
}

TEST_F(MetricsTest, OtherPathsAreNotFound) {
  const auto response = http_get(server_->port(), "/nothing");
  ASSERT_TRUE(response.has_value());
  EXPECT_EQ(response->status, 404);
}

TEST_F(MetricsTest, TickHistogramsAndCounters) {
  const std::string room = "r";
  metrics_.on_tick(report(room, microseconds(30), microseconds(150), 0, 5));
  metrics_.on_tick(report(room, core::Nanos(0), milliseconds(3), 2, 0));
  metrics_.on_tick(report(room, milliseconds(50), microseconds(5), 1, 7));
  // A negative lateness (clock read racing the deadline) counts as 0.
  metrics_.on_tick(report(room, core::Nanos(-20), core::Nanos(0), 0, 0));

  const Exposition e = scrape();
  const std::string late = "rotsync_tick_lateness_seconds";
  EXPECT_EQ(e.value(late + "_count"), 4);
  EXPECT_NEAR(e.value(late + "_sum"), 30e-6 + 50e-3, 1e-12);
  // 0, 0 -> le 10us; 30 us -> le 40 us; 50 ms -> le 81.92 ms.
  EXPECT_EQ(e.bucket(late, 10e-6), 2);
  EXPECT_EQ(e.bucket(late, 20e-6), 2);
  EXPECT_EQ(e.bucket(late, 40e-6), 3);
  EXPECT_EQ(e.bucket(late, 40.96e-3), 3);
  EXPECT_EQ(e.bucket(late, 81.92e-3), 4);
  EXPECT_EQ(e.bucket(late, INFINITY), 4);

  const std::string work = "rotsync_tick_work_seconds";
  EXPECT_EQ(e.value(work + "_count"), 4);
  EXPECT_NEAR(e.value(work + "_sum"), 150e-6 + 3e-3 + 5e-6, 1e-12);
  EXPECT_EQ(e.bucket(work, 10e-6), 2);      // 5 us, 0
  EXPECT_EQ(e.bucket(work, 80e-6), 2);
  EXPECT_EQ(e.bucket(work, 160e-6), 3);     // 150 us
  EXPECT_EQ(e.bucket(work, 2.56e-3), 3);
  EXPECT_EQ(e.bucket(work, 5.12e-3), 4);    // 3 ms

  EXPECT_EQ(e.value("rotsync_ticks_total"), 4);
  EXPECT_EQ(e.value("rotsync_missed_ticks_total"), 3);
  EXPECT_EQ(e.value("rotsync_target_commands_applied_total"), 12);
}

TEST_F(MetricsTest, StateGaugesAreReadAtScrapeTime) {
  std::atomic<std::uint64_t> rooms{2};
  std::atomic<int> calls{0};
  metrics_.set_state_source([&] {
    ++calls;
    return StateTotals{rooms.load(), rooms.load() * 100, 7};
  });
  EXPECT_EQ(calls.load(), 0);  // not asked until a scrape

  Exposition e = scrape();
  EXPECT_EQ(e.value("rotsync_rooms"), 2);
  EXPECT_EQ(e.value("rotsync_objects"), 200);
  EXPECT_EQ(e.value("rotsync_moving_objects"), 7);

  rooms = 5;
  e = scrape();
  EXPECT_EQ(e.value("rotsync_rooms"), 5);
  EXPECT_EQ(e.value("rotsync_objects"), 500);
  EXPECT_EQ(calls.load(), 2);

  metrics_.set_state_source([] { return StateTotals{0, 0, 0}; });
  e = scrape();
  EXPECT_EQ(e.value("rotsync_rooms"), 0);
  EXPECT_EQ(e.value("rotsync_moving_objects"), 0);
}

TEST_F(MetricsTest, OpenStreamsPerKind) {
  metrics_.stream_opened("subscribe");
  metrics_.stream_opened("subscribe");
  metrics_.stream_opened("subscribe");
  metrics_.stream_opened("sync");
  metrics_.stream_opened("push_targets");
  Exposition e = scrape();
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "subscribe"}}), 3);
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "sync"}}), 1);
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "push_targets"}}), 1);

  metrics_.stream_closed("subscribe");
  metrics_.stream_closed("sync");
  metrics_.stream_opened("other");
  e = scrape();
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "subscribe"}}), 2);
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "sync"}}), 0);
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "push_targets"}}), 1);
  EXPECT_EQ(e.value("rotsync_open_streams", {{"kind", "other"}}), 1);
}

TEST_F(MetricsTest, RpcsByMethodAndCodeName) {
  metrics_.rpc_finished("SetTarget", 0);
  metrics_.rpc_finished("SetTarget", 0);
  metrics_.rpc_finished("SetTarget", 3);
  metrics_.rpc_finished("GetRoom", 5);
  metrics_.rpc_finished("Sync", 16);
  metrics_.rpc_finished("CreateRoom", 17);   // out of range
  metrics_.rpc_finished("CreateRoom", -1);   // out of range
  metrics_.rpc_finished("CreateRoom", 2);
  metrics_.rpc_finished("Frobnicate", 0);    // not a rotsync.v1 rpc
  metrics_.rpc_finished("Frobnicate", 99);

  const Exposition e = scrape();
  const std::string rpcs = "rotsync_rpcs_total";
  ASSERT_EQ(e.type.count(rpcs), 1u);
  EXPECT_EQ(e.type.at(rpcs), "counter");
  EXPECT_EQ(e.value(rpcs, {{"method", "SetTarget"}, {"code", "OK"}}), 2);
  EXPECT_EQ(e.value(rpcs, {{"method", "SetTarget"}, {"code", "INVALID_ARGUMENT"}}), 1);
  EXPECT_EQ(e.value(rpcs, {{"method", "GetRoom"}, {"code", "NOT_FOUND"}}), 1);
  EXPECT_EQ(e.value(rpcs, {{"method", "Sync"}, {"code", "UNAUTHENTICATED"}}), 1);
  EXPECT_EQ(e.value(rpcs, {{"method", "CreateRoom"}, {"code", "UNKNOWN"}}), 3);
  EXPECT_EQ(e.value(rpcs, {{"method", "Frobnicate"}, {"code", "OK"}}), 1);
  EXPECT_EQ(e.value(rpcs, {{"method", "Frobnicate"}, {"code", "UNKNOWN"}}), 1);
  // Only pairs that happened are listed.
  EXPECT_FALSE(e.has(rpcs, {{"method", "GetRoom"}, {"code", "OK"}}));
  EXPECT_EQ(e.count(rpcs), 7u);
}

TEST_F(MetricsTest, FramesBytesCoalescedSnapshotsAndTargets) {
  metrics_.frame_sent(100, false);
  metrics_.frame_sent(50, true);
  metrics_.frame_sent(0, true);
  metrics_.snapshot_sent(1000);
  metrics_.targets_accepted(3);
  metrics_.targets_accepted(0);
  metrics_.targets_accepted(40);

  const Exposition e = scrape();
  EXPECT_EQ(e.value("rotsync_frames_sent_total"), 4);
  EXPECT_EQ(e.value("rotsync_frame_bytes_sent_total"), 1150);
  EXPECT_EQ(e.value("rotsync_coalesced_frames_total"), 2);
  EXPECT_EQ(e.value("rotsync_snapshot_frames_total"), 1);
  EXPECT_EQ(e.value("rotsync_targets_accepted_total"), 43);
}

TEST_F(MetricsTest, ConcurrentUpdatesAreNotLost) {
  constexpr int kThreads = 4;
  constexpr int kEach = 20'000;
  std::atomic<bool> stop_scraping{false};
  std::thread scraper([&] {
    while (!stop_scraping) http_get(server_->port(), "/metrics");
  });
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kEach; ++i) {
        metrics_.frame_sent(10, (i & 1) != 0);
        metrics_.rpc_finished(t % 2 == 0 ? "SetTarget" : "GetObject", i % 3 == 0 ? 0 : 5);
        if (i % 100 == 0) metrics_.rpc_finished("Unlisted", 0);
      }
    });
  }
  for (auto& th : threads) th.join();
  stop_scraping = true;
  scraper.join();

  const Exposition e = scrape();
  EXPECT_EQ(e.value("rotsync_frames_sent_total"), kThreads * kEach);
  EXPECT_EQ(e.value("rotsync_frame_bytes_sent_total"), 10.0 * kThreads * kEach);
  EXPECT_EQ(e.value("rotsync_coalesced_frames_total"), kThreads * kEach / 2);
  const double ok_per_thread = (kEach + 2) / 3;  // i % 3 == 0 for i in [0, kEach)
  const std::string rpcs = "rotsync_rpcs_total";
  EXPECT_EQ(e.value(rpcs, {{"method", "SetTarget"}, {"code", "OK"}}), 2 * ok_per_thread);
  EXPECT_EQ(e.value(rpcs, {{"method", "GetObject"}, {"code", "NOT_FOUND"}}),
            2 * (kEach - ok_per_thread));
  EXPECT_EQ(e.value(rpcs, {{"method", "Unlisted"}, {"code", "OK"}}), kThreads * kEach / 100);
}

// A room publisher that discards frames: the driver only needs a sink.
class NullPublisher : public runtime::RoomPublisher, public core::FrameSink {
 public:
  core::FrameSink& sink() override { return *this; }
  void after_tick(const core::Room&) override {}
  void publish() override {}
  void close() override {}
  std::size_t subscriber_count() const override { return 0; }
  void begin(core::Tick, core::Nanos) override {}
  void object(std::string_view, core::ObjectIndex, const glm::quat&) override {}
  void removed(std::string_view, core::ObjectIndex) override {}
  void end() override {}
};

TEST_F(MetricsTest, ObservesARealTickDriver) {
  runtime::RoomRegistry rooms(4);
  core::SimulatedClock clock;
  runtime::TickDriver driver(rooms, clock, &metrics_);
  // 10 Hz: deadlines every 100 ms from 0.
  ASSERT_TRUE(rooms.create("room", 10, core::Nanos(0), core::RoomLimits{}, 0,
                           std::make_unique<NullPublisher>())
                  .ok());
  metrics_.set_state_source([&] {
    StateTotals t;
    for (const auto& hub : rooms.all()) {
      std::lock_guard lock(hub->mu);
      ++t.rooms;
      t.objects += hub->room.object_count();
      t.moving += hub->room.moving_count();
    }
    return t;
  });

  clock.set(microseconds(30));
  driver.run_due(clock.now());  // tick 0, 30 us late
  clock.set(milliseconds(350));
  driver.run_due(clock.now());  // ticks 1 and 2 skipped; tick 3, 50 ms late
  driver.run_due(clock.now());  // nothing due

  const Exposition e = scrape();
  EXPECT_EQ(e.value("rotsync_ticks_total"), 2);
  EXPECT_EQ(e.value("rotsync_missed_ticks_total"), 2);
  EXPECT_EQ(e.value("rotsync_tick_lateness_seconds_count"), 2);
  EXPECT_NEAR(e.value("rotsync_tick_lateness_seconds_sum"), 30e-6 + 50e-3, 1e-9);
  EXPECT_EQ(e.bucket("rotsync_tick_lateness_seconds", 40e-6), 1);
  // The simulated clock stands still during the tick.
  EXPECT_EQ(e.value("rotsync_tick_work_seconds_sum"), 0);
  EXPECT_EQ(e.value("rotsync_rooms"), 1);
  EXPECT_EQ(e.value("rotsync_objects"), 0);
}

TEST(MetricsServerTest, StopsServingWhenDestroyed) {
  Metrics metrics;
  auto server = MetricsServer::start("127.0.0.1:0", metrics);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::uint16_t port = (*server)->port();
  ASSERT_TRUE(http_get(port, "/metrics").has_value());
  const auto before = std::chrono::steady_clock::now();
  server->reset();
  // civetweb alone would take up to its 2 s poll quantum.
  EXPECT_LT(std::chrono::steady_clock::now() - before, milliseconds(1500));
  Fd fd(::socket(AF_INET, SOCK_STREAM, 0));
  ASSERT_GE(fd.get(), 0);
  EXPECT_FALSE(connect_to(fd.get(), port));
}

TEST(MetricsServerTest, AddressInUseIsAnErrorNotAnException) {
  // Hold a listening socket on a free loopback port.
  Fd fd(::socket(AF_INET, SOCK_STREAM, 0));
  ASSERT_GE(fd.get(), 0);
  sockaddr_in addr = loopback(0);
  ASSERT_EQ(::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd.get(), 1), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::uint16_t port = ntohs(addr.sin_port);

  Metrics metrics;
  const auto server = MetricsServer::start("127.0.0.1:" + std::to_string(port), metrics);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), absl::StatusCode::kUnavailable) << server.status();

  // And a second MetricsServer on the port of a first.
  auto first = MetricsServer::start("127.0.0.1:0", metrics);
  ASSERT_TRUE(first.ok()) << first.status();
  const auto second =
      MetricsServer::start("127.0.0.1:" + std::to_string((*first)->port()), metrics);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable) << second.status();
}

TEST(MetricsServerTest, HostNamesAreResolved) {
  Metrics metrics;
  auto server = MetricsServer::start("localhost:0", metrics);
  ASSERT_TRUE(server.ok()) << server.status();
  const auto response = http_get((*server)->port(), "/metrics");
  ASSERT_TRUE(response.has_value());
  EXPECT_EQ(response->status, 200);
  // (An unresolvable name is UNAVAILABLE too, but asking the resolver about
  // one can wait on DNS timeouts, so it is not tested here.)
}

TEST(MetricsServerTest, Ipv6IsServedOrUnavailable) {
  // Debian's civetweb is built without IPv6; either way, no exception.
  Metrics metrics;
  const auto server = MetricsServer::start("[::1]:0", metrics);
  if (server.ok()) {
    EXPECT_NE((*server)->port(), 0);
  } else {
    EXPECT_EQ(server.status().code(), absl::StatusCode::kUnavailable) << server.status();
  }
}

TEST(MetricsServerTest, NonLocalAddressIsUnavailable) {
  Metrics metrics;
  // TEST-NET-1 (RFC 5737): well-formed, never a local address.
  const auto server = MetricsServer::start("192.0.2.1:0", metrics);
  EXPECT_EQ(server.status().code(), absl::StatusCode::kUnavailable) << server.status();
}

TEST(MetricsServerTest, MalformedAddressIsInvalidArgument) {
  Metrics metrics;
  for (const char* address :
       {"", "127.0.0.1", ":9464", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1",
        "127.0.0.1:80s", "127.0.0.1:80,127.0.0.1:81", "999.0.0.1:0", "::1:0", "[::1:0",
        "[zz]:0", "host name:0", "+127.0.0.1:0"}) {
    const auto server = MetricsServer::start(address, metrics);
    EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument)
        << '"' << address << "\": " << server.status();
  }
}

}  // namespace
}  // namespace rotsync::metrics
