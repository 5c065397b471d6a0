// Helpers shared by the codec tests.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <gtest/gtest.h>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/types.h"
#include "tests/support/status_expect.h"

namespace rotsync::codec::testing {

using ::rotsync::testing::message;
using ::rotsync::testing::status_of;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// Component-wise (not up to sign): the codec promises canonical w >= 0.
inline ::testing::AssertionResult quat_near(const math::Quat& actual,
                                            const math::Quat& expected,
                                            double tolerance = 1e-12) {
  const bool ok = std::abs(actual.x - expected.x) <= tolerance &&
                  std::abs(actual.y - expected.y) <= tolerance &&
                  std::abs(actual.z - expected.z) <= tolerance &&
                  std::abs(actual.w - expected.w) <= tolerance;
  if (ok) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "got (x=" << actual.x << ", y=" << actual.y << ", z=" << actual.z
         << ", w=" << actual.w << "), expected (x=" << expected.x
         << ", y=" << expected.y << ", z=" << expected.z
         << ", w=" << expected.w << ")";
}

}  // namespace rotsync::codec::testing
