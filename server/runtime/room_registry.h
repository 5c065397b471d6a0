// RoomRegistry: the server's rooms, each with the lock that guards it.
//
// Threading: the registry is thread-safe. Each RoomHub's `room` may be
// touched only with the hub's `mu` held; RPC handlers hold it for the few
// microseconds of a lookup or a queued command, the tick thread for one
// tick's work (apply, step, encode: never a network write).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <vector>

#include <absl/container/flat_hash_map.h>
#include <absl/status/statusor.h>

#include "server/core/room.h"

namespace rotsync::runtime {

// What the service does with a room's frames. For each tick the tick
// thread, with the hub's lock held, calls sink() and hands it the tick's
// frame, then after_tick() with the room (for what needs the room's state:
// snapshots for new subscribers, catch-up frames for lagging ones); then,
// with the lock released, publish() to send what it encoded.
// Implementations must not block in any of them.
class RoomPublisher {
 public:
  virtual ~RoomPublisher() = default;
  virtual core::FrameSink& sink() = 0;
  virtual void after_tick(const core::Room& room) = 0;
  virtual void publish() = 0;
  // The room is being deleted: end every subscription.
  virtual void close() = 0;
  // Subscribers registered now (any thread).
  virtual std::size_t subscriber_count() const = 0;
};

// room.id() and room.tick_hz() never change and may be read without `mu`.
struct RoomHub {
  RoomHub(std::string id, double tick_hz, core::Nanos start, core::RoomLimits limits,
          std::int64_t created_unix_nanos)
      : room(std::move(id), tick_hz, start, limits), create_unix_nanos(created_unix_nanos) {}

  std::mutex mu;
  core::Room room;                             // guarded by mu
  std::shared_ptr<RoomPublisher> publisher;    // set once, before the first tick
  const std::int64_t create_unix_nanos;        // wall-clock creation time
};

class RoomRegistry {
 public:
  explicit RoomRegistry(std::uint32_t max_rooms) : max_rooms_(max_rooms) {}

  // ALREADY_EXISTS, RESOURCE_EXHAUSTED at max_rooms. The room's first tick
  // is due at `start`.
  absl::StatusOr<std::shared_ptr<RoomHub>> create(
      const std::string& id, double tick_hz, core::Nanos start,
      core::RoomLimits limits, std::int64_t create_unix_nanos,
      std::shared_ptr<RoomPublisher> publisher);
  // NOT_FOUND.
  absl::StatusOr<std::shared_ptr<RoomHub>> get(std::string_view id) const;
  // NOT_FOUND. Returns the removed hub (its publisher is closed).
  absl::StatusOr<std::shared_ptr<RoomHub>> remove(std::string_view id);
  // Ids greater than `after`, ordered, at most `limit`.
  std::vector<std::shared_ptr<RoomHub>> list(std::string_view after,
                                             std::size_t limit) const;
  // Every room, for the tick thread; `version` changes whenever the set of
  // rooms does, so the caller can keep its copy until it changes.
  std::vector<std::shared_ptr<RoomHub>> all() const;
  std::uint64_t version() const;
  std::size_t size() const;

 private:
  const std::uint32_t max_rooms_;
  mutable std::shared_mutex mu_;
  absl::flat_hash_map<std::string, std::shared_ptr<RoomHub>> rooms_;  // guarded by mu_
  std::uint64_t version_ = 0;                                         // guarded by mu_
};

}  // namespace rotsync::runtime
