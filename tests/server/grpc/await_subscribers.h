// A test's wait for the server side of a stream: a Subscribe call returns to
// the client before the server has registered the subscriber, and a tick
// run before that sends it nothing.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <string>
#include <thread>

#include "server/runtime/room_registry.h"

namespace rotsync::grpc_service {

// Returns once room `id` has `n` subscribers registered; fails the test
// after 10 s. Polls: the registry has no notification for this, and a test
// must not add one to the server.
inline void await_subscribers(runtime::RoomRegistry& registry, const std::string& id,
                              std::size_t n) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (;;) {
    auto hub = registry.get(id);
    if (hub.ok() && (*hub)->publisher->subscriber_count() == n) return;
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "no subscriber on " << id;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace rotsync::grpc_service
