// Exact checks of an absl::Status, for the libraries whose tests pin every
// refusal's code and whole message (the codec, the auth library): a changed
// field path or wording fails the test. Header-only.
#pragma once

#include <string>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <gtest/gtest.h>

namespace rotsync::testing {

inline std::string message(const absl::Status& s) {
  const absl::string_view m = s.message();
  return std::string(m.data(), m.size());
}

template <typename T>
absl::Status status_of(const absl::StatusOr<T>& r) {
  return r.status();
}
inline absl::Status status_of(const absl::Status& s) { return s; }

}  // namespace rotsync::testing

// The exact status of `expr` (a Status or a StatusOr): code and whole message.
#define EXPECT_STATUS(expr, want_code, want_text)                       \
  do {                                                                 \
    const absl::Status status_ = ::rotsync::testing::status_of(expr);  \
    EXPECT_EQ(status_.code(), (want_code)) << status_;                 \
    EXPECT_EQ(::rotsync::testing::message(status_), (want_text));      \
  } while (0)

#define EXPECT_INVALID(expr, text) \
  EXPECT_STATUS(expr, absl::StatusCode::kInvalidArgument, text)
