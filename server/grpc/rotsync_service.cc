#include "server/grpc/rotsync_service.h"

#include <chrono>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "server/codec/geometry_codec.h"
#include "server/codec/ids.h"
#include "server/codec/target_codec.h"
#include "server/grpc/room_streams.h"
#include "server/metrics/metrics.h"

namespace rotsync::grpc_service {
namespace {

std::int64_t unix_nanos_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Runs `body` (which returns absl::Status) and turns a non-OK status into an
// early return. Keeps handlers in straight-line order of their checks.
#define ROTSYNC_RETURN_IF_ERROR(expr)       \
  do {                                      \
    if (absl::Status _s = (expr); !_s.ok()) \
      return _s;                            \
  } while (false)

core::RoomLimits room_limits(const config::ServerConfig& c) {
  core::RoomLimits limits;
  limits.max_objects = c.max_objects_per_room;
  return limits;
}

}  // namespace

::grpc::Status to_grpc(const absl::Status& status) {
  if (status.ok()) return ::grpc::Status::OK;
  const absl::string_view m = status.message();
  return ::grpc::Status(static_cast<::grpc::StatusCode>(status.code()),
                        std::string(m.data(), m.size()));
}

RotsyncService::RotsyncService(ServiceDeps deps) : deps_(std::move(deps)) {}

RotsyncService::~RotsyncService() = default;

absl::Status RotsyncService::check_serving() const {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  return absl::OkStatus();
}

void RotsyncService::rpc_finished(const char* method, const ::grpc::Status& status) {
  if (deps_.metrics) deps_.metrics->rpc_finished(method, static_cast<int>(status.error_code()));
  if (!status.ok()) {
    // The message names a field and a value, never a whole request body.
    spdlog::debug("{} -> {} {}", method, static_cast<int>(status.error_code()),
                  status.error_message());
  }
}

::grpc::ServerUnaryReactor* RotsyncService::finish(::grpc::CallbackServerContext* context,
                                                   const char* method,
                                                   const absl::Status& status) {
  const ::grpc::Status g = to_grpc(status);
  rpc_finished(method, g);
  auto* reactor = context->DefaultReactor();
  reactor->Finish(g);
  return reactor;
}

template <typename Body>
::grpc::ServerUnaryReactor* RotsyncService::unary(::grpc::CallbackServerContext* context,
                                                  const char* method, Body&& body) {
  unary_running_.fetch_add(1);
  absl::Status status = check_serving();
  if (status.ok()) status = body();
  ::grpc::ServerUnaryReactor* reactor = finish(context, method, status);
  if (unary_running_.fetch_sub(1) == 1) notify_idle();
  return reactor;
}

absl::Status RotsyncService::check_room_id(const std::string& id) const {
  return codec::check_id(id, "room_id", deps_.config.max_id_bytes);
}

absl::Status RotsyncService::check_object_id(const std::string& id) const {
  return codec::check_id(id, "object_id", deps_.config.max_id_bytes);
}

void RotsyncService::notify_idle() {
  // Under idle_mu_, so a waiter between its check and its sleep is woken.
  std::lock_guard lock(idle_mu_);
  idle_cv_.notify_all();
}

bool RotsyncService::wait_idle(std::chrono::system_clock::time_point deadline) {
  std::unique_lock lock(idle_mu_);
  return idle_cv_.wait_until(lock, deadline, [&] {
    return open_streams_.load() == 0 && unary_running_.load() == 0;
  });
}

void RotsyncService::begin_shutdown() {
  if (shutting_down_.exchange(true)) return;
  std::vector<std::shared_ptr<FrameStream>> open;
  {
    std::lock_guard lock(streams_mu_);
    for (const auto& [key, weak] : streams_) {
      if (auto s = weak.lock()) open.push_back(std::move(s));
    }
  }
  // Outside streams_mu_: finishing may run OnDone inline (close_stream).
  const ::grpc::Status unavailable(::grpc::StatusCode::UNAVAILABLE,
                                   "the server is shutting down");
  for (const auto& s : open) s->request_finish(unavailable);
}

absl::Status RotsyncService::open_stream(const char* kind,
                                         const std::shared_ptr<FrameStream>& stream) {
  ROTSYNC_RETURN_IF_ERROR(check_serving());
  const std::uint32_t limit = deps_.config.max_streams;
  std::uint32_t n = open_streams_.load();
  do {
    if (n >= limit) {
      return absl::ResourceExhaustedError("the server has " + std::to_string(n) +
                                          " open streams, its configured maximum "
                                          "(--max-streams)");
    }
  } while (!open_streams_.compare_exchange_weak(n, n + 1));
  {
    std::lock_guard lock(streams_mu_);
    streams_.emplace(stream.get(), stream);
  }
  if (deps_.metrics) deps_.metrics->stream_opened(kind);
  // A shutdown that began while this stream registered may have missed it.
  if (shutting_down_.load()) {
    stream->request_finish(::grpc::Status(::grpc::StatusCode::UNAVAILABLE,
                                          "the server is shutting down"));
  }
  return absl::OkStatus();
}

void RotsyncService::close_stream(const char* kind, const FrameStream* stream) {
  {
    std::lock_guard lock(streams_mu_);
    streams_.erase(stream);
  }
  if (open_streams_.fetch_sub(1) == 1) notify_idle();
  if (deps_.metrics) deps_.metrics->stream_closed(kind);
}

// --- rooms ---

::grpc::ServerUnaryReactor* RotsyncService::CreateRoom(::grpc::CallbackServerContext* context,
                                                       const v1::CreateRoomRequest* request,
                                                       v1::CreateRoomResponse* response) {
  return unary(context, "CreateRoom", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hz = codec::parse_tick_hz(request->tick_hz(), deps_.config.tick_hz);
    if (!hz.ok()) return hz.status();
    const std::int64_t created = unix_nanos_now();
    auto hub = deps_.rooms.create(request->room_id(), *hz, deps_.clock.now(),
                                  room_limits(deps_.config), created,
                                  std::make_unique<RoomStreams>(
                                      request->room_id(), deps_.wall_clock,
                                      RoomStreams::idle_frame_ticks(
                                          deps_.config.idle_frame_interval_ms, *hz)));
    if (!hub.ok()) return hub.status();
    {
      std::lock_guard lock((*hub)->mu);
      codec::to_proto((*hub)->room, created, response->mutable_room());
    }
    if (deps_.rooms_changed) deps_.rooms_changed();
    spdlog::info("room '{}' created ({} Hz)", request->room_id(), *hz);
    return absl::OkStatus();
  });
}

