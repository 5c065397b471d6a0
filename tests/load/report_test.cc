#include "load/report.h"

#include <algorithm>
#include <sstream>
#include <vector>
#include <string>

#include <CLI/CLI.hpp>
#include <gtest/gtest.h>
#include <unistd.h>

#include "load/html_report.h"
#include "load/metrics_scrape.h"
#include "load/options.h"
#include "load/proc_stat.h"
#include "load/sweep.h"

namespace rotsync::load {
namespace {

Report sample_report() {
  Report r;
  r.config.rooms = 2;
  r.config.objects = 10;
  r.config.subscribers = 3;
  r.duration_s = 4;
  r.tick_hz = 60;
  r.rooms = 2;
  r.subscribers = 6;
  r.objects = 20;
  r.turning_objects = 10;
  r.frames = 1'440;
  r.object_updates = 14'400;
  r.bytes = 400'000;
  r.frames_per_subscriber = {240, 240, 240, 240, 240, 200};
  r.pushes_sent = 100;
  r.pushes_visible = 98;
  for (std::uint64_t v = 1; v <= 1000; ++v) r.gap.record(16'000 + v);  // 16..17 ms
  r.push_to_visible.record(20'000, 98);
  r.staleness.record(500);
  r.errors["UNAVAILABLE"] = 2;
  SeriesPoint p;
  p.t_s = 1;
  p.interval_s = 1;
  p.frames = 360;
  p.object_updates = 3'600;
  p.bytes = 100'000;
  r.series.push_back(p);
  return r;
}

TEST(Report, JsonHasTheIssueKeys) {
  const nlohmann::json j = to_json(sample_report());
  for (const char* key :
       {"config", "duration_s", "subscribers", "objects", "tick_hz",
        "frames_per_second_per_subscriber", "object_updates_per_second", "bytes_per_second",
        "gap_ms", "push_to_visible_ms", "staleness_ms", "missed_ticks", "errors", "series",
        "pushes", "frames", "rooms", "turning_objects", "server", "server_error"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"server", "metrics", "rooms", "objects", "turning", "subscribers",
                          "connections", "push_rate", "push_mode", "duration_s", "warmup_s",
                          "tick_hz", "room_prefix", "use_existing", "seed", "latency_subscribers"}) {
    EXPECT_TRUE(j["config"].contains(key)) << "config." << key;
  }
  for (const char* h : {"gap_ms", "push_to_visible_ms", "staleness_ms"}) {
    for (const char* key : {"p50", "p90", "p99", "p999", "max", "count"}) {
      EXPECT_TRUE(j[h].contains(key)) << h << "." << key;
      EXPECT_TRUE(j[h][key].is_number()) << h << "." << key;
    }
  }
  EXPECT_EQ(j["config"]["push_mode"], "setTarget");
}

TEST(Report, JsonValuesAreInTheirUnits) {
  const nlohmann::json j = to_json(sample_report());
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 4.0);
  EXPECT_EQ(j["subscribers"].get<int>(), 6);
  EXPECT_DOUBLE_EQ(j["frames_per_second_per_subscriber"]["mean"].get<double>(),
                   (5 * 240.0 + 200) / 6 / 4);
  EXPECT_DOUBLE_EQ(j["frames_per_second_per_subscriber"]["min"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(j["object_updates_per_second"].get<double>(), 3'600.0);
  EXPECT_DOUBLE_EQ(j["bytes_per_second"].get<double>(), 100'000.0);
  EXPECT_NEAR(j["gap_ms"]["p50"].get<double>(), 16.5, 16.5 * 0.01);
  EXPECT_DOUBLE_EQ(j["gap_ms"]["max"].get<double>(), 17.0);
  EXPECT_DOUBLE_EQ(j["push_to_visible_ms"]["p99"].get<double>(), 20.0);
  EXPECT_EQ(j["push_to_visible_ms"]["count"].get<int>(), 98);
  EXPECT_EQ(j["pushes"]["sent"].get<int>(), 100);
  EXPECT_TRUE(j["missed_ticks"].is_null());  // not scraped
  EXPECT_EQ(j["errors"]["UNAVAILABLE"].get<int>(), 2);
  ASSERT_EQ(j["series"].size(), 1u);
  EXPECT_EQ(j["series"][0]["frames"].get<int>(), 360);
}

TEST(Report, MissedTicksComeFromTheServer) {
  Report r = sample_report();
  ServerTickStats s;
  s.ticks = 240;
  s.missed_ticks = 3;
  r.server = s;
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["missed_ticks"].get<int>(), 3);
  EXPECT_EQ(j["server"]["ticks"].get<int>(), 240);
}

TEST(Report, EmptyReportIsWellFormed) {
  const nlohmann::json j = to_json(Report{});
  EXPECT_EQ(j["frames_per_second_per_subscriber"]["min"].get<double>(), 0.0);
  EXPECT_EQ(j["gap_ms"]["p99"].get<double>(), 0.0);
  EXPECT_TRUE(j["errors"].is_object());
  EXPECT_TRUE(j["errors"].empty());
}

TEST(Report, CsvHasAHeaderAndOneRowPerSecond) {
  const std::string csv = to_csv(sample_report().series);
  std::istringstream in(csv);
  std::string header, row, extra;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_FALSE(std::getline(in, extra));
  EXPECT_EQ(header.rfind("t_s,interval_s,frames,frames_per_s,", 0), 0u);
  EXPECT_EQ(row.rfind("1.000,1.000,360,360.00,3600.00,100000.00,", 0), 0u) << row;
}

TEST(Report, SummaryShowsPercentilesHistogramsAndErrors) {
  std::ostringstream out;
  print_summary(out, sample_report());
  const std::string s = out.str();
  EXPECT_NE(s.find("Summary:"), std::string::npos);
  EXPECT_NE(s.find("frame gap"), std::string::npos);
  EXPECT_NE(s.find("p99.9"), std::string::npos);
  EXPECT_NE(s.find("Frame gap histogram"), std::string::npos);
  EXPECT_NE(s.find("[UNAVAILABLE] 2"), std::string::npos);
}

TEST(Report, AsciiHistogramCountsEverySample) {
  Histogram h;
  h.record(1'000, 90);
  h.record(10'000, 10);
  const std::string text = ascii_histogram(h, 5, 20);
  EXPECT_NE(text.find("[      90]"), std::string::npos) << text;
  EXPECT_NE(text.find("[      10]"), std::string::npos) << text;
  EXPECT_EQ(ascii_histogram(Histogram{}), "  (no samples)\n");
}

TEST(HtmlReport, IsOneSelfContainedPageWithCharts) {
  Report r = sample_report();
  r.config.server = "<host>:1";
  const std::string html = to_html(r);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  // 6 series charts and 3 histograms, each a complete inline SVG.
  std::size_t svgs = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) {
    ++svgs;
  }
  EXPECT_EQ(svgs, 9u);
  std::size_t closes = 0;
  for (std::size_t at = html.find("</svg>"); at != std::string::npos;
       at = html.find("</svg>", at + 1)) {
    ++closes;
  }
  EXPECT_EQ(closes, svgs);
  // Nothing is fetched: the only URL is the SVG namespace.
  for (const char* fetch : {"<script", "<link", "src=", "@import", "url("}) {
    EXPECT_EQ(html.find(fetch), std::string::npos) << fetch;
  }
  std::size_t urls = 0;
  for (std::size_t at = html.find("http"); at != std::string::npos; at = html.find("http", at + 1)) {
    EXPECT_EQ(html.compare(at, 26, "http://www.w3.org/2000/svg"), 0) << html.substr(at, 40);
    ++urls;
  }
  EXPECT_EQ(urls, svgs);
  // Text from the configuration is escaped.
  EXPECT_EQ(html.find("<host>"), std::string::npos);
  EXPECT_NE(html.find("&lt;host&gt;"), std::string::npos);
  EXPECT_NE(html.find("UNAVAILABLE"), std::string::npos);
  // An empty report still renders.
  EXPECT_NE(to_html(Report{}).find("no samples"), std::string::npos);
}

TEST(MetricsScrape, ParsesTheSeriesTheReportUses) {
  const char* text =
      "# HELP rotsync_missed_ticks_total deadlines skipped\n"
      "# TYPE rotsync_missed_ticks_total counter\n"
      "rotsync_missed_ticks_total 5\n"
      "rotsync_ticks_total 1000\n"
      "rotsync_tick_lateness_seconds_count 1000\n"
      "rotsync_tick_lateness_seconds_sum 0.05\n"
      "rotsync_tick_lateness_seconds_bucket{le=\"1e-05\"} 100\n"
      "rotsync_tick_lateness_seconds_bucket{le=\"2e-05\"} 900\n"
      "rotsync_tick_lateness_seconds_bucket{le=\"4e-05\"} 1000\n"
      "rotsync_tick_lateness_seconds_bucket{le=\"+Inf\"} 1000\n"
      "rotsync_rooms 2\n";
  const ServerMetrics m = parse_metrics(text);
  EXPECT_EQ(m.missed_ticks_total, 5);
  EXPECT_EQ(m.ticks_total, 1000);
  ASSERT_EQ(m.lateness_buckets.size(), 4u);
  EXPECT_DOUBLE_EQ(m.lateness_buckets[1].first, 2e-5);

  const ServerTickStats s = tick_stats_between(ServerMetrics{}, m);
  EXPECT_EQ(s.missed_ticks, 5);
  EXPECT_DOUBLE_EQ(s.lateness_mean_ms, 0.05);
  EXPECT_DOUBLE_EQ(s.lateness_p50_ms, 0.02);
  EXPECT_DOUBLE_EQ(s.lateness_p99_ms, 0.04);

  ServerMetrics later = m;
  later.missed_ticks_total = 7;
  later.ticks_total = 1500;
  EXPECT_EQ(tick_stats_between(m, later).missed_ticks, 2);
  EXPECT_EQ(tick_stats_between(m, later).ticks, 500);
}

TEST(Objective, HoldsAndBreaksOnEachPart) {
  Report r;
  r.tick_hz = 60;
  r.duration_s = 1;
  r.frames_per_subscriber = {60, 58};
  r.gap.record(16'667, 100);
  const Objective o;
  EXPECT_EQ(objective_failure(r, o), "");

  Report slow = r;
  slow.frames_per_subscriber = {60, 56};  // 56 < 0.95 x 60 = 57
  EXPECT_NE(objective_failure(slow, o).find("min frame rate"), std::string::npos);

  Report gappy = r;
  gappy.gap.record(40'000, 2);  // p99 of 102 samples: rank 101, a 40 ms gap > 33.3 ms
  EXPECT_NE(objective_failure(gappy, o).find("p99 gap"), std::string::npos);

  Report failing = r;
  failing.errors["UNAVAILABLE"] = 1;
  EXPECT_NE(objective_failure(failing, o).find("error"), std::string::npos);
  Objective tolerant;
  tolerant.max_errors = 1;
  EXPECT_EQ(objective_failure(failing, tolerant), "");

  EXPECT_NE(objective_failure(Report{}, o), "");  // nothing measured never holds
}

TEST(Sweep, JsonListsStepsAndTheLastThatHeld) {
  SweepResult result;
  result.dimension = SweepDimension::kObjects;
  SweepStep a;
  a.value = 100;
  a.held = true;
  SweepStep b;
  b.value = 200;
  b.held = false;
  b.why = "p99 gap 40 ms > 33.33 ms";
  result.steps = {a, b};
  EXPECT_EQ(result.last_held(), 100u);
  const nlohmann::json j = to_json(result);
  EXPECT_EQ(j["sweep"]["dimension"], "objects");
  EXPECT_EQ(j["sweep"]["last_held"].get<int>(), 100);
  ASSERT_EQ(j["sweep"]["steps"].size(), 2u);
  EXPECT_EQ(j["sweep"]["steps"][1]["why"], b.why);
  EXPECT_TRUE(j["sweep"]["steps"][0]["report"].contains("gap_ms"));
  std::ostringstream out;
  print_sweep(out, result);
  EXPECT_NE(out.str().find("Last load that held: objects = 100"), std::string::npos) << out.str();
  EXPECT_TRUE(to_json(SweepResult{})["sweep"]["last_held"].is_null());
}

TEST(Options, FlagsSetEveryField) {
  LoadOptions o;
  CLI::App app;
  add_flags(app, o);
  // CLI11 takes an argument vector last-first.
  std::vector<std::string> args{
      "--server",    "10.0.0.1:6000", "--metrics",  "",        "--rooms",         "3",
      "--objects",   "70",            "--turning",  "0.25",    "--subscribers",   "4",
      "--connections", "5",           "--push-rate", "250",    "--push-mode",     "Sync",
      "--duration",  "7.5",           "--warmup",   "1.5",     "--tick-hz",       "30",
      "--speed",     "2",             "--room-prefix", "x-",   "--use-existing",  "--seed",
      "9",           "--no-progress", "--json",     "a.json",  "--csv",           "a.csv",
      "--html",      "a.html",        "--sweep",    "objects"};
  std::reverse(args.begin(), args.end());
  app.parse(args);
  EXPECT_EQ(o.server, "10.0.0.1:6000");
  EXPECT_EQ(o.metrics, "");
  EXPECT_EQ(o.rooms, 3u);
  EXPECT_EQ(o.objects, 70u);
  EXPECT_DOUBLE_EQ(o.turning, 0.25);
  EXPECT_EQ(o.turning_per_room(), 18u);  // round(17.5)
  EXPECT_EQ(o.subscribers, 4u);
  EXPECT_EQ(o.connections, 5u);
  EXPECT_DOUBLE_EQ(o.push_rate, 250);
  EXPECT_EQ(o.push_mode, PushMode::kSync);
  EXPECT_DOUBLE_EQ(o.duration_s, 7.5);
  EXPECT_DOUBLE_EQ(o.warmup_s, 1.5);
  EXPECT_DOUBLE_EQ(o.tick_hz, 30);
  EXPECT_DOUBLE_EQ(o.speed_rad_per_s, 2);
  EXPECT_EQ(o.room_prefix, "x-");
  EXPECT_TRUE(o.use_existing);
  EXPECT_EQ(o.seed, 9u);
  EXPECT_FALSE(o.progress);
  EXPECT_EQ(o.json_path, "a.json");
  EXPECT_EQ(o.csv_path, "a.csv");
  EXPECT_EQ(o.html_path, "a.html");
  EXPECT_EQ(o.sweep, "objects");
  EXPECT_EQ(o.total_subscribers(), 12u);
  EXPECT_EQ(o.total_objects(), 210u);
}

TEST(Options, FlagsRefuseOutOfRangeValues) {
  for (const char* bad : {"--rooms 0", "--turning 1.5", "--push-mode fast", "--tick-hz 500",
                          "--duration 0", "--sweep rooms", "--connections 0"}) {
    LoadOptions o;
    CLI::App app;
    add_flags(app, o);
    EXPECT_THROW(app.parse(bad, false), CLI::ParseError) << bad;
  }
}

TEST(Options, ValidateNamesTheFlag) {
  LoadOptions o;
  EXPECT_EQ(o.validate(), "");
  o.turning = 0;
  EXPECT_NE(o.validate().find("--turning"), std::string::npos);
  o.push_rate = 0;
  EXPECT_EQ(o.validate(), "");
  o = LoadOptions{};
  o.push_mode = PushMode::kSync;
  o.subscribers = 0;
  EXPECT_NE(o.validate().find("--push-mode"), std::string::npos);
}

}  // namespace
}  // namespace rotsync::load

namespace rotsync::load {
namespace {

TEST(ProcStat, ParsesUserAndSystemTicks) {
  // A command name with spaces and a ')' must not shift the fields.
  const char* line =
      "1234 (rotsyncd (x) y) S 1 1234 1234 0 -1 4194560 5000 0 0 0 250 50 0 0 20 0 9 0 100 "
      "1000000 2000 18446744073709551615\n";
  const auto cpu = parse_proc_stat_cpu(line, 100);
  ASSERT_TRUE(cpu.has_value());
  EXPECT_DOUBLE_EQ(*cpu, 3.0);  // (250 + 50) / 100
  EXPECT_FALSE(parse_proc_stat_cpu("garbage", 100).has_value());
  EXPECT_FALSE(parse_proc_stat_cpu("1 (x) S 1 2", 100).has_value());
}

TEST(ProcStat, ReadsThisProcess) {
  const auto cpu = process_cpu_seconds(::getpid());
  ASSERT_TRUE(cpu.has_value());
  EXPECT_GE(*cpu, 0.0);
  EXPECT_FALSE(process_cpu_seconds(-1).has_value());
}

TEST(ProcStatus, ParsesResidentAndPeak) {
  const char* status =
      "Name:\trotsyncd\nVmPeak:\t  900000 kB\nVmHWM:\t    2048 kB\nVmRSS:\t    1536 kB\n"
      "Threads:\t9\n";
  const auto m = parse_proc_status_memory(status);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->rss_bytes, 1536u * 1024);
  EXPECT_EQ(m->peak_rss_bytes, 2048u * 1024);
  EXPECT_FALSE(parse_proc_status_memory("VmRSS:\t 12 kB\n").has_value());        // no VmHWM
  EXPECT_FALSE(parse_proc_status_memory("VmRSS:\t 12 MB\nVmHWM:\t 1 kB\n").has_value());
  EXPECT_FALSE(parse_proc_status_memory("VmRSSX:\t 12 kB\nVmHWM:\t 1 kB\n").has_value());
}

TEST(ProcStatus, ReadsThisProcess) {
  // 4 MiB touched: resident memory includes it.
  std::vector<char> block(4 << 20, 1);
  ASSERT_EQ(block[block.size() / 2], 1);
  const auto m = process_memory(::getpid());
  ASSERT_TRUE(m.has_value());
  EXPECT_GE(m->rss_bytes, block.size());
  EXPECT_GE(m->peak_rss_bytes, m->rss_bytes);
  EXPECT_FALSE(process_memory(-1).has_value());
}

}  // namespace
}  // namespace rotsync::load
