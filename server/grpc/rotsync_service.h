// RotsyncService: rotsync.v1.RotsyncService over the runtime's rooms, on
// gRPC's callback API. Internal to server/grpc: executables use service.h.
//
// Every handler validates its request completely (server/codec) before it
// touches a room, so a rejected request changes nothing; then it holds the
// room's lock for the lookup or the queued command only (microseconds; up
// to one tick's work when the tick thread holds it). Nothing here waits on
// the network: frames leave through RoomStreams and FrameStream, which start
// at most one write per stream and never block.
//
// Subscribe and Sync are registered as raw methods (ByteBuffer), so that a
// frame serialised once is the same bytes for every stream.
//
// Thread-safety: handlers run on gRPC's threads concurrently; everything
// shared is guarded (see RoomRegistry, RoomStreams, FrameStream).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include <absl/container/flat_hash_map.h>
#include <grpcpp/grpcpp.h>

#include "rotsync/v1/rotsync.grpc.pb.h"
#include "server/codec/model_codec.h"
#include "server/config/server_config.h"
#include "server/core/clock.h"
#include "server/grpc/frame_stream.h"
#include "server/grpc/service.h"
#include "server/runtime/room_registry.h"

namespace rotsync::metrics {
class Metrics;
}

namespace rotsync::grpc_service {

// Every method on the callback API; Subscribe and Sync raw.
using ServiceBase = v1::RotsyncService::WithCallbackMethod_CreateRoom<
    v1::RotsyncService::WithCallbackMethod_GetRoom<
    v1::RotsyncService::WithCallbackMethod_ListRooms<
    v1::RotsyncService::WithCallbackMethod_DeleteRoom<
    v1::RotsyncService::WithCallbackMethod_CreateObject<
    v1::RotsyncService::WithCallbackMethod_GetObject<
    v1::RotsyncService::WithCallbackMethod_ListObjects<
    v1::RotsyncService::WithCallbackMethod_DeleteObject<
    v1::RotsyncService::WithCallbackMethod_SetObjectSpeed<
    v1::RotsyncService::WithCallbackMethod_SetTarget<
    v1::RotsyncService::WithCallbackMethod_BatchSetTargets<
    v1::RotsyncService::WithCallbackMethod_PushTargets<
    v1::RotsyncService::WithRawCallbackMethod_Subscribe<
    v1::RotsyncService::WithRawCallbackMethod_Sync<
    v1::RotsyncService::Service>>>>>>>>>>>>>>;

class RotsyncService final : public ServiceBase {
 public:
  explicit RotsyncService(ServiceDeps deps);
  ~RotsyncService() override;

  // Shutdown, step 1: new calls get UNAVAILABLE and every open stream ends
  // with UNAVAILABLE ("the server is shutting down"). Idempotent.
  void begin_shutdown();
  // Shutdown, step 2: waits until no stream is open and no unary handler
  // runs, or until `deadline`. True when idle.
  bool wait_idle(std::chrono::system_clock::time_point deadline);
  // Open streams (Subscribe, Sync, PushTargets).
  std::uint32_t open_streams() const { return open_streams_.load(); }

