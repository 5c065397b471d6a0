#include "server/rotsyncd/demo_room.h"

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <spdlog/spdlog.h>

#include "rotsync/math/quaternion.h"

namespace rotsync::rotsyncd {
namespace {

constexpr int kObjects = 8;

// A uniformly distributed unit quaternion (Shoemake's method).
math::Quat random_orientation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = 2 * std::numbers::pi * u(rng), u3 = 2 * std::numbers::pi * u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return math::quat_xyzw(a * std::sin(u2), a * std::cos(u2), b * std::sin(u3), b * std::cos(u3));
}

}  // namespace

absl::StatusOr<std::unique_ptr<DemoRoom>> DemoRoom::start(const config::ServerConfig& config,
                                                         grpc_service::Service& service) {
  auto hub = service.create_room(config.demo_room, config.tick_hz);
  if (!hub.ok()) return hub.status();
  {
    std::lock_guard lock((*hub)->mu);
    for (int i = 1; i <= kObjects; ++i) {
      core::ObjectSpec spec;
      spec.id = "obj-" + std::to_string(i);
      spec.max_speed_rad_per_s = (45.0 + 15.0 * (i - 1)) * std::numbers::pi / 180.0;
      spec.owner = "demo";
      if (auto s = (*hub)->room.create_object(spec); !s.ok()) return s;
    }
  }
  std::unique_ptr<DemoRoom> demo(new DemoRoom(std::move(*hub)));
  demo->thread_ = std::thread([d = demo.get()] { d->run(); });
  spdlog::info("demo room '{}': {} objects turning toward random targets", config.demo_room,
               kObjects);
  return demo;
}

DemoRoom::DemoRoom(std::shared_ptr<runtime::RoomHub> hub) : hub_(std::move(hub)) {}

DemoRoom::~DemoRoom() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void DemoRoom::run() {
  std::mt19937_64 rng(20261215);
  std::unique_lock lock(mu_);
  while (!stopping_) {
    lock.unlock();
    {
      std::lock_guard room_lock(hub_->mu);
      for (int i = 1; i <= kObjects; ++i) {
        const std::string id = "obj-" + std::to_string(i);
        auto info = hub_->room.get_object(id);
        // Deleted by a client, or still turning: leave it alone.
        if (!info.ok() || !info->at_target) continue;
        (void)hub_->room.enqueue({id, core::AbsoluteTarget{random_orientation(rng)}});
      }
    }
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(1500), [this] { return stopping_; });
  }
}

}  // namespace rotsync::rotsyncd
