// RotsyncService: rotsync.v1.RotsyncService over the runtime's rooms, on
// gRPC's callback API. Internal to server/grpc: executables use service.h.
//
// Every method is registered raw (raw_message.h): the service parses each
// request itself, so a body protobuf refuses gets INVALID_ARGUMENT naming
// what could not be parsed, and frames serialised once are the same bytes
// for every stream.
//
// Every call takes the same path before it touches a room (unary() for the
// unary methods, the reactors' start for streams): the server is serving;
// the call gate (call_gate.h) authenticates the caller, charges it one RPC
// and checks that its role may call the method; the request parses; its
// room id is valid and in the caller's scope; then the handler, which
// validates the rest completely (server/codec) before it takes the room's
// lock, so a rejected request changes nothing. Targets, from SetTarget, batches and
// streams alike, go through apply_targets(). The room's lock is held for
// the lookup or the queued command only (microseconds; up to one tick's
// work when the tick thread holds it). Nothing here waits on the network:
// frames leave through RoomStreams and FrameStream, which start at most one
// write per stream and never block.
//
// Thread-safety: handlers run on gRPC's threads concurrently; everything
// shared is guarded (see Rooms, RoomStreams, FrameStream).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <absl/container/flat_hash_map.h>
#include <grpcpp/grpcpp.h>

#include "rotsync/math/types.h"
#include "rotsync/v1/rotsync.grpc.pb.h"
#include "server/codec/field_path.h"
#include "server/codec/model_codec.h"
#include "server/grpc/call_gate.h"
#include "server/grpc/call_lifecycle.h"
#include "server/grpc/frame_stream.h"
#include "server/grpc/rooms.h"
#include "server/grpc/service.h"

namespace rotsync::grpc_service {

// Every method on the callback API, raw.
using ServiceBase = v1::RotsyncService::WithRawCallbackMethod_CreateRoom<
    v1::RotsyncService::WithRawCallbackMethod_GetRoom<
    v1::RotsyncService::WithRawCallbackMethod_ListRooms<
    v1::RotsyncService::WithRawCallbackMethod_DeleteRoom<
    v1::RotsyncService::WithRawCallbackMethod_CreateObject<
    v1::RotsyncService::WithRawCallbackMethod_GetObject<
    v1::RotsyncService::WithRawCallbackMethod_ListObjects<
    v1::RotsyncService::WithRawCallbackMethod_DeleteObject<
    v1::RotsyncService::WithRawCallbackMethod_SetObjectSpeed<
    v1::RotsyncService::WithRawCallbackMethod_SetTarget<
    v1::RotsyncService::WithRawCallbackMethod_BatchSetTargets<
    v1::RotsyncService::WithRawCallbackMethod_PushTargets<
    v1::RotsyncService::WithRawCallbackMethod_Subscribe<
    v1::RotsyncService::WithRawCallbackMethod_Sync<
    v1::RotsyncService::Service>>>>>>>>>>>>>>;

using ::grpc::ByteBuffer;
using ::grpc::CallbackServerContext;
using ::grpc::ServerUnaryReactor;

// One target of a request: SetTarget's own fields, or one ObjectTarget of
// a batch or a stream message. `target` is null when the field is unset.
struct TargetEntry {
  const std::string* object_id;
  const v1::Target* target;
};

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
  // A room made in-process (the demo room), as CreateRoom makes one.
  absl::StatusOr<Rooms::Room> create_room(const std::string& id, double tick_hz);

  // --- unary methods ---
  ServerUnaryReactor* CreateRoom(CallbackServerContext* context, const ByteBuffer* request,
                                 ByteBuffer* response) override;
  ServerUnaryReactor* GetRoom(CallbackServerContext* context, const ByteBuffer* request,
                              ByteBuffer* response) override;
  ServerUnaryReactor* ListRooms(CallbackServerContext* context, const ByteBuffer* request,
                                ByteBuffer* response) override;
  ServerUnaryReactor* DeleteRoom(CallbackServerContext* context, const ByteBuffer* request,
                                 ByteBuffer* response) override;
  ServerUnaryReactor* CreateObject(CallbackServerContext* context, const ByteBuffer* request,
                                   ByteBuffer* response) override;
  ServerUnaryReactor* GetObject(CallbackServerContext* context, const ByteBuffer* request,
                                ByteBuffer* response) override;
  ServerUnaryReactor* ListObjects(CallbackServerContext* context, const ByteBuffer* request,
                                  ByteBuffer* response) override;
  ServerUnaryReactor* DeleteObject(CallbackServerContext* context, const ByteBuffer* request,
                                   ByteBuffer* response) override;
  ServerUnaryReactor* SetObjectSpeed(CallbackServerContext* context, const ByteBuffer* request,
                                     ByteBuffer* response) override;
  ServerUnaryReactor* SetTarget(CallbackServerContext* context, const ByteBuffer* request,
                                ByteBuffer* response) override;
  ServerUnaryReactor* BatchSetTargets(CallbackServerContext* context, const ByteBuffer* request,
                                      ByteBuffer* response) override;

