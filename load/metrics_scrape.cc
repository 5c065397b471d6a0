#include "load/metrics_scrape.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "absl/status/status.h"

namespace rotsync::load {
namespace {

double parse_value(std::string_view s) {
  const std::string copy(s);
  if (copy == "+Inf") return std::numeric_limits<double>::infinity();
  char* end = nullptr;
  const double v = std::strtod(copy.c_str(), &end);
  return end == copy.c_str() ? 0.0 : v;
}

// `le="0.00002"` out of a label set such as `{le="0.00002"}`.
double le_of(std::string_view labels) {
  const auto at = labels.find("le=\"");
  if (at == std::string_view::npos) return std::numeric_limits<double>::quiet_NaN();
  const auto start = at + 4;
  const auto end = labels.find('"', start);
  return parse_value(labels.substr(start, end - start));
}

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

using Clock = std::chrono::steady_clock;

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

absl::StatusOr<std::string> http_get(const std::string& host, const std::string& port,
                                     std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    return absl::UnavailableError("metrics " + host + ":" + port + ": " + ::gai_strerror(rc));
  }
  const int raw = ::socket(found->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (raw < 0) {
    ::freeaddrinfo(found);
    return absl::UnavailableError(std::string("socket: ") + std::strerror(errno));
  }
  Fd fd(raw);
  const int rc = ::connect(fd.get(), found->ai_addr, found->ai_addrlen);
  const int connect_errno = errno;
  ::freeaddrinfo(found);
  if (rc != 0 && connect_errno != EINPROGRESS) {
    return absl::UnavailableError("metrics " + host + ":" + port + ": " +
                                  std::strerror(connect_errno));
  }
  pollfd p{fd.get(), POLLOUT, 0};
  if (::poll(&p, 1, remaining_ms(deadline)) <= 0) {
    return absl::DeadlineExceededError("metrics " + host + ":" + port + ": connect timed out");
  }
  int so_error = 0;
  socklen_t len = sizeof so_error;
  ::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &so_error, &len);
  if (so_error != 0) {
    return absl::UnavailableError("metrics " + host + ":" + port + ": " + std::strerror(so_error));
  }
  // HTTP/1.0 so the answer is neither chunked nor kept alive: the body ends
  // when the server closes.
  const std::string request = "GET /metrics HTTP/1.0\r\nHost: " + host + ":" + port +
                              "\r\nAccept: text/plain\r\nConnection: close\r\n\r\n";
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd.get(), request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd w{fd.get(), POLLOUT, 0};
      if (::poll(&w, 1, remaining_ms(deadline)) <= 0) {
        return absl::DeadlineExceededError("metrics: send timed out");
      }
      continue;
    }
    return absl::UnavailableError(std::string("metrics: send: ") + std::strerror(errno));
  }
  std::string response;
  char buf[16384];
  for (;;) {
    const ssize_t n = ::recv(fd.get(), buf, sizeof buf, 0);
    if (n > 0) {
      response.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) break;
    if (errno == EAGAIN || errno == EINTR) {
      pollfd r{fd.get(), POLLIN, 0};
      if (::poll(&r, 1, remaining_ms(deadline)) <= 0) {
        return absl::DeadlineExceededError("metrics: read timed out");
      }
      continue;
    }
    return absl::UnavailableError(std::string("metrics: recv: ") + std::strerror(errno));
  }
  const auto header_end = response.find("\r\n\r\n");
  if (header_end == std::string::npos) return absl::UnavailableError("metrics: no HTTP header");
  const auto first_line = response.substr(0, response.find("\r\n"));
  if (first_line.find(" 200") == std::string::npos) {
    return absl::UnavailableError("metrics: " + first_line);
  }
  return response.substr(header_end + 4);
}

}  // namespace

ServerMetrics parse_metrics(std::string_view text) {
  ServerMetrics m;
  while (!text.empty()) {
    const auto nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
    if (line.empty() || line.front() == '#') continue;
    const auto space = line.rfind(' ');
    if (space == std::string_view::npos) continue;
    std::string_view series = line.substr(0, space);
    const double value = parse_value(line.substr(space + 1));
    const auto brace = series.find('{');
    const std::string_view name = series.substr(0, brace);
    const std::string_view labels =
        brace == std::string_view::npos ? std::string_view() : series.substr(brace);
    if (name == "rotsync_ticks_total") {
      m.ticks_total = value;
    } else if (name == "rotsync_missed_ticks_total") {
      m.missed_ticks_total = value;
    } else if (name == "rotsync_tick_lateness_seconds_bucket") {
      m.lateness_buckets.emplace_back(le_of(labels), value);
    } else if (name == "rotsync_tick_lateness_seconds_sum") {
      m.lateness_sum_s = value;
    } else if (name == "rotsync_tick_lateness_seconds_count") {
      m.lateness_count = value;
    }
  }
  return m;
}

absl::StatusOr<ServerMetrics> scrape_metrics(const std::string& host_port,
                                             std::chrono::milliseconds timeout) {
  const auto colon = host_port.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == host_port.size()) {
    return absl::InvalidArgumentError("--metrics: expected HOST:PORT, got \"" + host_port + "\"");
  }
  std::string host = host_port.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  auto body = http_get(host, host_port.substr(colon + 1), timeout);
  if (!body.ok()) return body.status();
  return parse_metrics(*body);
}

ServerTickStats tick_stats_between(const ServerMetrics& before, const ServerMetrics& after) {
  ServerTickStats s;
  s.ticks = after.ticks_total - before.ticks_total;
  s.missed_ticks = after.missed_ticks_total - before.missed_ticks_total;
  s.lateness_count = after.lateness_count - before.lateness_count;
  if (s.lateness_count > 0) {
    s.lateness_mean_ms = (after.lateness_sum_s - before.lateness_sum_s) / s.lateness_count * 1e3;
  }
  // Bucket-wise difference; both scrapes list the same bounds in the same
  // order (the server's layout is fixed).
  std::vector<std::pair<double, double>> delta;
  for (std::size_t i = 0; i < after.lateness_buckets.size(); ++i) {
    const double earlier =
        i < before.lateness_buckets.size() ? before.lateness_buckets[i].second : 0.0;
    delta.emplace_back(after.lateness_buckets[i].first, after.lateness_buckets[i].second - earlier);
  }
  auto quantile_ms = [&](double q) {
    if (delta.empty() || s.lateness_count <= 0) return 0.0;
    const double rank = q * s.lateness_count;
    for (const auto& [le, cumulative] : delta) {
      if (cumulative >= rank) {
        // The +Inf bucket has no bound: report the last finite one.
        if (std::isinf(le)) break;
        return le * 1e3;
      }
    }
    for (auto it = delta.rbegin(); it != delta.rend(); ++it) {
      if (!std::isinf(it->first)) return it->first * 1e3;
    }
    return 0.0;
  };
  s.lateness_p50_ms = quantile_ms(0.5);
  s.lateness_p99_ms = quantile_ms(0.99);
  return s;
}

}  // namespace rotsync::load
