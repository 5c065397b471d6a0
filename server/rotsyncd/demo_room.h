// DemoRoom: a room of turning objects inside rotsyncd, for ./scripts/run and
// for trying the CLI and clients without writing a producer first
// (--demo-room ID).
//
// It creates the room (the server's default tick rate) with eight objects,
// "obj-1" .. "obj-8", at maximum speeds from 45 to 150 degrees per second,
// and from a thread of its own gives every object that has arrived a new
// random target (a fixed seed: the same sequence every run) about every
// 1.5 seconds. It goes through the room's command queue like any client.
//
// Thread-safety: start() and the destructor from one thread; the destructor
// stops and joins the thread (the room stays until the server stops).
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include <absl/status/statusor.h>

#include "server/config/server_config.h"
#include "server/grpc/service.h"
#include "server/runtime/room_registry.h"

namespace rotsync::rotsyncd {

class DemoRoom {
 public:
  // The room config.demo_room with its objects, made by the service as
  // CreateRoom makes rooms; errors as CreateRoom's.
  static absl::StatusOr<std::unique_ptr<DemoRoom>> start(const config::ServerConfig& config,
                                                         grpc_service::Service& service);
  ~DemoRoom();

 private:
  explicit DemoRoom(std::shared_ptr<runtime::RoomHub> hub);
  void run();

  std::shared_ptr<runtime::RoomHub> hub_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;  // guarded by mu_
  std::thread thread_;
};

}  // namespace rotsync::rotsyncd
