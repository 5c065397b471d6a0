// Rooms: the service's rooms, each a runtime room (RoomHub: the simulation
// room under its lock, ticked by the tick threads) with its subscribers
// (RoomStreams, the room's publisher).
//
// Every room is created here, so every room has its RoomStreams and the
// service finds them by type, never by casting the hub's publisher back.
// The runtime's registry still lists the rooms for the tick threads and
// the metrics; both are changed together, under this class's mutex.
//
// A room may carry a claim: an object kept alive as long as the room is
// (the creator's share of its room limit is released when the room goes).
//
// Thread-safety: thread-safe. Lock order: this class's mutex, then the
// registry's; neither is held while a room's lock is taken.
#pragma once

#include <cstdint>
#include <memory>
#include <shared_mutex>
#include <string>
#include <string_view>

#include <absl/container/flat_hash_map.h>
#include <absl/status/statusor.h>

#include "server/codec/model_codec.h"
#include "server/config/server_config.h"
#include "server/core/clock.h"
#include "server/grpc/room_streams.h"
#include "server/runtime/room_registry.h"

namespace rotsync::grpc_service {

class Rooms {
 public:
  struct Room {
    std::shared_ptr<runtime::RoomHub> hub;
    std::shared_ptr<RoomStreams> streams;
  };

  // All outlive the Rooms; `metrics` may be null.
  Rooms(runtime::RoomRegistry& registry, const config::ServerConfig& config,
        const core::Clock& clock, codec::WallClock wall_clock, metrics::Metrics* metrics);

  // A room ticking at `tick_hz` (already validated) from now, with the
  // config's limits. ALREADY_EXISTS, RESOURCE_EXHAUSTED (--max-rooms).
  absl::StatusOr<Room> create(const std::string& id, double tick_hz,
                              std::shared_ptr<void> claim = nullptr);
  // NOT_FOUND.
  absl::StatusOr<Room> get(std::string_view id) const;
  // NOT_FOUND. The room's streams end with NOT_FOUND; its claim is released.
  absl::Status remove(std::string_view id);

  runtime::RoomRegistry& registry() { return registry_; }

 private:
  struct Entry {
    Room room;
    std::shared_ptr<void> claim;
  };

  runtime::RoomRegistry& registry_;
  const config::ServerConfig& config_;
  const core::Clock& clock_;
  const codec::WallClock wall_clock_;
  metrics::Metrics* const metrics_;  // may be null

  mutable std::shared_mutex mu_;
  absl::flat_hash_map<std::string, Entry> rooms_;  // guarded by mu_
};

}  // namespace rotsync::grpc_service
