#include "server/runtime/tick_driver.h"

#include <algorithm>
#include <functional>
#include <string>

namespace rotsync::runtime {

TickDriver::TickDriver(RoomRegistry& rooms, const core::Clock& clock,
                       TickObserver* observer, TickShard shard)
    : rooms_(rooms), clock_(clock), observer_(observer), shard_(shard) {}

TickDriver::~TickDriver() { stop(); }

std::optional<core::Nanos> TickDriver::run_due(core::Nanos now) {
  if (const auto v = rooms_.version(); v != rooms_version_) {
    hubs_ = rooms_.all();
    if (shard_.count > 1) {
      std::erase_if(hubs_, [this](const std::shared_ptr<RoomHub>& hub) {
        return std::hash<std::string>{}(hub->room.id()) % shard_.count != shard_.index;
      });
    }
    rooms_version_ = v;
  }
  std::optional<core::Nanos> next;
  for (const auto& hub : hubs_) {
    std::optional<core::TickStats> stats;
    core::Nanos work{0};
    core::Nanos deadline;
    {
      std::lock_guard lock(hub->mu);
      if (hub->publisher) {
        const core::Nanos started = clock_.now();
        stats = hub->room.tick_if_due(now, hub->publisher->sink());
        if (stats) {
          hub->publisher->after_tick(hub->room);
          work = clock_.now() - started;
        }
      }
      deadline = hub->room.schedule().next_deadline();
    }
    if (stats) {
      hub->publisher->publish();
      if (observer_) observer_->on_tick(TickReport{hub->room.id(), *stats, work});
    }
    next = next ? std::min(*next, deadline) : deadline;
  }
  return next;
}

void TickDriver::start() {
  thread_ = std::thread([this] { loop(); });
}

void TickDriver::wake() {
  {
    std::lock_guard lock(mu_);
    woken_ = true;
  }
  cv_.notify_one();
}

void TickDriver::stop() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void TickDriver::loop() {
  std::unique_lock lock(mu_);
  while (!stopping_) {
    lock.unlock();
    const auto next = run_due(clock_.now());
    lock.lock();
    if (stopping_) break;
    if (woken_) {
      woken_ = false;
      continue;
    }
    // Sleep until the earliest deadline (at most a second with no rooms, so
    // an idle server still notices a missed wake-up).
    const core::Nanos wait = next ? *next - clock_.now() : core::Nanos(std::chrono::seconds(1));
    if (wait > core::Nanos(0)) {
      cv_.wait_for(lock, wait, [this] { return stopping_ || woken_; });
    }
  }
}

}  // namespace rotsync::runtime
