// Helpers shared by the codec tests.
#pragma once

#include <cmath>
#include <string>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <gtest/gtest.h>

#include "rotsync/math/quaternion.h"
#include "rotsync/math/types.h"

namespace rotsync::codec::testing {

inline std::string message(const absl::Status& s) {
  const absl::string_view m = s.message();
  return std::string(m.data(), m.size());
}

template <typename T>
absl::Status status_of(const absl::StatusOr<T>& r) {
  return r.status();
}
inline absl::Status status_of(const absl::Status& s) { return s; }

// The exact status a check must give: its code and its whole message, so
// that a changed field path fails the test.
#define EXPECT_STATUS(expr, want_code, want_text)                           \
  do {                                                                     \
    const absl::Status status_ = ::rotsync::codec::testing::status_of(expr); \
    EXPECT_EQ(status_.code(), (want_code)) << status_;                     \
    EXPECT_EQ(::rotsync::codec::testing::message(status_), (want_text));   \
  } while (0)

#define EXPECT_INVALID(expr, text) \
  EXPECT_STATUS(expr, absl::StatusCode::kInvalidArgument, text)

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
