// A room's tick on the tick thread with every object turning: what the
// issue's "tick work for 1,000,000 turning objects" is. Three variants in
// one run: the tick reporting to a sink that ignores the frame (the
// stepping, the copy back and the change detection), the tick with a
// FrameEncoder as sink (what a room with subscribers of one kind pays),
// and, as the baseline, the same room with every object at rest.
// Figures: docs/BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>

#include "rotsync/math/quaternion.h"
#include "server/codec/frame_encoder.h"
#include "server/core/room.h"

namespace {

using rotsync::core::Nanos;
using rotsync::core::Room;

class IgnoringSink final : public rotsync::core::FrameSink {
 public:
  void begin(rotsync::core::Tick, Nanos) override {}
  void object(std::string_view, rotsync::core::ObjectIndex, const glm::quat& q) override {
    benchmark::DoNotOptimize(q);
    ++objects;
  }
  void removed(std::string_view, rotsync::core::ObjectIndex) override {}
  void end() override {}
  std::uint64_t objects = 0;
};

// Fills `room` with n objects, ids "obj-<n>"; with `turning`, each has a random target at
// least 90 degrees away and a speed so low (1e-4 rad/s) that none arrives
// within any benchmark run: every object moves every tick.
rotsync::core::RoomLimits limits_for(std::size_t n) {
  rotsync::core::RoomLimits limits;
  limits.max_objects = static_cast<std::uint32_t>(n);
  limits.max_pending_commands = static_cast<std::uint32_t>(n);
  return limits;
}

void fill_room(Room& room, std::size_t n, bool turning) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  for (std::size_t i = 0; i < n; ++i) {
    rotsync::core::ObjectSpec spec;
    spec.id = "obj-" + std::to_string(i);
    spec.max_speed_rad_per_s = 1e-4;
    if (!room.create_object(spec).ok()) std::abort();
    if (!turning) continue;
    rotsync::math::Quat target;
    do {
      target = glm::normalize(rotsync::math::Quat(g(rng), g(rng), g(rng), g(rng)));
    } while (std::abs(target.w) > std::cos(0.25 * rotsync::math::kPi));  // >= 90 degrees
    if (!room.enqueue({spec.id, rotsync::core::AbsoluteTarget{target}}).ok()) std::abort();
  }
}

template <typename Sink>
void run(benchmark::State& state, bool turning, Sink& sink) {
  const auto n = static_cast<std::size_t>(state.range(0));
  Room room("bench", 60, Nanos(0), limits_for(n));
  fill_room(room, n, turning);
  Nanos now(0);
  if (!room.tick_if_due(now, sink)) std::abort();  // applies the targets
  std::size_t changed = 0;
  for (auto _ : state) {
    now += room.period();
    const auto stats = room.tick_if_due(now, sink);
    if (!stats) std::abort();
    changed = stats->changed;
  }
  if (turning && changed != n) state.SkipWithError("not every object moved in the last tick");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["ns_per_object"] = benchmark::Counter(
      static_cast<double>(state.iterations() * n),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["changed"] = static_cast<double>(changed);
}

void BM_RoomTickTurning(benchmark::State& state) {
  IgnoringSink sink;
  run(state, true, sink);
}
void BM_RoomTickTurningEncoded(benchmark::State& state) {
  rotsync::codec::FrameEncoder encoder("bench", {}, std::nullopt, {});
  run(state, true, encoder);
}
void BM_RoomTickAtRest(benchmark::State& state) {
  IgnoringSink sink;
  run(state, false, sink);
}

BENCHMARK(BM_RoomTickTurning)->Arg(1000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RoomTickTurningEncoded)
    ->Arg(1000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RoomTickAtRest)->Arg(1000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
