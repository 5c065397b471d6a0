// The real clock: std::chrono::steady_clock, monotonic.
#pragma once

#include <chrono>

#include "server/core/clock.h"

namespace rotsync::runtime {

class SteadyClock final : public core::Clock {
 public:
  core::Nanos now() const override {
    return std::chrono::duration_cast<core::Nanos>(
        std::chrono::steady_clock::now().time_since_epoch());
  }
};

}  // namespace rotsync::runtime
