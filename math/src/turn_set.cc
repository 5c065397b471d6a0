#include "rotsync/math/turn_set.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/rotate_towards.h"

namespace rotsync::math {
namespace {

// sin and cos on [0, pi/2] (the half-angle phase of a turn never leaves it:
// the target is sign-aligned, so the arc on the 3-sphere is at most pi/2).
// Taylor polynomials to degree 11 and 12: truncation below 5e-9 and 5e-8 at
// pi/2, under float rounding. Plain arithmetic, no library call, so the
// loop below vectorises without -ffast-math and gives the same bits on every
// run on one machine (see ROTSYNC_STEP_CLONES for why only on one).
inline float sin_0_half_pi(float x) {
  const float z = x * x;
  float p = -2.5052108e-8f;      // -1/11!
  p = p * z + 2.7557319e-6f;     // 1/9!
  p = p * z - 1.9841270e-4f;     // -1/7!
  p = p * z + 8.3333333e-3f;     // 1/5!
  p = p * z - 1.6666667e-1f;     // -1/3!
  return x + x * z * p;
}

inline float cos_0_half_pi(float x) {
  const float z = x * x;
  float p = 2.0876757e-9f;       // 1/12!
  p = p * z - 2.7557319e-7f;     // -1/10!
  p = p * z + 2.4801587e-5f;     // 1/8!
  p = p * z - 1.3888889e-3f;     // -1/6!
  p = p * z + 4.1666667e-2f;     // 1/4!
  p = p * z - 0.5f;              // -1/2!
  return 1.0f + z * p;
}

// mask ? a : b for a mask of all ones or all zeros, in integer arithmetic:
// GCC turns `done ? a : b` on loaded floats back into a branch before its
// vectoriser runs, which then gives up ("control flow in loop").
inline float pick(std::uint32_t mask, float a, float b) {
  return std::bit_cast<float>((std::bit_cast<std::uint32_t>(a) & mask) |
                              (std::bit_cast<std::uint32_t>(b) & ~mask));
}

struct Arrays {
  const float *sx, *sy, *sz, *sw, *ux, *uy, *uz, *uw, *tx, *ty, *tz, *tw;
  const float *hi, *lo;
  const std::int32_t* arrive;
  float *cx, *cy, *cz, *cw;
  std::int32_t* step;
};

// GCC on x86-64 compiles the stepping loop twice, for the baseline x86-64
// (SSE2, 4 floats per instruction) and for x86-64-v3 (AVX2 and FMA, 8 floats;
// GCC contracts a * b + c into one FMA there), and picks one when the
// program loads (an ifunc), so the default build stays portable and a
// machine with AVX2 still gets twice the width (which pays while the set
// fits in the L2 cache; for larger sets memory bandwidth decides, whatever
// the width). The two give results that differ in the last bits (FMA
// rounds once), both within the documented accuracy; on one machine every
// run takes the same one, so streams stay bit-identical. An x86-64-v4
// (AVX-512) copy measured no faster. Figures: docs/BENCHMARKS.md.
// -DROTSYNC_NO_STEP_CLONES builds the baseline loop only (to measure it).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    defined(__linux__) && !defined(ROTSYNC_NO_STEP_CLONES)
#define ROTSYNC_STEP_CLONES \
  __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define ROTSYNC_STEP_CLONES
#endif

// One pass over every turn; branch-free so that it vectorises (check with
// -fopt-info-vec: "loop vectorized using 32 byte vectors"). Returns the
// number of turns whose last step this was.
ROTSYNC_STEP_CLONES
std::size_t step_all(const Arrays& a, std::size_t n, std::int32_t steps) noexcept {
  const float* __restrict sx = a.sx;
  const float* __restrict sy = a.sy;
  const float* __restrict sz = a.sz;
  const float* __restrict sw = a.sw;
  const float* __restrict ux = a.ux;
  const float* __restrict uy = a.uy;
  const float* __restrict uz = a.uz;
  const float* __restrict uw = a.uw;
  const float* __restrict tx = a.tx;
  const float* __restrict ty = a.ty;
  const float* __restrict tz = a.tz;
  const float* __restrict tw = a.tw;
  const float* __restrict hi = a.hi;
  const float* __restrict lo = a.lo;
  const std::int32_t* __restrict arrive = a.arrive;
  float* __restrict cx = a.cx;
  float* __restrict cy = a.cy;
  float* __restrict cz = a.cz;
  float* __restrict cw = a.cw;
  std::int32_t* __restrict step = a.step;
  std::int32_t arrived_now = 0;
  // GCC 12 does not use the __restrict of these local copies (it relies on
  // restrict reliably only for parameters): it wants more run-time overlap
  // checks between the 20 arrays than it will emit
  // (vect-max-version-for-alias-checks) and leaves the loop scalar. The
  // arrays are distinct vectors and never overlap: say so.
#if defined(__clang__)
#pragma clang loop vectorize(assume_safety)
#elif defined(__GNUC__)
#pragma GCC ivdep
#endif
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t before = step[i];
    const std::int32_t moving = before < arrive[i] ? 1 : 0;
    // At most to the arrival step (so no overflow: arrive[i] - before >= 1).
    const std::int32_t left = arrive[i] - before;
    const std::int32_t k = before + (moving != 0 ? (steps < left ? steps : left) : 0);
    const float kf = static_cast<float>(k);
    const float p = kf * hi[i] + kf * lo[i];
    const float s = sin_0_half_pi(p);
    const float c = cos_0_half_pi(p);
    const bool done = k >= arrive[i];
    const float qx = c * sx[i] + s * ux[i], ax = tx[i];
    const float qy = c * sy[i] + s * uy[i], ay = ty[i];
    const float qz = c * sz[i] + s * uz[i], az = tz[i];
    const float qw = c * sw[i] + s * uw[i], aw = tw[i];
    const std::uint32_t m = 0u - static_cast<std::uint32_t>(done);
    cx[i] = pick(m, ax, qx);
    cy[i] = pick(m, ay, qy);
    cz[i] = pick(m, az, qz);
    cw[i] = pick(m, aw, qw);
    step[i] = k;
    arrived_now += moving & (done ? 1 : 0);
  }
  return static_cast<std::size_t>(arrived_now);
}

template <typename V>
void move_last_into(V& v, std::size_t i) {
  v[i] = v.back();
  v.pop_back();
}

}  // namespace

