// Benchmarks of the batch RotateTowards stepper (rotsync::math::TurnSet)
// against the straightforward per-object step, and its accuracy against the
// double-precision rotate_towards trajectory. Figures, commands and machine:
// docs/BENCHMARKS.md.
//
//   BM_TurnSetStep/N          TurnSet::step() over N turns, all moving
//   BM_GlmSlerpStep/N         baseline: float glm::quat array, true 3D angle,
//                             glm::slerp (Unity's RotateTowards algorithm)
//   BM_DoubleRotateTowards/N  rotsync::math::rotate_towards over dquats
//   BM_StreamCeiling/N        the memory traffic of TurnSet::step() without
//                             its arithmetic: the bandwidth bound
//   BM_Room/N/P               a room of N objects of which P percent move:
//                             step, copy back, erase arrived, start new turns
//   BM_RoomPhases/N/P         the same, with each of the four parts timed
//   BM_TurnSetAccuracy/N      (one iteration) max 3D angle error of TurnSet
//                             and of the glm baseline against the double
//                             rotate_towards trajectory, every step of every
//                             turn until arrival
//   BM_TurnSetAccuracyHard    the same for hard turns: near 180 degrees, tiny
//                             angles, tiny and huge limits, long turns
//
// Counters: "per_object" is seconds of CPU time per object per step (shown
// with an SI prefix: "4.1n" is 4.1 ns); items_per_second is its inverse.
// Accuracy benchmarks report "max_err_rad" and fail (ERROR OCCURRED, which
// the smoke ctest catches) when TurnSet exceeds its documented 1e-6 rad.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/ext/quaternion_common.hpp>
#include <glm/ext/quaternion_float.hpp>
#include <glm/ext/quaternion_geometric.hpp>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/rotate_towards.h"
#include "rotsync/math/turn_set.h"
#include "rotsync/math/types.h"

namespace {

using rotsync::math::Quat;
using rotsync::math::TurnSet;

constexpr double kDeg = rotsync::math::kPi / 180.0;
// Per-step limits of the benchmark turns: 0.5 to 5 degrees (at 60 Hz, 30 to
// 300 degrees per second).
constexpr double kMinLimitDeg = 0.5, kMaxLimitDeg = 5.0;
constexpr double kMinLimit = kMinLimitDeg * kDeg;
constexpr double kMaxLimit = kMaxLimitDeg * kDeg;
// Turns of the timed benchmarks are at least this long, so that none arrives
// before they are re-armed (every kRearmPeriod steps, with the timer paused):
// the earliest arrival is on step 90 / 5 = 18.
constexpr double kMinTurnAngleDeg = 90.0;
constexpr double kMinTurnAngle = kMinTurnAngleDeg * kDeg;
constexpr int kRearmPeriod =
    static_cast<int>(kMinTurnAngleDeg / kMaxLimitDeg) - 1;  // 17 steps
static_assert(kRearmPeriod == 17);

struct Turn {
  Quat start;
  Quat target;
  double limit;  // 3D angle per step, radians
};

// Uniformly distributed unit quaternion (Shoemake).
Quat random_quat(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = 2 * rotsync::math::kPi * u(rng),
               u3 = 2 * rotsync::math::kPi * u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return rotsync::math::quat_xyzw(a * std::sin(u2), a * std::cos(u2),
                                  b * std::sin(u3), b * std::cos(u3));
}

// n turns from a random start to a random target at least min_angle away,
// with a random limit in [kMinLimit, kMaxLimit]. Deterministic per seed.
std::vector<Turn> make_turns(std::size_t n, std::uint64_t seed,
                             double min_angle = kMinTurnAngle) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> limit(kMinLimit, kMaxLimit);
  std::vector<Turn> turns(n);
  for (auto& t : turns) {
    t.start = random_quat(rng);
    do {
      t.target = random_quat(rng);
    } while (rotsync::math::angle_between(t.start, t.target) < min_angle);
    t.limit = limit(rng);
  }
  return turns;
}

glm::quat to_float(const Quat& q) { return glm::quat(q); }

void arm(TurnSet& set, const std::vector<Turn>& turns) {
  set.clear();
  for (std::size_t i = 0; i < turns.size(); ++i) {
    set.add(static_cast<std::uint32_t>(i), turns[i].start, turns[i].target,
            turns[i].limit);
  }
}

void set_per_object(benchmark::State& state, std::size_t objects) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(objects));
  state.counters["per_object"] = benchmark::Counter(
      static_cast<double>(objects),
      benchmark::Counter::kIsIterationInvariantRate |
          benchmark::Counter::kInvert);
}

