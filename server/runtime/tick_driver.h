// TickDriver: runs every room's ticks on their deadlines.
//
// One thread (start()) loops: run every tick that is due, then sleep until
// the earliest next deadline of any room, or until wake() says the set of
// rooms changed. Each room's tick holds that room's lock for the tick's
// work only (apply commands, step, encode the frame); the frame is handed to
// the room's publisher after the lock is released, and the publisher never
// blocks, so the tick never waits on the network.
//
// run_due() is the loop's body with the time passed in, so tests drive it
// with a simulated clock and no thread.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/core/clock.h"
#include "server/core/room.h"
#include "server/runtime/room_registry.h"

namespace rotsync::runtime {

struct TickReport {
  const std::string& room_id;
  core::TickStats stats;
  core::Nanos work;  // time the tick held the room (apply, step, encode)
};

// Told about every tick (metrics). Called on the tick thread; must not block.
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void on_tick(const TickReport& report) = 0;
};

// Which rooms a driver ticks: those whose id hashes to `index` of `count`
// (rotsyncd --tick-threads runs one driver per shard).
struct TickShard {
  unsigned index = 0;
  unsigned count = 1;
};

class TickDriver {
 public:
  // The registry, clock and observer (may be null; shared by every shard's
  // thread, so it must be thread-safe) outlive the driver.
  TickDriver(RoomRegistry& rooms, const core::Clock& clock, TickObserver* observer,
             TickShard shard = {});
  ~TickDriver();  // stops the thread

  // Runs every tick due at `now` (of this shard's rooms). Returns the
  // earliest next deadline of those rooms, or nothing when there are none.
  std::optional<core::Nanos> run_due(core::Nanos now);

  void start();
  // The set of rooms changed (a room was created): recompute the deadline.
  void wake();
  // Ends the thread after the tick in progress. Idempotent.
  void stop();

 private:
  void loop();

  RoomRegistry& rooms_;
  const core::Clock& clock_;
  TickObserver* observer_;
  const TickShard shard_;
  std::uint64_t rooms_version_ = ~std::uint64_t{0};
  std::vector<std::shared_ptr<RoomHub>> hubs_;  // the tick thread's copy

  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;  // guarded by mu_
  bool woken_ = false;     // guarded by mu_
  std::thread thread_;
};

}  // namespace rotsync::runtime
