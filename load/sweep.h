// --sweep subscribers|objects: repeat the run with one dimension raised
// step by step (multiplied by a factor each time) until the objective
// breaks, and report the last load that held.
//
// Objective (each part configurable): every subscriber's achieved frame
// rate (the MINIMUM over subscribers, the worst-served player) at least
// 95% of the tick rate; p99 frame gap at most two tick periods; no errors.
//
// Every step is a complete run (set-up, warm-up, measured time, teardown),
// so steps do not leak load into each other. Thread-safety: as run_load().
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "load/options.h"
#include "load/report.h"

namespace rotsync::load {

enum class SweepDimension { kSubscribers, kObjects };

struct Objective {
  double min_fps_fraction = 0.95;  // of the tick rate, per subscriber (minimum)
  double max_gap_periods = 2.0;    // p99 gap, in tick periods
  std::uint64_t max_errors = 0;
};

// Empty when `report` meets the objective; else why not, in one line.
std::string objective_failure(const Report& report, const Objective& objective);

struct SweepOptions {
  SweepDimension dimension = SweepDimension::kSubscribers;
  double factor = 2.0;          // each step multiplies the dimension (at least +1)
  std::uint32_t max_value = 100'000;  // stop raising beyond this
  std::uint32_t max_steps = 12;
  Objective objective;
};

struct SweepStep {
  std::uint32_t value = 0;  // subscribers or objects per room
  bool held = false;
  std::string why;          // when it did not hold
  Report report;
};

struct SweepResult {
  SweepDimension dimension = SweepDimension::kSubscribers;
  Objective objective;
  std::vector<SweepStep> steps;
  // The highest value that held, if any did.
  std::optional<std::uint32_t> last_held() const;
};

// Starts from base's --subscribers or --objects. Stops at the first step
// that breaks the objective, at max_value or max_steps, or when `stop`
// becomes true. A step whose set-up fails ends the sweep with that status
// only if it is the first; later, it counts as a broken step.
absl::StatusOr<SweepResult> run_sweep(const LoadOptions& base, const SweepOptions& sweep,
                                      std::ostream& progress,
                                      const std::atomic<bool>* stop = nullptr);

// {"sweep": {"dimension", "objective" {...}, "last_held" (or null),
//            "steps": [{"value", "held", "why", "report": to_json(...)}]}}
nlohmann::json to_json(const SweepResult& result);

// One line per step and the verdict.
void print_sweep(std::ostream& out, const SweepResult& result);

const char* sweep_dimension_name(SweepDimension d) noexcept;

}  // namespace rotsync::load