// The baseline: Unity's RotateTowards on GLM floats. angle is the true 3D
// angle (2 acos |dot|); within the limit the target, otherwise slerp by the
// fraction limit / angle of the way (glm::slerp takes the shorter arc).
inline glm::quat glm_rotate_towards(const glm::quat& q, const glm::quat& t,
                                    float limit) {
  const float d = std::min(std::abs(glm::dot(q, t)), 1.0f);
  const float angle = 2.0f * std::acos(d);
  if (angle <= limit) return t;
  return glm::slerp(q, t, limit / angle);
}

// Times `step` (one step of every object), re-arming every turn with
// `rearm` every kRearmPeriod steps with the timer paused, so that no turn
// arrives while timed. One untimed step after each re-arm leaves the caches
// as the timed steps find them (re-arming has just written every array).
template <typename Rearm, typename Step>
void time_steps(benchmark::State& state, Rearm rearm, Step step) {
  rearm();
  step();
  int since_arm = 1;
  for (auto _ : state) {
    if (since_arm == kRearmPeriod) {
      state.PauseTiming();
      rearm();
      step();
      since_arm = 1;
      state.ResumeTiming();
    }
    step();
    benchmark::ClobberMemory();
    ++since_arm;
  }
}

// --- Throughput ------------------------------------------------------------

void BM_TurnSetStep(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto turns = make_turns(n, 1);
  TurnSet set;
  set.reserve(n);
  std::size_t arrivals = 0;
  time_steps(state, [&] { arm(set, turns); }, [&] { arrivals += set.step(); });
  set_per_object(state, n);
  // 0: every object moved in every timed step.
  state.counters["arrivals"] = static_cast<double>(arrivals);
  state.counters["bytes_per_turn"] =
      static_cast<double>(TurnSet::kBytesPerTurn);
}

void BM_GlmSlerpStep(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto turns = make_turns(n, 1);
  std::vector<glm::quat> start(n), q(n), t(n);
  std::vector<float> limit(n);
  for (std::size_t i = 0; i < n; ++i) {
    start[i] = to_float(turns[i].start);
    t[i] = to_float(turns[i].target);
    limit[i] = static_cast<float>(turns[i].limit);
  }
  auto step = [&] {
    for (std::size_t i = 0; i < n; ++i) {
      q[i] = glm_rotate_towards(q[i], t[i], limit[i]);
    }
  };
  time_steps(state, [&] { q = start; }, step);
  benchmark::DoNotOptimize(q.data());
  set_per_object(state, n);
}

void BM_DoubleRotateTowards(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto turns = make_turns(n, 1);
  std::vector<Quat> start(n), q(n), t(n);
  std::vector<double> limit(n);
  for (std::size_t i = 0; i < n; ++i) {
    start[i] = turns[i].start;
    t[i] = turns[i].target;
    limit[i] = turns[i].limit;
  }
  auto step = [&] {
    for (std::size_t i = 0; i < n; ++i) {
      q[i] = rotsync::math::rotate_towards(q[i], t[i], limit[i]);
    }
  };
  time_steps(state, [&] { q = start; }, step);
  benchmark::DoNotOptimize(q.data());
  set_per_object(state, n);
}

// The memory ceiling of TurnSet::step(): the same number and shape of array
// accesses per object (14 float arrays and 1 int array read, 1 int array
// read and written, 4 float arrays written: the 80 of TurnSet's 84 bytes per
// turn that a step touches, 100 bytes moved with the write-allocate reads of
// the 4 arrays only written) with almost
// no arithmetic. When TurnSet::step() takes as long as this, memory
// bandwidth is what limits it.
struct StreamArrays {
  std::array<const float*, 14> in;
  const std::int32_t* in_int;
  std::int32_t* rmw;
  std::array<float*, 4> out;
};