std::array<std::vector<float>*, 18> TurnSet::float_columns() noexcept {
  return {&sx_, &sy_, &sz_, &sw_, &ux_, &uy_, &uz_, &uw_, &cx_,
          &cy_, &cz_, &cw_, &tx_, &ty_, &tz_, &tw_, &phase_hi_, &phase_lo_};
}

TurnSet::Index TurnSet::add(std::uint32_t key, const Quat& from,
                            const Quat& target, double max_angle_per_step) {
  for (auto* v : float_columns()) {
    v->emplace_back();
  }
  step_.emplace_back();
  arrive_step_.emplace_back();
  key_.push_back(key);
  const auto i = static_cast<Index>(key_.size() - 1);
  write(i, from, target, max_angle_per_step);
  return i;
}

void TurnSet::restart(Index i, const Quat& target, double max_angle_per_step) {
  write(i, orientation(i), target, max_angle_per_step);
}

void TurnSet::write(Index i, const Quat& from_in, const Quat& target,
                    double max_angle_per_step) {
  assert(max_angle_per_step > 0 && std::isfinite(max_angle_per_step));
  // A float orientation is unit only to ~1e-7; the construction of u below
  // wants an exactly unit start.
  const Quat from = normalized(from_in);
  const double d = from.x * target.x + from.y * target.y + from.z * target.z +
                   from.w * target.w;
  const Quat t = d < 0 ? -target : target;
  const double angle = angle_between(from, t);
  std::uint64_t steps = math::steps_to_arrive(angle, max_angle_per_step);
  double max_angle = max_angle_per_step;
  if (steps > static_cast<std::uint64_t>(kMaxSteps)) {
    steps = kMaxSteps;
    max_angle = angle / kMaxSteps;
  }
  // u: the unit quaternion orthogonal to `from` toward t (Gram-Schmidt in
  // double). For a zero angle it is never used.
  Quat u = t - (d < 0 ? -d : d) * from;
  const double un = std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z + u.w * u.w);
  u = un > 0 ? u / un : Quat(0, 0, 0, 0);
  const double phase = 0.5 * max_angle;
  const float phase_hi = static_cast<float>(phase);

  sx_[i] = static_cast<float>(from.x);
  sy_[i] = static_cast<float>(from.y);
  sz_[i] = static_cast<float>(from.z);
  sw_[i] = static_cast<float>(from.w);
  ux_[i] = static_cast<float>(u.x);
  uy_[i] = static_cast<float>(u.y);
  uz_[i] = static_cast<float>(u.z);
  uw_[i] = static_cast<float>(u.w);
  cx_[i] = sx_[i];
  cy_[i] = sy_[i];
  cz_[i] = sz_[i];
  cw_[i] = sw_[i];
  tx_[i] = static_cast<float>(t.x);
  ty_[i] = static_cast<float>(t.y);
  tz_[i] = static_cast<float>(t.z);
  tw_[i] = static_cast<float>(t.w);
  phase_hi_[i] = phase_hi;
  phase_lo_[i] = static_cast<float>(phase - static_cast<double>(phase_hi));
  step_[i] = 0;
  arrive_step_[i] = static_cast<std::int32_t>(std::max<std::uint64_t>(steps, 1));
}

void TurnSet::erase(Index i) {
  assert(i < size());
  for (auto* v : float_columns()) {
    move_last_into(*v, i);
  }
  move_last_into(step_, i);
  move_last_into(arrive_step_, i);
  move_last_into(key_, i);
}

void TurnSet::clear() noexcept {
  for (auto* v : float_columns()) {
    v->clear();
  }
  step_.clear();
  arrive_step_.clear();
  key_.clear();
}

void TurnSet::reserve(std::size_t n) {
  for (auto* v : float_columns()) {
    v->reserve(n);
  }
  step_.reserve(n);
  arrive_step_.reserve(n);
  key_.reserve(n);
}

std::size_t TurnSet::step(std::int32_t steps) noexcept {
  const Arrays a{sx_.data(),       sy_.data(),       sz_.data(), sw_.data(),
                 ux_.data(),       uy_.data(),       uz_.data(), uw_.data(),
                 tx_.data(),       ty_.data(),       tz_.data(), tw_.data(),
                 phase_hi_.data(), phase_lo_.data(), arrive_step_.data(),
                 cx_.data(),       cy_.data(),       cz_.data(), cw_.data(),
                 step_.data()};
  return step_all(a, size(), steps < 1 ? 1 : steps);
}

Quat TurnSet::orientation(Index i) const noexcept {
  return quat_xyzw(cx_[i], cy_[i], cz_[i], cw_[i]);
}

Quat TurnSet::target(Index i) const noexcept {
  return quat_xyzw(tx_[i], ty_[i], tz_[i], tw_[i]);
}

}  // namespace rotsync::math