  // Unary methods.
  ::grpc::ServerUnaryReactor* CreateRoom(::grpc::CallbackServerContext* context,
                                         const v1::CreateRoomRequest* request,
                                         v1::CreateRoomResponse* response) override;
  ::grpc::ServerUnaryReactor* GetRoom(::grpc::CallbackServerContext* context,
                                      const v1::GetRoomRequest* request,
                                      v1::GetRoomResponse* response) override;
  ::grpc::ServerUnaryReactor* ListRooms(::grpc::CallbackServerContext* context,
                                        const v1::ListRoomsRequest* request,
                                        v1::ListRoomsResponse* response) override;
  ::grpc::ServerUnaryReactor* DeleteRoom(::grpc::CallbackServerContext* context,
                                         const v1::DeleteRoomRequest* request,
                                         v1::DeleteRoomResponse* response) override;
  ::grpc::ServerUnaryReactor* CreateObject(::grpc::CallbackServerContext* context,
                                           const v1::CreateObjectRequest* request,
                                           v1::CreateObjectResponse* response) override;
  ::grpc::ServerUnaryReactor* GetObject(::grpc::CallbackServerContext* context,
                                        const v1::GetObjectRequest* request,
                                        v1::GetObjectResponse* response) override;
  ::grpc::ServerUnaryReactor* ListObjects(::grpc::CallbackServerContext* context,
                                          const v1::ListObjectsRequest* request,
                                          v1::ListObjectsResponse* response) override;
  ::grpc::ServerUnaryReactor* DeleteObject(::grpc::CallbackServerContext* context,
                                           const v1::DeleteObjectRequest* request,
                                           v1::DeleteObjectResponse* response) override;
  ::grpc::ServerUnaryReactor* SetObjectSpeed(::grpc::CallbackServerContext* context,
                                             const v1::SetObjectSpeedRequest* request,
                                             v1::SetObjectSpeedResponse* response) override;
  ::grpc::ServerUnaryReactor* SetTarget(::grpc::CallbackServerContext* context,
                                        const v1::SetTargetRequest* request,
                                        v1::SetTargetResponse* response) override;
  ::grpc::ServerUnaryReactor* BatchSetTargets(::grpc::CallbackServerContext* context,
                                              const v1::BatchSetTargetsRequest* request,
                                              v1::BatchSetTargetsResponse* response) override;

  // Streaming methods.
  ::grpc::ServerReadReactor<v1::PushTargetsRequest>* PushTargets(
      ::grpc::CallbackServerContext* context, v1::PushTargetsResponse* response) override;
  ::grpc::ServerWriteReactor<::grpc::ByteBuffer>* Subscribe(
      ::grpc::CallbackServerContext* context, const ::grpc::ByteBuffer* request) override;
  ::grpc::ServerBidiReactor<::grpc::ByteBuffer, ::grpc::ByteBuffer>* Sync(
      ::grpc::CallbackServerContext* context) override;

  // --- for the stream reactors (stream_reactors.cc) ---
  // A stream may open: not shutting down, under --max-streams. On success
  // the stream is counted, and ended by begin_shutdown(), until
  // close_stream().
  absl::Status open_stream(const char* kind, const std::shared_ptr<FrameStream>& stream);
  void close_stream(const char* kind, const FrameStream* stream);
  void rpc_finished(const char* method, const ::grpc::Status& status);
  // Validates and queues targets for one room (SetTarget, batches, streams).
  // `field` prefixes error paths ("targets", or "message 3: targets").
  absl::Status apply_targets(const std::string& room_id,
                             const google::protobuf::RepeatedPtrField<v1::ObjectTarget>& targets,
                             const codec::FieldPath& field, std::size_t* accepted);
  absl::StatusOr<std::shared_ptr<runtime::RoomHub>> subscribe_target(
      const codec::SubscribeOptions& options);
  const ServiceDeps& deps() const { return deps_; }

 private:
  absl::Status check_serving() const;
  absl::Status check_room_id(const std::string& id) const;
  absl::Status check_object_id(const std::string& id) const;
  // Runs body() (returning absl::Status) when the server is serving, and
  // answers with its status.
  template <typename Body>
  ::grpc::ServerUnaryReactor* unary(::grpc::CallbackServerContext* context, const char* method,
                                    Body&& body);
  ::grpc::ServerUnaryReactor* finish(::grpc::CallbackServerContext* context, const char* method,
                                     const absl::Status& status);
  void notify_idle();

  ServiceDeps deps_;
  std::atomic<bool> shutting_down_{false};
  std::atomic<std::uint32_t> open_streams_{0};
  std::atomic<std::uint32_t> unary_running_{0};
  std::mutex idle_mu_;  // with idle_cv_: wait_idle() sleeps until a count drops
  std::condition_variable idle_cv_;
  mutable std::mutex streams_mu_;
  // Open streams, for begin_shutdown(). Guarded by streams_mu_.
  absl::flat_hash_map<const FrameStream*, std::weak_ptr<FrameStream>> streams_;
};

// absl::Status -> grpc::Status, code for code.
::grpc::Status to_grpc(const absl::Status& status);

}  // namespace rotsync::grpc_service