__attribute__((noinline)) void stream_pass(const StreamArrays& a,
                                           std::size_t n) {
  const float *i0 = a.in[0], *i1 = a.in[1], *i2 = a.in[2], *i3 = a.in[3],
              *i4 = a.in[4], *i5 = a.in[5], *i6 = a.in[6], *i7 = a.in[7],
              *i8 = a.in[8], *i9 = a.in[9], *i10 = a.in[10], *i11 = a.in[11],
              *i12 = a.in[12], *i13 = a.in[13];
  const std::int32_t* ii = a.in_int;
  std::int32_t* r = a.rmw;
  float *o0 = a.out[0], *o1 = a.out[1], *o2 = a.out[2], *o3 = a.out[3];
  // Distinct vectors, as in TurnSet: see math/src/turn_set.cc.
#if defined(__clang__)
#pragma clang loop vectorize(assume_safety)
#elif defined(__GNUC__)
#pragma GCC ivdep
#endif
  for (std::size_t i = 0; i < n; ++i) {
    const float x = i0[i] + i1[i] + i2[i] + i3[i] + i4[i] + i5[i] + i6[i];
    const float y = i7[i] + i8[i] + i9[i] + i10[i] + i11[i] + i12[i] + i13[i];
    o0[i] = x;
    o1[i] = y;
    o2[i] = x + y;
    o3[i] = x - y;
    r[i] += ii[i];
  }
}

void BM_StreamCeiling(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<std::vector<float>> in(14, std::vector<float>(n, 1.0f));
  std::vector<std::vector<float>> out(4, std::vector<float>(n));
  std::vector<std::int32_t> in_int(n, 1), rmw(n, 0);
  StreamArrays a{};
  for (std::size_t k = 0; k < 14; ++k) a.in[k] = in[k].data();
  for (std::size_t k = 0; k < 4; ++k) a.out[k] = out[k].data();
  a.in_int = in_int.data();
  a.rmw = rmw.data();
  for (auto _ : state) {
    stream_pass(a, n);
    benchmark::ClobberMemory();
  }
  set_per_object(state, n);
}

