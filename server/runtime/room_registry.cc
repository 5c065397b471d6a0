#include "server/runtime/room_registry.h"

#include <algorithm>

namespace rotsync::runtime {
namespace {

absl::string_view key(std::string_view id) { return absl::string_view(id.data(), id.size()); }

absl::Status not_found(std::string_view id) {
  return absl::NotFoundError("room '" + std::string(id) + "' not found");
}

}  // namespace

absl::StatusOr<std::shared_ptr<RoomHub>> RoomRegistry::create(
    const std::string& id, double tick_hz, core::Nanos start, core::RoomLimits limits,
    std::int64_t create_unix_nanos, std::shared_ptr<RoomPublisher> publisher) {
  std::unique_lock lock(mu_);
  if (rooms_.contains(id)) {
    return absl::AlreadyExistsError("room '" + id + "' already exists");
  }
  if (rooms_.size() >= max_rooms_) {
    return absl::ResourceExhaustedError("the server has " + std::to_string(rooms_.size()) +
                                        " rooms, its configured maximum (--max-rooms)");
  }
  auto hub = std::make_shared<RoomHub>(id, tick_hz, start, limits, create_unix_nanos);
  hub->publisher = std::move(publisher);
  rooms_.emplace(id, hub);
  ++version_;
  return hub;
}

absl::StatusOr<std::shared_ptr<RoomHub>> RoomRegistry::get(std::string_view id) const {
  std::shared_lock lock(mu_);
  const auto it = rooms_.find(key(id));
  if (it == rooms_.end()) return not_found(id);
  return it->second;
}

absl::StatusOr<std::shared_ptr<RoomHub>> RoomRegistry::remove(std::string_view id) {
  std::shared_ptr<RoomHub> hub;
  {
    std::unique_lock lock(mu_);
    const auto it = rooms_.find(key(id));
    if (it == rooms_.end()) return not_found(id);
    hub = std::move(it->second);
    rooms_.erase(it);
    ++version_;
  }
  // Outside the registry lock: closing ends streams, which may take locks of
  // their own.
  if (hub->publisher) hub->publisher->close();
  return hub;
}

std::vector<std::shared_ptr<RoomHub>> RoomRegistry::list(std::string_view after,
                                                         std::size_t limit) const {
  std::vector<std::shared_ptr<RoomHub>> out;
  {
    std::shared_lock lock(mu_);
    for (const auto& [id, hub] : rooms_) {
      if (id > key(after)) out.push_back(hub);
    }
  }
  const std::size_t n = std::min(limit, out.size());
  auto by_id = [](const auto& a, const auto& b) { return a->room.id() < b->room.id(); };
  std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n), out.end(), by_id);
  out.resize(n);
  return out;
}

std::vector<std::shared_ptr<RoomHub>> RoomRegistry::all() const {
  std::shared_lock lock(mu_);
  std::vector<std::shared_ptr<RoomHub>> out;
  out.reserve(rooms_.size());
  for (const auto& [id, hub] : rooms_) out.push_back(hub);
  return out;
}

std::uint64_t RoomRegistry::version() const {
  std::shared_lock lock(mu_);
  return version_;
}

std::size_t RoomRegistry::size() const {
  std::shared_lock lock(mu_);
  return rooms_.size();
}

}  // namespace rotsync::runtime
