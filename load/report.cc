#include "load/report.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <string>

namespace rotsync::load {
namespace {

double per_second(double n, double seconds) { return seconds > 0 ? n / seconds : 0.0; }

nlohmann::json percentiles_ms(const Histogram& h) {
  return {{"count", h.count()},
          {"min", us_to_ms(h.min())},
          {"mean", h.mean() / 1000.0},
          {"p50", us_to_ms(h.percentile(50))},
          {"p90", us_to_ms(h.percentile(90))},
          {"p99", us_to_ms(h.percentile(99))},
          {"p999", us_to_ms(h.percentile(99.9))},
          {"max", us_to_ms(h.max())}};
}

nlohmann::json config_json(const LoadOptions& o) {
  return {{"server", o.server},
          {"metrics", o.metrics},
          {"rooms", o.rooms},
          {"objects", o.objects},
          {"turning", o.turning},
          {"subscribers", o.subscribers},
          {"latency_subscribers", o.latency_subscribers},
          {"connections", o.connections},
          {"encoding", o.encoding},
          {"max_error_deg", o.max_error_deg},
          {"frame_interval_ticks", o.frame_interval_ticks},
          {"push_rate", o.push_rate},
          {"push_mode", push_mode_name(o.push_mode)},
          {"duration_s", o.duration_s},
          {"warmup_s", o.warmup_s},
          {"tick_hz", o.tick_hz},
          {"speed_rad_per_s", o.speed_rad_per_s},
          {"room_prefix", o.room_prefix},
          {"use_existing", o.use_existing},
          {"start_turning", o.start_turning},
          {"reference", o.reference},
          {"resume_s", o.resume_s},
          {"seed", o.seed},
          {"max_in_flight", o.max_in_flight},
          {"server_pid", o.server_pid},
          {"progress", o.progress},
          {"json", o.json_path},
          {"csv", o.csv_path},
          {"html", o.html_path},
          {"sweep", o.sweep},
          {"sweep_factor", o.sweep_factor},
          {"sweep_max", o.sweep_max},
          {"sweep_steps", o.sweep_steps},
          {"objective_min_fps", o.objective_min_fps},
          {"objective_max_gap_periods", o.objective_max_gap_periods},
          {"objective_max_errors", o.objective_max_errors},
          // Whether credentials were used; never the token or the files.
          {"tls", o.uses_tls()},
          {"tls_client_certificate", !o.tls_cert.empty()},
          {"token", o.uses_token()}};
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// 1234567.8 -> "1,234,568": rates are easier to read grouped.
std::string grouped(double v) {
  const auto n = static_cast<long long>(v + 0.5);
  std::string digits = std::to_string(n < 0 ? -n : n);
  std::string out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i != 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return n < 0 ? "-" + out : out;
}

void print_percentile_line(std::ostream& out, const char* name, const Histogram& h) {
  char line[256];
  if (h.empty()) {
    std::snprintf(line, sizeof line, "  %-22s (no samples)\n", name);
  } else {
    std::snprintf(line, sizeof line,
                  "  %-22s p50 %8.3f  p90 %8.3f  p99 %8.3f  p99.9 %8.3f  max %8.3f  (n=%" PRIu64
                  ")\n",
                  name, us_to_ms(h.percentile(50)), us_to_ms(h.percentile(90)),
                  us_to_ms(h.percentile(99)), us_to_ms(h.percentile(99.9)), us_to_ms(h.max()),
                  h.count());
  }
  out << line;
}

}  // namespace

double Report::frames_per_second() const noexcept {
  return per_second(static_cast<double>(frames), duration_s);
}
double Report::fps_per_subscriber_mean() const noexcept {
  if (frames_per_subscriber.empty()) return 0;
  const double total = std::accumulate(frames_per_subscriber.begin(), frames_per_subscriber.end(),
                                       0.0, [](double a, std::uint64_t b) {
                                         return a + static_cast<double>(b);
                                       });
  return per_second(total / static_cast<double>(frames_per_subscriber.size()), duration_s);
}
double Report::fps_per_subscriber_min() const noexcept {
  if (frames_per_subscriber.empty()) return 0;
  const auto m = *std::min_element(frames_per_subscriber.begin(), frames_per_subscriber.end());
  return per_second(static_cast<double>(m), duration_s);
}
double Report::object_updates_per_second() const noexcept {
  return per_second(static_cast<double>(object_updates), duration_s);
}
double Report::bytes_per_second() const noexcept {
  return per_second(static_cast<double>(bytes), duration_s);
}
double Report::wire_bytes_per_update() const noexcept {
  return object_updates == 0 ? 0
                             : static_cast<double>(wire_bytes) / static_cast<double>(object_updates);
}
double Report::kbit_per_s_per_subscriber() const noexcept {
  if (subscribers == 0) return 0;
  return per_second(static_cast<double>(wire_bytes) * 8 / 1000, duration_s) /
         static_cast<double>(subscribers);
}
std::uint64_t Report::error_count() const noexcept {
  std::uint64_t n = 0;
  for (const auto& [code, count] : errors) n += count;
  return n;
}

nlohmann::json to_json(const Report& r) {
  nlohmann::json j;
  j["config"] = config_json(r.config);
  j["duration_s"] = r.duration_s;
  j["rooms"] = r.rooms;
  j["subscribers"] = r.subscribers;
  j["objects"] = r.objects;
  j["turning_objects"] = r.turning_objects;
  j["tick_hz"] = r.tick_hz;
  j["frames"] = r.frames;
  j["frames_per_second"] = r.frames_per_second();
  j["frames_per_second_per_subscriber"] = {{"mean", r.fps_per_subscriber_mean()},
                                           {"min", r.fps_per_subscriber_min()}};
  j["object_updates"] = r.object_updates;
  j["object_updates_per_second"] = r.object_updates_per_second();
  j["bytes"] = r.bytes;
  j["bytes_per_second"] = r.bytes_per_second();
  j["wire_bytes"] = r.wire_bytes;
  j["wire_bytes_per_update"] = r.wire_bytes_per_update();
  j["kbit_per_s_per_subscriber"] = r.kbit_per_s_per_subscriber();
  j["pushes"] = {{"sent", r.pushes_sent},
                 {"visible", r.pushes_visible},
                 {"visible_samples", r.push_to_visible.count()},
                 {"send_lag_max_ms", us_to_ms(r.push_send_lag_max_us)},
                 {"sent_in_window", r.pushes_sent_in_window},
                 {"set_targets_completed_in_window", r.set_targets_completed_in_window}};
  j["gap_ms"] = percentiles_ms(r.gap);
  j["push_to_visible_ms"] = percentiles_ms(r.push_to_visible);
  j["staleness_ms"] = percentiles_ms(r.staleness);
  j["resumes"] = {{"calls", r.resumes},
                  {"coalesced", r.resumes_coalesced},
                  {"snapshot", r.resumes_snapshot}};
  if (r.decoded_error_udeg.empty()) {
    j["decoded_error_deg"] = nullptr;
  } else {
    const auto deg = [](std::uint64_t udeg) { return static_cast<double>(udeg) * 1e-6; };
    j["decoded_error_deg"] = {{"samples", r.decoded_error_udeg.count()},
                              {"p50", deg(r.decoded_error_udeg.percentile(50))},
                              {"p99", deg(r.decoded_error_udeg.percentile(99))},
                              {"max", deg(r.decoded_error_udeg.max())},
                              {"bound", r.decoded_error_bound_deg}};
  }
  if (r.server) {
    const ServerTickStats& s = *r.server;
    j["missed_ticks"] = static_cast<std::uint64_t>(s.missed_ticks);
    j["server"] = {{"ticks", static_cast<std::uint64_t>(s.ticks)},
                   {"missed_ticks", static_cast<std::uint64_t>(s.missed_ticks)},
                   {"tick_lateness_ms",
                    {{"count", static_cast<std::uint64_t>(s.lateness_count)},
                     {"mean", s.lateness_mean_ms},
                     {"p50", s.lateness_p50_ms},
                     {"p99", s.lateness_p99_ms}}}};
  } else {
    j["missed_ticks"] = nullptr;
    j["server"] = nullptr;
  }
  j["server_error"] = r.server_error;
  j["setup_retries"] = r.setup_retries;
  auto opt = [](const std::optional<double>& v) -> nlohmann::json {
    if (v) return *v;
    return nullptr;
  };
  nlohmann::json per_update = nullptr;
  if (r.server_cpu_s && r.object_updates > 0) {
    per_update = *r.server_cpu_s * 1e9 / static_cast<double>(r.object_updates);
  }
  j["cpu"] = {{"server_s", opt(r.server_cpu_s)},
              {"client_s", opt(r.client_cpu_s)},
              {"server_ns_per_object_update", per_update}};
  auto opt_u = [](const std::optional<std::uint64_t>& v) -> nlohmann::json {
    if (v) return *v;
    return nullptr;
  };
  j["server_memory"] = {{"rss_before_bytes", opt_u(r.server_rss_before_bytes)},
                        {"rss_bytes", opt_u(r.server_rss_bytes)},
                        {"peak_rss_bytes", opt_u(r.server_peak_rss_bytes)}};
  j["errors"] = nlohmann::json::object();
  for (const auto& [code, count] : r.errors) j["errors"][code] = count;
  j["series"] = nlohmann::json::array();
  for (const SeriesPoint& p : r.series) {
    j["series"].push_back({{"t_s", p.t_s},
                           {"interval_s", p.interval_s},
                           {"frames", p.frames},
                           {"object_updates", p.object_updates},
                           {"bytes", p.bytes},
                           {"pushes", p.pushes},
                           {"visible", p.visible},
                           {"errors", p.errors},
                           {"gap_p99_ms", p.gap_p99_ms},
                           {"push_to_visible_p99_ms", p.push_to_visible_p99_ms},
                           {"staleness_p99_ms", p.staleness_p99_ms}});
  }
  return j;
}

std::string to_csv(const std::vector<SeriesPoint>& series) {
  std::ostringstream out;
  out << "t_s,interval_s,frames,frames_per_s,object_updates_per_s,bytes_per_s,pushes,visible,"
         "errors,gap_p99_ms,push_to_visible_p99_ms,staleness_p99_ms\n";
  for (const SeriesPoint& p : series) {
    char line[512];
    std::snprintf(line, sizeof line,
                  "%.3f,%.3f,%" PRIu64 ",%.2f,%.2f,%.2f,%" PRIu64 ",%" PRIu64 ",%" PRIu64
                  ",%.3f,%.3f,%.3f\n",
                  p.t_s, p.interval_s, p.frames,
                  per_second(static_cast<double>(p.frames), p.interval_s),
                  per_second(static_cast<double>(p.object_updates), p.interval_s),
                  per_second(static_cast<double>(p.bytes), p.interval_s), p.pushes, p.visible,
                  p.errors, p.gap_p99_ms, p.push_to_visible_p99_ms, p.staleness_p99_ms);
    out << line;
  }
  return out.str();
}

std::string ascii_histogram(const Histogram& h, int rows, int width) {
  if (h.empty()) return "  (no samples)\n";
  rows = std::max(rows, 1);
  const double lo = static_cast<double>(h.min());
  const double hi = static_cast<double>(h.max());
  const double step = (hi - lo) / rows;
  std::vector<std::uint64_t> counts(static_cast<std::size_t>(rows), 0);
  for (const Histogram::Bucket& b : h.buckets()) {
    // A bucket goes by its midpoint, clamped to the range like percentiles.
    const double mid = std::clamp(
        static_cast<double>(b.low) + static_cast<double>(b.high - b.low) / 2.0, lo, hi);
    int row = step > 0 ? static_cast<int>((mid - lo) / step) : 0;
    row = std::clamp(row, 0, rows - 1);
    counts[static_cast<std::size_t>(row)] += b.count;
  }
  const std::uint64_t top = *std::max_element(counts.begin(), counts.end());
  std::string out;
  for (int i = 0; i < rows; ++i) {
    const std::uint64_t c = counts[static_cast<std::size_t>(i)];
    const double upper_ms = (lo + step * (i + 1)) / 1000.0;
    const int bar = top == 0 ? 0
                             : static_cast<int>(static_cast<double>(c) * width /
                                                    static_cast<double>(top) +
                                                0.5);
    char line[128];
    std::snprintf(line, sizeof line, "  %10.3f [%8" PRIu64 "] |", upper_ms, c);
    out += line;
    out.append(static_cast<std::size_t>(bar), '#');
    out += '\n';
  }
  return out;
}

void print_summary(std::ostream& out, const Report& r) {
  const LoadOptions& c = r.config;
  out << "\nSummary:\n";
  out << "  Duration:        " << fmt("%.2f", r.duration_s) << " s (after "
      << fmt("%.2f", c.warmup_s) << " s warm-up)\n";
  out << "  Load:            " << r.rooms << " room(s) x " << (r.rooms ? r.objects / r.rooms : 0)
      << " objects (" << r.turning_objects << " turning), " << r.subscribers
      << " subscribers on " << c.connections << " connection(s), " << fmt("%g", r.tick_hz)
      << " Hz, " << fmt("%g", c.push_rate) << " pushes/s via " << push_mode_name(c.push_mode)
      << "\n";
  out << "  Credentials:     " << (c.uses_tls() ? "TLS" : "plaintext")
      << (c.tls_cert.empty() ? "" : " with a client certificate") << ", "
      << (c.uses_token() ? "a bearer token" : "no token") << "\n";
  out << "  Frames:          " << r.frames << " (" << grouped(r.frames_per_second())
      << "/s; per subscriber mean " << fmt("%.2f", r.fps_per_subscriber_mean()) << "/s, min "
      << fmt("%.2f", r.fps_per_subscriber_min()) << "/s)\n";
  out << "  Object updates:  " << r.object_updates << " (" << grouped(r.object_updates_per_second())
      << "/s)\n";
  out << "  Bytes:           " << r.bytes << " (" << grouped(r.bytes_per_second())
      << " B/s); framed " << r.wire_bytes << ", " << fmt("%.2f", r.wire_bytes_per_update())
      << " B per object update, " << fmt("%.1f", r.kbit_per_s_per_subscriber())
      << " kbit/s per subscriber\n";
  const double visible_pct =
      r.pushes_sent ? 100.0 * static_cast<double>(r.pushes_visible) / static_cast<double>(r.pushes_sent)
                    : 0.0;
  if (!r.decoded_error_udeg.empty()) {
    out << "  Decoded error:   max " << fmt("%.4f", 1e-6 * static_cast<double>(r.decoded_error_udeg.max()))
        << " deg, p99 " << fmt("%.4f", 1e-6 * static_cast<double>(r.decoded_error_udeg.percentile(99)))
        << " (bound " << fmt("%.4f", r.decoded_error_bound_deg) << ") over "
        << r.decoded_error_udeg.count() << " object-ticks, against a PROTO reference\n";
  }
  if (r.resumes > 0) {
    out << "  Resumes:         " << r.resumes << " streams reopened: " << r.resumes_coalesced
        << " caught up (COALESCED), " << r.resumes_snapshot << " from a SNAPSHOT\n";
  }
  out << "  Pushes:          sent " << r.pushes_sent << ", seen moving " << r.pushes_visible << " ("
      << fmt("%.1f", visible_pct) << "%), worst send lag "
      << fmt("%.3f", us_to_ms(r.push_send_lag_max_us)) << " ms; during the measured time "
      << r.pushes_sent_in_window << " sent ("
      << grouped(r.duration_s > 0 ? static_cast<double>(r.pushes_sent_in_window) / r.duration_s : 0)
      << "/s)";
  if (c.push_mode == PushMode::kSetTarget) {
    out << ", " << r.set_targets_completed_in_window << " SetTarget calls completed ("
        << grouped(r.duration_s > 0
                       ? static_cast<double>(r.set_targets_completed_in_window) / r.duration_s
                       : 0)
        << "/s)";
  }
  out << "\n";
  if (r.server) {
    out << "  Server:          " << static_cast<std::uint64_t>(r.server->ticks) << " ticks, "
        << static_cast<std::uint64_t>(r.server->missed_ticks) << " missed; tick lateness mean "
        << fmt("%.3f", r.server->lateness_mean_ms) << " ms, p99 <= "
        << fmt("%.3f", r.server->lateness_p99_ms) << " ms\n";
  } else {
    out << "  Server:          not scraped"
        << (r.server_error.empty() ? std::string() : " (" + r.server_error + ")") << "\n";
  }
  out << "  CPU:             ";
  if (r.server_cpu_s) {
    out << "server " << fmt("%.2f", *r.server_cpu_s) << " s";
    if (r.object_updates > 0) {
      out << " (" << fmt("%.1f", *r.server_cpu_s * 1e9 / static_cast<double>(r.object_updates))
          << " ns per delivered update)";
    }
    out << ", ";
  } else {
    out << "server unknown (--server-pid), ";
  }
  out << "harness " << (r.client_cpu_s ? fmt("%.2f", *r.client_cpu_s) + " s" : "unknown") << "\n";
  if (r.server_rss_bytes) {
    constexpr double kMiB = 1024.0 * 1024.0;
    out << "  Server memory:   " << fmt("%.1f", static_cast<double>(*r.server_rss_bytes) / kMiB)
        << " MiB resident at the end";
    if (r.server_rss_before_bytes) {
      out << " (" << fmt("%.1f", static_cast<double>(*r.server_rss_before_bytes) / kMiB)
          << " MiB before the run)";
    }
    if (r.server_peak_rss_bytes) {
      out << ", peak " << fmt("%.1f", static_cast<double>(*r.server_peak_rss_bytes) / kMiB)
          << " MiB";
    }
    out << "\n";
  }
  out << "\nLatency distribution (ms):\n";
  print_percentile_line(out, "frame gap", r.gap);
  print_percentile_line(out, "push-to-visible", r.push_to_visible);
  print_percentile_line(out, "staleness", r.staleness);
  out << "\nFrame gap histogram (ms):\n" << ascii_histogram(r.gap);
  out << "\nPush-to-visible histogram (ms):\n" << ascii_histogram(r.push_to_visible);
  out << "\nErrors:";
  if (r.errors.empty()) {
    out << " none\n";
  } else {
    out << "\n";
    for (const auto& [code, count] : r.errors) out << "  [" << code << "] " << count << "\n";
  }
}

}  // namespace rotsync::load
