#include "load/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "load/runner.h"

namespace rotsync::load {

const char* sweep_dimension_name(SweepDimension d) noexcept {
  return d == SweepDimension::kSubscribers ? "subscribers" : "objects";
}

std::string objective_failure(const Report& r, const Objective& o) {
  char why[256];
  if (r.error_count() > o.max_errors) {
    std::snprintf(why, sizeof why, "%llu error(s)",
                  static_cast<unsigned long long>(r.error_count()));
    return why;
  }
  if (r.tick_hz <= 0 || r.duration_s <= 0) return "nothing was measured";
  const double min_fps = r.fps_per_subscriber_min();
  if (min_fps < o.min_fps_fraction * r.tick_hz) {
    std::snprintf(why, sizeof why, "min frame rate %.2f/s < %.0f%% of %g Hz", min_fps,
                  o.min_fps_fraction * 100, r.tick_hz);
    return why;
  }
  const double p99_gap_ms = us_to_ms(r.gap.percentile(99));
  const double limit_ms = o.max_gap_periods * 1000.0 / r.tick_hz;
  if (p99_gap_ms > limit_ms) {
    std::snprintf(why, sizeof why, "p99 gap %.2f ms > %.2f ms (%g tick periods)", p99_gap_ms,
                  limit_ms, o.max_gap_periods);
    return why;
  }
  return {};
}

std::optional<std::uint32_t> SweepResult::last_held() const {
  std::optional<std::uint32_t> best;
  for (const SweepStep& s : steps) {
    if (s.held && (!best || s.value > *best)) best = s.value;
  }
  return best;
}

absl::StatusOr<SweepResult> run_sweep(const LoadOptions& base, const SweepOptions& sweep,
                                      std::ostream& progress, const std::atomic<bool>* stop) {
  SweepResult result;
  result.dimension = sweep.dimension;
  result.objective = sweep.objective;
  std::uint32_t value =
      sweep.dimension == SweepDimension::kSubscribers ? base.subscribers : base.objects;
  value = std::max<std::uint32_t>(value, 1);
  for (std::uint32_t step = 0; step < sweep.max_steps && value <= sweep.max_value; ++step) {
    if (stop != nullptr && stop->load()) break;
    LoadOptions o = base;
    (sweep.dimension == SweepDimension::kSubscribers ? o.subscribers : o.objects) = value;
    if (base.progress) {
      progress << "--- sweep step " << step + 1 << ": " << sweep_dimension_name(sweep.dimension)
               << " = " << value << "\n";
    }
    auto report = run_load(o, progress, stop);
    SweepStep s;
    s.value = value;
    if (!report.ok()) {
      if (result.steps.empty()) return report.status();
      s.why = "set-up failed: " + std::string(report.status().message());
      result.steps.push_back(std::move(s));
      break;
    }
    s.report = *std::move(report);
    s.why = objective_failure(s.report, sweep.objective);
    s.held = s.why.empty();
    const bool broke = !s.held;
    result.steps.push_back(std::move(s));
    if (broke) break;
    const double next = std::ceil(static_cast<double>(value) * sweep.factor);
    if (next > static_cast<double>(sweep.max_value)) break;
    value = std::max(value + 1, static_cast<std::uint32_t>(next));
  }
  return result;
}

nlohmann::json to_json(const SweepResult& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const SweepStep& s : r.steps) {
    steps.push_back({{"value", s.value}, {"held", s.held}, {"why", s.why}, {"report", to_json(s.report)}});
  }
  nlohmann::json last = nullptr;
  if (auto v = r.last_held()) last = *v;
  return {{"sweep",
           {{"dimension", sweep_dimension_name(r.dimension)},
            {"objective",
             {{"min_fps_fraction", r.objective.min_fps_fraction},
              {"max_gap_periods", r.objective.max_gap_periods},
              {"max_errors", r.objective.max_errors}}},
            {"last_held", last},
            {"steps", steps}}}};
}

void print_sweep(std::ostream& out, const SweepResult& r) {
  out << "\nSweep over " << sweep_dimension_name(r.dimension) << " (objective: min frame rate >= "
      << r.objective.min_fps_fraction * 100 << "% of the tick rate, p99 gap <= "
      << r.objective.max_gap_periods << " tick periods, errors <= " << r.objective.max_errors
      << "):\n";
  char line[512];
  std::snprintf(line, sizeof line, "  %10s  %10s  %10s  %12s  %10s  %8s  %s\n",
                sweep_dimension_name(r.dimension), "min fps", "mean fps", "updates/s",
                "p99 gap ms", "errors", "verdict");
  out << line;
  for (const SweepStep& s : r.steps) {
    std::snprintf(line, sizeof line, "  %10u  %10.2f  %10.2f  %12.0f  %10.2f  %8llu  %s\n",
                  s.value, s.report.fps_per_subscriber_min(), s.report.fps_per_subscriber_mean(),
                  s.report.object_updates_per_second(), us_to_ms(s.report.gap.percentile(99)),
                  static_cast<unsigned long long>(s.report.error_count()),
                  s.held ? "held" : ("broke: " + s.why).c_str());
    out << line;
  }
  if (auto v = r.last_held()) {
    out << "Last load that held: " << sweep_dimension_name(r.dimension) << " = " << *v << "\n";
  } else {
    out << "No step held the objective.\n";
  }
}

}  // namespace rotsync::load
