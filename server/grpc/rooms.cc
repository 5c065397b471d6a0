#include "server/grpc/rooms.h"

#include <mutex>
#include <utility>

namespace rotsync::grpc_service {

Rooms::Rooms(runtime::RoomRegistry& registry, const config::ServerConfig& config,
             const core::Clock& clock, codec::WallClock wall_clock, metrics::Metrics* metrics)
    : registry_(registry),
      config_(config),
      clock_(clock),
      wall_clock_(wall_clock),
      metrics_(metrics) {}

absl::StatusOr<Rooms::Room> Rooms::create(const std::string& id, double tick_hz,
                                          std::shared_ptr<void> claim) {
  core::RoomLimits limits;
  limits.max_objects = config_.max_objects_per_room;
  limits.max_pending_commands = config_.max_pending_commands;
  limits.max_pending_per_source = config_.max_pending_commands_per_principal;
  auto streams = std::make_shared<RoomStreams>(
      id, wall_clock_, RoomStreams::idle_frame_ticks(config_.idle_frame_interval_ms, tick_hz),
      &clock_, metrics_, RoomStreams::idle_frame_ticks(config_.segments_keyframe_ms, tick_hz));
  std::unique_lock lock(mu_);
  // The room's tick clock starts now; its creation time on the wire is the
  // same instant on the wall clock.
  const core::Nanos start = clock_.now();
  auto hub = registry_.create(id, tick_hz, start, limits, wall_clock_.unix_nanos(start), streams);
  if (!hub.ok()) return hub.status();
  Room room{std::move(*hub), std::move(streams)};
  rooms_.insert_or_assign(id, Entry{room, std::move(claim)});
  return room;
}

absl::StatusOr<Rooms::Room> Rooms::get(std::string_view id) const {
  std::shared_lock lock(mu_);
  const auto it = rooms_.find(absl::string_view(id.data(), id.size()));
  if (it == rooms_.end()) return absl::NotFoundError("room '" + std::string(id) + "' not found");
  return it->second.room;
}

absl::Status Rooms::remove(std::string_view id) {
  Entry removed;
  {
    std::unique_lock lock(mu_);
    const auto it = rooms_.find(absl::string_view(id.data(), id.size()));
    if (it == rooms_.end()) {
      return absl::NotFoundError("room '" + std::string(id) + "' not found");
    }
    // Closes the publisher (its streams end NOT_FOUND) outside the
    // registry's lock; ours is held so that a create of the same id waits.
    if (auto hub = registry_.remove(id); !hub.ok()) return hub.status();
    removed = std::move(it->second);
    rooms_.erase(it);
  }
  // The claim (and the last references) go outside the lock.
  return absl::OkStatus();
}

}  // namespace rotsync::grpc_service
