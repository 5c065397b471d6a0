// Seeded random inputs for property tests. Every generator takes the engine
// so that each test fixes its own seed and a failure reproduces exactly.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "rotsync/math/types.h"

namespace rotsync::math::testing {

using Rng = std::mt19937_64;

// At least this many random cases per property (the floor).
inline constexpr int kPropertyCases = 100'000;

inline double uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// Uniformly distributed over SO(3) (Shoemake, "Uniform random rotations",
// Graphics Gems III), then given a random sign so both hemispheres occur.
inline Quat random_quat(Rng& rng) {
  const double u1 = uniform(rng, 0, 1), u2 = uniform(rng, 0, 2 * kPi),
               u3 = uniform(rng, 0, 2 * kPi);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const Quat q = quat_xyzw(a * std::sin(u2), a * std::cos(u2),
                           b * std::sin(u3), b * std::cos(u3));
  return std::bernoulli_distribution(0.5)(rng) ? q : -q;
}

// Uniform on the unit sphere.
inline Vec3 random_direction(Rng& rng) {
  const double z = uniform(rng, -1, 1), phi = uniform(rng, 0, 2 * kPi);
  const double r = std::sqrt(1 - z * z);
  return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}

// Angle between two directions, accurate at every angle.
inline double vector_angle(const Vec3& a, const Vec3& b) {
  const Vec3 c(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z,
               a.x * b.y - a.y * b.x);
  return std::atan2(std::sqrt(c.x * c.x + c.y * c.y + c.z * c.z),
                    a.x * b.x + a.y * b.y + a.z * b.z);
}

inline double norm4(const Quat& q) {
  return std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
}

inline double degrees(double rad) { return rad * 180.0 / kPi; }
inline double radians(double deg) { return deg * kPi / 180.0; }

}  // namespace rotsync::math::testing