::grpc::ServerUnaryReactor* RotsyncService::GetRoom(::grpc::CallbackServerContext* context,
                                                    const v1::GetRoomRequest* request,
                                                    v1::GetRoomResponse* response) {
  return unary(context, "GetRoom", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::lock_guard lock((*hub)->mu);
    codec::to_proto((*hub)->room, (*hub)->create_unix_nanos, response->mutable_room());
    return absl::OkStatus();
  });
}

::grpc::ServerUnaryReactor* RotsyncService::ListRooms(::grpc::CallbackServerContext* context,
                                                      const v1::ListRoomsRequest* request,
                                                      v1::ListRoomsResponse* response) {
  return unary(context, "ListRooms", [&]() -> absl::Status {
    auto size = codec::parse_page_size(request->page_size());
    if (!size.ok()) return size.status();
    auto after = codec::parse_page_token(request->page_token());
    if (!after.ok()) return after.status();
    // One more than the page, to know whether another page follows.
    auto hubs = deps_.rooms.list(*after, *size + 1);
    const bool more = hubs.size() > *size;
    if (more) hubs.pop_back();
    for (const auto& hub : hubs) {
      std::lock_guard lock(hub->mu);
      codec::to_proto(hub->room, hub->create_unix_nanos, response->add_rooms());
    }
    if (more) response->set_next_page_token(codec::make_page_token(hubs.back()->room.id()));
    return absl::OkStatus();
  });
}

::grpc::ServerUnaryReactor* RotsyncService::DeleteRoom(::grpc::CallbackServerContext* context,
                                                       const v1::DeleteRoomRequest* request,
                                                       v1::DeleteRoomResponse* /*response*/) {
  return unary(context, "DeleteRoom", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.remove(request->room_id());
    if (!hub.ok()) return hub.status();
    spdlog::info("room '{}' deleted", request->room_id());
    return absl::OkStatus();
  });
}

// --- objects ---


