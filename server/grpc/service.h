// The rotsync.v1 service, as executables (rotsyncd) and tests wire it: what
// it needs, the grpc::Service to register, and the first step of shutdown.
//
// (The implementation, rotsync_service.h, derives from the generated
// service bases; keeping it out of this header keeps their hidden-overload
// warnings out of every file that wires the service.)
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <absl/status/statusor.h>

#include <grpcpp/grpcpp.h>

#include "server/codec/model_codec.h"
#include "server/config/server_config.h"
#include "server/core/clock.h"
#include "server/runtime/room_registry.h"

namespace rotsync::metrics {
class Metrics;
}
namespace rotsync::auth {
class Authenticator;
}

namespace rotsync::grpc_service {

class RotsyncService;

// Everything outlives the service.
struct ServiceDeps {
  const config::ServerConfig& config;
  runtime::RoomRegistry& rooms;
  const core::Clock& clock;             // the tick schedule's clock
  codec::WallClock wall_clock;          // frame and room times on the wire
  metrics::Metrics* metrics;            // may be null
  std::function<void()> rooms_changed;  // a room was created (wake the tick thread)
  // Verifies bearer tokens (its keys reloaded by main); null when the
  // server takes none (no --auth-keys).
  auth::Authenticator* tokens = nullptr;
};

class Service {
 public:
  explicit Service(ServiceDeps deps);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // To register with a grpc::ServerBuilder (it must outlive the server).
  ::grpc::Service* grpc_service();
  // Shutdown, step 1: new calls get UNAVAILABLE and every open stream ends
  // with UNAVAILABLE ("the server is shutting down"). Idempotent.
  void begin_shutdown();
  // Step 2: waits until no stream is open and no unary call runs, or until
  // `deadline` (--shutdown-grace-ms); true when idle. Then
  // grpc::Server::Shutdown() with an immediate deadline: its own wait is
  // for clients to close their connections, which need not be awaited.
  bool wait_idle(std::chrono::system_clock::time_point deadline);
  // Open streams (Subscribe, Sync, PushTargets).
  std::uint32_t open_streams() const;
  // A room made in-process (the demo room), the way CreateRoom makes one:
  // with its subscriber streams, the configured limits, ticking from now.
  // `tick_hz` must be valid (config::kMinTickHz..kMaxTickHz).
  absl::StatusOr<std::shared_ptr<runtime::RoomHub>> create_room(const std::string& id,
                                                                double tick_hz);

 private:
  std::unique_ptr<RotsyncService> impl_;
};

}  // namespace rotsync::grpc_service