// A room as the tick engine holds it: every object's orientation, and a
// TurnSet of the moving ones only. Per tick: step(), copy the moving
// orientations back, erase the arrived turns, and (to hold the moving share
// steady, as clients keep sending targets) start as many new turns on idle
// objects as arrived. Everything is timed, the new turns included.
// kPhases: also time each part with steady_clock (five clock reads per
// tick, which BM_Room without it does not pay) and report it per moving
// object.
template <bool kPhases>
void room_benchmark(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto percent = static_cast<std::size_t>(state.range(1));
  const std::size_t moving = std::max<std::size_t>(1, n * percent / 100);
  std::mt19937_64 rng(7);
  std::vector<glm::quat> room(n);
  for (auto& q : room) q = to_float(random_quat(rng));
  // New targets and limits, drawn in order; idle objects in random order.
  constexpr std::size_t kPool = 4096;
  std::vector<Quat> targets(kPool);
  std::vector<double> limits(kPool);
  std::uniform_real_distribution<double> limit(kMinLimit, kMaxLimit);
  for (std::size_t i = 0; i < kPool; ++i) {
    targets[i] = random_quat(rng);
    limits[i] = limit(rng);
  }
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::uint8_t> is_moving(n, 0);
  std::size_t next_object = 0, next_target = 0;

  TurnSet set;
  set.reserve(moving);
  auto start_turns = [&](std::size_t count) {
    for (std::size_t c = 0; c < count; ++c) {
      std::uint32_t key;
      do {
        key = order[next_object];
        next_object = next_object + 1 == n ? 0 : next_object + 1;
      } while (is_moving[key]);
      is_moving[key] = 1;
      const glm::quat& q = room[key];
      set.add(key, rotsync::math::quat_xyzw(q.x, q.y, q.z, q.w),
              targets[next_target], limits[next_target]);
      next_target = (next_target + 1) % kPool;
    }
  };
  start_turns(moving);

  using Clock = std::chrono::steady_clock;
  std::array<Clock::duration, 4> phase{};  // step, copy, erase, add
  auto lap = [&](Clock::time_point& t0, int which) {
    if constexpr (kPhases) {
      const auto t1 = Clock::now();
      phase[static_cast<std::size_t>(which)] += t1 - t0;
      t0 = t1;
    }
  };
  auto tick = [&] {
    Clock::time_point t0;
    if constexpr (kPhases) t0 = Clock::now();
    const std::size_t arrived = set.step();
    lap(t0, 0);
    const auto size = static_cast<TurnSet::Index>(set.size());
    for (TurnSet::Index i = 0; i < size; ++i) {
      room[set.key(i)] = set.orientation_f(i);
    }
    lap(t0, 1);
    if (arrived > 0) {
      for (auto i = static_cast<std::int64_t>(size) - 1; i >= 0; --i) {
        const auto j = static_cast<TurnSet::Index>(i);
        if (set.arrived(j)) {
          is_moving[set.key(j)] = 0;
          set.erase(j);
        }
      }
      lap(t0, 2);
      start_turns(arrived);
      lap(t0, 3);
    }
    return arrived;
  };
  // Let the arrivals spread out before measuring.
  for (int warm = 0; warm < 400; ++warm) tick();
  phase = {};

  std::size_t arrivals = 0;
  for (auto _ : state) {
    arrivals += tick();
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(room.data());
  const auto ticks = static_cast<double>(state.iterations());
  state.counters["moving"] = static_cast<double>(set.size());
  state.counters["per_room_object"] = benchmark::Counter(
      static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                  benchmark::Counter::kInvert);
  state.counters["per_moving_object"] = benchmark::Counter(
      static_cast<double>(moving),
      benchmark::Counter::kIsIterationInvariantRate |
          benchmark::Counter::kInvert);
  state.counters["new_turns_per_tick"] = static_cast<double>(arrivals) / ticks;
  if constexpr (kPhases) {
    const char* names[] = {"step_ns", "copy_ns", "erase_ns", "add_ns"};
    for (std::size_t p = 0; p < 4; ++p) {
      // Wall-clock nanoseconds per moving object per tick.
      state.counters[names[p]] =
          std::chrono::duration<double, std::nano>(phase[p]).count() /
          (ticks * static_cast<double>(moving));
    }
  }
}

void BM_Room(benchmark::State& state) { room_benchmark<false>(state); }
void BM_RoomPhases(benchmark::State& state) { room_benchmark<true>(state); }

// --- Accuracy ----------------------------------------------------------------

struct AccuracyResult {
  double turn_set_max_err = 0;   // rad, 3D angle
  double turn_set_max_norm_err = 0;
  double glm_max_err = 0;        // rad, the float glm::slerp baseline
  std::size_t steps_checked = 0;
  std::size_t bad_arrivals = 0;  // wrong step count or not exactly the target
};

// Steps TurnSet over every turn until all arrive and compares each step with
// the double rotate_towards trajectory from the same start (iterated, as the
// scalar server would run it). Also runs the glm baseline alongside.
AccuracyResult measure_accuracy(const std::vector<Turn>& turns) {
  const std::size_t n = turns.size();
  TurnSet set;
  set.reserve(n);
  arm(set, turns);
  std::vector<Quat> ref(n);
  std::vector<glm::quat> g(n), gt(n);
  std::vector<float> gl(n);
  std::vector<std::uint64_t> expect(n);
  std::vector<Quat> aligned(n);
  for (std::size_t i = 0; i < n; ++i) {
    ref[i] = rotsync::math::normalized(turns[i].start);
    g[i] = to_float(turns[i].start);
    gt[i] = to_float(turns[i].target);
    gl[i] = static_cast<float>(turns[i].limit);
    const double angle = rotsync::math::angle_between(ref[i], turns[i].target);
    expect[i] = std::max<std::uint64_t>(
        1, std::min<std::uint64_t>(
               rotsync::math::steps_to_arrive(angle, turns[i].limit),
               static_cast<std::uint64_t>(TurnSet::kMaxSteps)));
  }
  AccuracyResult r;
  std::vector<std::uint8_t> done(n, 0);
  std::size_t remaining = n;
  for (std::uint64_t k = 1; remaining > 0; ++k) {
    set.step();
    for (std::size_t i = 0; i < n; ++i) {
      if (done[i]) continue;
      const auto ix = static_cast<TurnSet::Index>(i);
      ref[i] = rotsync::math::rotate_towards(ref[i], turns[i].target,
                                             turns[i].limit);
      g[i] = glm_rotate_towards(g[i], gt[i], gl[i]);
      const Quat got = set.orientation(ix);
      r.turn_set_max_err = std::max(
          r.turn_set_max_err, rotsync::math::angle_between(got, ref[i]));
      r.turn_set_max_norm_err = std::max(
          r.turn_set_max_norm_err,
          std::abs(std::sqrt(got.x * got.x + got.y * got.y + got.z * got.z +
                             got.w * got.w) -
                   1.0));
      const glm::quat gf = g[i];
      r.glm_max_err = std::max(
          r.glm_max_err,
          rotsync::math::angle_between(
              rotsync::math::quat_xyzw(gf.x, gf.y, gf.z, gf.w), ref[i]));
      ++r.steps_checked;
      if (set.arrived(ix)) {
        if (static_cast<std::uint64_t>(set.steps_to_arrive(ix)) != expect[i] ||
            k != expect[i] || !(got == set.target(ix))) {
          ++r.bad_arrivals;
        }
        done[i] = 1;
        --remaining;
      }
    }
  }
  return r;
}

void report_accuracy(benchmark::State& state, const AccuracyResult& r) {
  state.counters["max_err_rad"] = r.turn_set_max_err;
  state.counters["max_norm_err"] = r.turn_set_max_norm_err;
  state.counters["glm_max_err_rad"] = r.glm_max_err;
  state.counters["steps_checked"] = static_cast<double>(r.steps_checked);
  state.counters["bad_arrivals"] = static_cast<double>(r.bad_arrivals);
  if (r.turn_set_max_err > 1e-6 || r.turn_set_max_norm_err > 1e-6 ||
      r.bad_arrivals > 0) {
    const std::string msg =
        "TurnSet off its contract: max_err_rad " +
        std::to_string(r.turn_set_max_err) + ", max_norm_err " +
        std::to_string(r.turn_set_max_norm_err) + ", bad_arrivals " +
        std::to_string(r.bad_arrivals);
    state.SkipWithError(msg.c_str());
  }
}

void BM_TurnSetAccuracy(benchmark::State& state) {
  // Not a timing: every turn of the throughput benchmark, and random turns
  // of any angle (from 0), checked at every step.
  const auto n = static_cast<std::size_t>(state.range(0));
  auto turns = make_turns(n, 1);
  const auto any = make_turns(n, 2, 0.0);
  turns.insert(turns.end(), any.begin(), any.end());
  AccuracyResult r;
  for (auto _ : state) r = measure_accuracy(turns);
  report_accuracy(state, r);
}

void BM_TurnSetAccuracyHard(benchmark::State& state) {
  std::mt19937_64 rng(3);
  std::vector<Turn> turns;
  auto axis_turn = [&](double angle, double limit) {
    const Quat s = random_quat(rng);
    std::uniform_real_distribution<double> c(-1, 1);
    rotsync::math::Vec3 axis;
    do {
      axis = rotsync::math::Vec3(c(rng), c(rng), c(rng));
    } while (glm::dot(axis, axis) < 0.01);
    const Quat r = *rotsync::math::from_axis_angle(axis, angle);
    turns.push_back({s, rotsync::math::compose(s, r), limit});
  };
  const double pi = rotsync::math::kPi;
  for (double angle : {pi, pi - 1e-7, pi - 1e-4, pi - 0.01, 3.0, 2.0, 1.0,
                       0.1, 1e-3, 1e-5, 1e-7}) {
    for (double limit : {1e-4, 1e-3, 0.01, 0.0174532, 0.1, 1.0, 3.0, 10.0}) {
      if (angle / limit > 40000) continue;  // keep the run short
      axis_turn(angle, limit);
      axis_turn(angle, limit * (1 + 1e-9));  // arrival on the edge
      axis_turn(angle, angle / std::floor(angle / limit + 1));
    }
  }
  // Exactly opposite targets (-q is the same orientation: angle 0) and the
  // same orientation.
  for (int i = 0; i < 8; ++i) {
    const Quat s = random_quat(rng);
    turns.push_back({s, -s, 0.01});
    turns.push_back({s, s, 0.01});
  }
  AccuracyResult r;
  for (auto _ : state) r = measure_accuracy(turns);
  state.counters["turns"] = static_cast<double>(turns.size());
  report_accuracy(state, r);
}

}  // namespace

BENCHMARK(BM_TurnSetStep)->RangeMultiplier(10)->Range(1000, 1000000);
BENCHMARK(BM_GlmSlerpStep)->RangeMultiplier(10)->Range(1000, 1000000);
BENCHMARK(BM_DoubleRotateTowards)->RangeMultiplier(10)->Range(1000, 1000000);
BENCHMARK(BM_StreamCeiling)->RangeMultiplier(10)->Range(1000, 1000000);
BENCHMARK(BM_Room)
    ->ArgNames({"objects", "moving_percent"})
    ->Args({100000, 1})
    ->Args({100000, 10})
    ->Args({100000, 100})
    ->Args({1000, 10});
BENCHMARK(BM_RoomPhases)
    ->ArgNames({"objects", "moving_percent"})
    ->Args({100000, 1})
    ->Args({100000, 10})
    ->Args({100000, 100});
// Deterministic: one run, whatever --benchmark_repetitions says.
BENCHMARK(BM_TurnSetAccuracy)->Arg(1000)->Arg(100000)->Iterations(1)
    ->Repetitions(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TurnSetAccuracyHard)->Iterations(1)->Repetitions(1)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