::grpc::ServerUnaryReactor* RotsyncService::CreateObject(::grpc::CallbackServerContext* context,
                                                         const v1::CreateObjectRequest* request,
                                                         v1::CreateObjectResponse* response) {
  return unary(context, "CreateObject", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto spec = codec::parse_object_spec(*request, deps_.config.max_id_bytes);
    if (!spec.ok()) return spec.status();
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::lock_guard lock((*hub)->mu);
    if (absl::Status s = (*hub)->room.create_object(*spec); !s.ok()) {
      if (absl::IsResourceExhausted(s)) {
        return absl::ResourceExhaustedError(std::string(s.message()) +
                                            " (--max-objects-per-room)");
      }
      return s;
    }
    auto info = (*hub)->room.get_object(spec->id);
    if (!info.ok()) return info.status();
    codec::to_proto(*info, response->mutable_object());
    return absl::OkStatus();
  });
}

::grpc::ServerUnaryReactor* RotsyncService::GetObject(::grpc::CallbackServerContext* context,
                                                      const v1::GetObjectRequest* request,
                                                      v1::GetObjectResponse* response) {
  return unary(context, "GetObject", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_object_id(request->object_id()));
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::lock_guard lock((*hub)->mu);
    auto info = (*hub)->room.get_object(request->object_id());
    if (!info.ok()) return info.status();
    codec::to_proto(*info, response->mutable_object());
    return absl::OkStatus();
  });
}

::grpc::ServerUnaryReactor* RotsyncService::ListObjects(::grpc::CallbackServerContext* context,
                                                        const v1::ListObjectsRequest* request,
                                                        v1::ListObjectsResponse* response) {
  return unary(context, "ListObjects", [&]() -> absl::Status {
    auto size = codec::parse_page_size(request->page_size());
    if (!size.ok()) return size.status();
    auto after = codec::parse_page_token(request->page_token());
    if (!after.ok()) return after.status();
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::vector<core::ObjectInfo> objects;
    {
      std::lock_guard lock((*hub)->mu);
      objects = (*hub)->room.list_objects(*after, *size + 1);
    }
    const bool more = objects.size() > *size;
    if (more) objects.pop_back();
    for (const auto& o : objects) codec::to_proto(o, response->add_objects());
    if (more) response->set_next_page_token(codec::make_page_token(objects.back().id));
    return absl::OkStatus();
  });
}

::grpc::ServerUnaryReactor* RotsyncService::DeleteObject(::grpc::CallbackServerContext* context,
                                                         const v1::DeleteObjectRequest* request,
                                                         v1::DeleteObjectResponse* /*response*/) {
  return unary(context, "DeleteObject", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_object_id(request->object_id()));
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::lock_guard lock((*hub)->mu);
    return (*hub)->room.delete_object(request->object_id());
  });
}

::grpc::ServerUnaryReactor* RotsyncService::SetObjectSpeed(
    ::grpc::CallbackServerContext* context, const v1::SetObjectSpeedRequest* request,
    v1::SetObjectSpeedResponse* /*response*/) {
  return unary(context, "SetObjectSpeed", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_object_id(request->object_id()));
    auto speed = codec::parse_speed(request->max_speed_rad_per_s(), "max_speed_rad_per_s");
    if (!speed.ok()) return speed.status();
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::lock_guard lock((*hub)->mu);
    return (*hub)->room.enqueue({request->object_id(), core::SetSpeed{*speed}});
  });
}

// --- targets ---

::grpc::ServerUnaryReactor* RotsyncService::SetTarget(::grpc::CallbackServerContext* context,
                                                      const v1::SetTargetRequest* request,
                                                      v1::SetTargetResponse* response) {
  return unary(context, "SetTarget", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_object_id(request->object_id()));
    if (!request->has_target()) return codec::invalid_argument("target", "is required");
    auto parsed = codec::parse_target(request->target(), "target");
    if (!parsed.ok()) return parsed.status();
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    auto hub = deps_.rooms.get(request->room_id());
    if (!hub.ok()) return hub.status();
    std::lock_guard lock((*hub)->mu);
    core::Room& room = (*hub)->room;
    std::optional<math::Vec3> position;
    if (parsed->needs_position()) {
      auto p = room.position(request->object_id());
      if (!p.ok()) return p.status();
      position = *p;
    }
    auto kind = codec::resolve_target(*parsed, position, request->object_id(), "target");
    if (!kind.ok()) return kind.status();
    ROTSYNC_RETURN_IF_ERROR(room.enqueue({request->object_id(), std::move(*kind)}));
    if (parsed->resolved) codec::to_proto(*parsed->resolved, response->mutable_resolved());
    if (deps_.metrics) deps_.metrics->targets_accepted(1);
    return absl::OkStatus();
  });
}

