// build/bin/rotsync-load: parses the flags, runs the load test, prints the
// summary and writes the requested files. Exit status: 0 when the run
// completed without errors, 1 when it completed with errors (or a file
// could not be written), 2 for a bad command line or a failed setup.
// With --sweep: see sweep_main() below.
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include <absl/synchronization/mutex.h>
#include <CLI/CLI.hpp>

#include "load/html_report.h"
#include "load/options.h"
#include "load/report.h"
#include "load/runner.h"
#include "load/sweep.h"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

bool write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    std::cerr << "rotsync-load: cannot write " << path << "\n";
    return false;
  }
  return true;
}

std::string sweep_csv(const rotsync::load::SweepResult& result) {
  std::string csv = "value,held,min_fps,mean_fps,object_updates_per_s,gap_p99_ms,"
                    "push_to_visible_p99_ms,errors,why\n";
  for (const auto& s : result.steps) {
    char row[256];
    std::snprintf(row, sizeof row, "%u,%d,%.3f,%.3f,%.1f,%.3f,%.3f,%llu,", s.value, s.held ? 1 : 0,
                  s.report.fps_per_subscriber_min(), s.report.fps_per_subscriber_mean(),
                  s.report.object_updates_per_second(),
                  rotsync::load::us_to_ms(s.report.gap.percentile(99)),
                  rotsync::load::us_to_ms(s.report.push_to_visible.percentile(99)),
                  static_cast<unsigned long long>(s.report.error_count()));
    csv += row;
    // The reason may hold commas; quote it as RFC 4180 does.
    std::string why = s.why;
    for (std::size_t at = why.find('"'); at != std::string::npos; at = why.find('"', at + 2)) {
      why.insert(at, 1, '"');
    }
    csv += "\"" + why + "\"\n";
  }
  return csv;
}

// --sweep: exit 0 once the sweep ran (a step breaking the objective is its
// expected end), 1 if a file could not be written, 2 if the first step's
// set-up failed.
int sweep_main(const rotsync::load::LoadOptions& options) {
  rotsync::load::SweepOptions sweep;
  sweep.dimension = options.sweep == "objects" ? rotsync::load::SweepDimension::kObjects
                                               : rotsync::load::SweepDimension::kSubscribers;
  sweep.factor = options.sweep_factor;
  sweep.max_value = options.sweep_max;
  sweep.max_steps = options.sweep_steps;
  sweep.objective.min_fps_fraction = options.objective_min_fps;
  sweep.objective.max_gap_periods = options.objective_max_gap_periods;
  sweep.objective.max_errors = options.objective_max_errors;
  auto result = rotsync::load::run_sweep(options, sweep, std::cerr, &g_stop);
  if (!result.ok()) {
    std::cerr << "rotsync-load: " << result.status().message() << " ("
              << absl::StatusCodeToString(result.status().code()) << ")\n";
    return 2;
  }
  rotsync::load::print_sweep(std::cout, *result);
  bool files_ok = true;
  if (!options.json_path.empty()) {
    files_ok &= write_file(options.json_path, rotsync::load::to_json(*result).dump(2) + "\n");
  }
  if (!options.csv_path.empty()) files_ok &= write_file(options.csv_path, sweep_csv(*result));
  if (!options.html_path.empty() && !result->steps.empty()) {
    // The page of the last step that held, else of the first.
    const rotsync::load::SweepStep* shown = &result->steps.front();
    for (const auto& s : result->steps) {
      if (s.held) shown = &s;
    }
    files_ok &= write_file(options.html_path, rotsync::load::to_html(shown->report));
  }
  return files_ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  // Debian's Abseil is built without NDEBUG, so absl::Mutex (which gRPC
  // uses for all its locks) records every lock order in a deadlock
  // graph: up to 7% of a process's CPU samples in the load runs
  // (docs/BENCHMARKS.md).
  // Off before any thread starts.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  rotsync::load::LoadOptions options;
  CLI::App app("rotsync-load: drives a rotsyncd like a game does and reports what players feel",
               "rotsync-load");
  rotsync::load::add_flags(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (options.token.empty() && options.token_file.empty()) {
    if (const char* env = std::getenv("ROTSYNC_TOKEN"); env != nullptr) options.token = env;
  }
  if (const std::string why = options.validate(); !why.empty()) {
    std::cerr << "rotsync-load: " << why << "\n";
    return 2;
  }

  // Ctrl-C ends the measured time early; teardown (closing streams,
  // deleting the rooms it created) still runs.
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  if (!options.sweep.empty()) return sweep_main(options);

  auto report = rotsync::load::run_load(options, std::cerr, &g_stop);
  if (!report.ok()) {
    std::cerr << "rotsync-load: " << report.status().message() << " ("
              << absl::StatusCodeToString(report.status().code()) << ")\n";
    return 2;
  }
  rotsync::load::print_summary(std::cout, *report);
  bool files_ok = true;
  if (!options.json_path.empty()) {
    files_ok &= write_file(options.json_path, rotsync::load::to_json(*report).dump(2) + "\n");
  }
  if (!options.csv_path.empty()) {
    files_ok &= write_file(options.csv_path, rotsync::load::to_csv(report->series));
  }
  if (!options.html_path.empty()) {
    files_ok &= write_file(options.html_path, rotsync::load::to_html(*report));
  }
  return files_ok && report->error_count() == 0 ? 0 : 1;
}