  // --- streaming methods (stream reactors: *_reactor.cc) ---
  ::grpc::ServerReadReactor<ByteBuffer>* PushTargets(CallbackServerContext* context,
                                                     ByteBuffer* response) override;
  ::grpc::ServerWriteReactor<ByteBuffer>* Subscribe(CallbackServerContext* context,
                                                    const ByteBuffer* request) override;
  ::grpc::ServerBidiReactor<ByteBuffer, ByteBuffer>* Sync(CallbackServerContext* context) override;

  // --- for the stream reactors ---
  // A stream may open: not shutting down, under --max-streams. On success
  // the stream is counted, and ended by begin_shutdown(), until
  // close_stream().
  absl::Status open_stream(const char* kind, const std::shared_ptr<CallLifecycle>& stream);
  void close_stream(const char* kind, const CallLifecycle* stream);
  void rpc_finished(const char* method, const ::grpc::Status& status);
  // Validates and queues targets of `caller` for one room (whose id is
  // valid and in the caller's scope): the one path of SetTarget,
  // BatchSetTargets, PushTargets and Sync. The caller's token must not have
  // expired; each object must exist and be the caller's to steer (its
  // owner); the caller's share of the room's queue must hold them. All or
  // nothing: the first bad entry is named and nothing is queued. `field`
  // names the repeated field ("targets", "targets.targets"), whose entries
  // are named by index; with `single`, the one entry's fields are named as
  // they are (SetTarget's "object_id", "target"). `resolved`, when given,
  // receives the first entry's target as SetTargetResponse reports it.
  // The targets are charged to the caller's rate by the caller of this
  // (unary calls refuse at once, streams hold their reads back).
  absl::Status apply_targets(const Caller& caller, std::string_view room_id,
                             std::span<const TargetEntry> entries,
                             const codec::FieldPath& field, bool single,
                             std::optional<math::Quat>* resolved = nullptr);
  absl::Status apply_targets(
      const Caller& caller, std::string_view room_id,
      const google::protobuf::RepeatedPtrField<v1::ObjectTarget>& targets,
      const codec::FieldPath& field);
  // The room a subscription is for, after checking that its objects exist.
  absl::StatusOr<Rooms::Room> subscription_room(const codec::SubscribeOptions& options);
  const ServiceDeps& deps() const { return deps_; }
  CallGate& gate() { return gate_; }
  absl::Status check_serving() const;
  absl::Status check_id(std::string_view id, const codec::FieldPath& field) const;

 private:
  // The path of every unary call: when the server is serving, admits the
  // caller for `action`, parses `raw` into a Request, checks its room (if it
  // names one), runs body(caller, request, &response), serialises the
  // response and answers with the status.
  template <typename Request, typename Response, typename Body>
  ServerUnaryReactor* unary(CallbackServerContext* context, const char* method,
                            auth::Action action, const ByteBuffer* raw, ByteBuffer* out,
                            Body&& body);
  // Charges n targets of a unary call: RESOURCE_EXHAUSTED at once.
  absl::Status charge_targets(const Caller& caller, std::size_t n);
  void notify_idle();

  ServiceDeps deps_;
  CallGate gate_;
  Rooms rooms_;
  std::atomic<bool> shutting_down_{false};
  std::atomic<std::uint32_t> open_streams_{0};
  std::atomic<std::uint32_t> unary_running_{0};
  std::mutex idle_mu_;  // with idle_cv_: wait_idle() sleeps until a count drops
  std::condition_variable idle_cv_;
  mutable std::mutex streams_mu_;
  // Open streams, for begin_shutdown(). Guarded by streams_mu_.
  absl::flat_hash_map<const CallLifecycle*, std::weak_ptr<CallLifecycle>> streams_;
};

// absl::Status -> grpc::Status, code for code.
::grpc::Status to_grpc(const absl::Status& status);

}  // namespace rotsync::grpc_service