absl::Status RotsyncService::apply_targets(
    const std::string& room_id,
    const google::protobuf::RepeatedPtrField<v1::ObjectTarget>& targets,
    const codec::FieldPath& field, std::size_t* accepted) {
  *accepted = 0;
  const std::size_t n = static_cast<std::size_t>(targets.size());
  if (n > deps_.config.max_batch_targets) {
    // A configured limit: RESOURCE_EXHAUSTED (rotsync.proto, Errors).
    return codec::field_error(
        absl::StatusCode::kResourceExhausted, field,
        "has " + std::to_string(n) + " entries; the maximum is " +
            std::to_string(deps_.config.max_batch_targets) + " (--max-batch-targets)");
  }
  // Every check that needs no room first, outside its lock.
  std::vector<codec::ParsedTarget> parsed;
  parsed.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const v1::ObjectTarget& t = targets[static_cast<int>(i)];
    const codec::FieldPath entry = field.index(i);
    ROTSYNC_RETURN_IF_ERROR(
        codec::check_id(t.object_id(), entry.child("object_id"), deps_.config.max_id_bytes));
    if (!t.has_target()) return codec::invalid_argument(entry.child("target"), "is required");
    auto p = codec::parse_target(t.target(), entry.child("target"));
    if (!p.ok()) return p.status();
    parsed.push_back(std::move(*p));
  }
  auto hub = deps_.rooms.get(room_id);
  if (!hub.ok()) return hub.status();
  std::vector<core::Command> commands;
  commands.reserve(n);
  std::lock_guard lock((*hub)->mu);
  core::Room& room = (*hub)->room;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& id = targets[static_cast<int>(i)].object_id();
    const codec::FieldPath entry = field.index(i);
    auto position = room.position(id);  // also: does the object exist?
    if (!position.ok()) return codec::with_field(position.status(), entry.child("object_id"));
    auto kind = codec::resolve_target(parsed[i], *position, id, entry.child("target"));
    if (!kind.ok()) return kind.status();
    commands.push_back({id, std::move(*kind)});
  }
  ROTSYNC_RETURN_IF_ERROR(room.enqueue_all(std::move(commands)));
  *accepted = n;
  if (deps_.metrics) deps_.metrics->targets_accepted(n);
  return absl::OkStatus();
}

::grpc::ServerUnaryReactor* RotsyncService::BatchSetTargets(
    ::grpc::CallbackServerContext* context, const v1::BatchSetTargetsRequest* request,
    v1::BatchSetTargetsResponse* response) {
  return unary(context, "BatchSetTargets", [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_room_id(request->room_id()));
    std::size_t accepted = 0;
    ROTSYNC_RETURN_IF_ERROR(
        apply_targets(request->room_id(), request->targets(), "targets", &accepted));
    response->set_accepted_count(static_cast<std::uint32_t>(accepted));
    return absl::OkStatus();
  });
}

absl::StatusOr<std::shared_ptr<runtime::RoomHub>> RotsyncService::subscribe_target(
    const codec::SubscribeOptions& options) {
  auto hub = deps_.rooms.get(options.room_id);
  if (!hub.ok()) return hub.status();
  std::lock_guard lock((*hub)->mu);
  for (std::size_t i = 0; i < options.object_ids.size(); ++i) {
    if (!(*hub)->room.has_object(options.object_ids[i])) {
      return absl::NotFoundError("object_ids: object '" + options.object_ids[i] +
                                 "' not found in room '" + options.room_id + "'");
    }
  }
  return hub;
}

#undef ROTSYNC_RETURN_IF_ERROR

Service::Service(ServiceDeps deps) : impl_(std::make_unique<RotsyncService>(std::move(deps))) {}
Service::~Service() = default;
::grpc::Service* Service::grpc_service() { return impl_.get(); }
void Service::begin_shutdown() { impl_->begin_shutdown(); }
bool Service::wait_idle(std::chrono::system_clock::time_point deadline) {
  return impl_->wait_idle(deadline);
}
std::uint32_t Service::open_streams() const { return impl_->open_streams(); }

}  // namespace rotsync::grpc_service
