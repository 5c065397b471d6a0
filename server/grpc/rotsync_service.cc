#include "server/grpc/rotsync_service.h"

#include <chrono>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "server/codec/geometry_codec.h"
#include "server/codec/ids.h"
#include "server/codec/target_codec.h"
#include "server/grpc/raw_message.h"
#include "server/grpc/room_streams.h"
#include "server/metrics/metrics.h"

namespace rotsync::grpc_service {
namespace {

// Turns a non-OK status into an early return. Keeps handlers in
// straight-line order of their checks.
#define ROTSYNC_RETURN_IF_ERROR(expr)       \
  do {                                      \
    if (absl::Status _s = (expr); !_s.ok()) \
      return _s;                            \
  } while (false)

// The room a request names, which the caller must be allowed to use.
template <typename Request>
std::optional<std::string_view> room_of(const Request& request) {
  return request.room_id();
}
std::optional<std::string_view> room_of(const v1::ListRoomsRequest&) { return std::nullopt; }

}  // namespace

::grpc::Status to_grpc(const absl::Status& status) {
  if (status.ok()) return ::grpc::Status::OK;
  const absl::string_view m = status.message();
  return ::grpc::Status(static_cast<::grpc::StatusCode>(status.code()),
                        std::string(m.data(), m.size()));
}

RotsyncService::RotsyncService(ServiceDeps deps)
    : deps_(std::move(deps)),
      gate_({deps_.config, deps_.tokens, deps_.clock, deps_.wall_clock, deps_.metrics}),
      rooms_(deps_.rooms, deps_.config, deps_.clock, deps_.wall_clock, deps_.metrics) {}

RotsyncService::~RotsyncService() = default;

absl::Status RotsyncService::check_serving() const {
  if (shutting_down_.load()) return absl::UnavailableError("the server is shutting down");
  return absl::OkStatus();
}

absl::Status RotsyncService::check_id(std::string_view id,
                                           const codec::FieldPath& field) const {
  return codec::check_id(id, field, deps_.config.max_id_bytes);
}

void RotsyncService::rpc_finished(const char* method, const ::grpc::Status& status) {
  if (deps_.metrics) deps_.metrics->rpc_finished(method, static_cast<int>(status.error_code()));
  if (!status.ok()) {
    // The message names a field and a value, never a whole request body.
    spdlog::debug("{} -> {} {}", method, static_cast<int>(status.error_code()),
                  status.error_message());
  }
}

template <typename Request, typename Response, typename Body>
ServerUnaryReactor* RotsyncService::unary(CallbackServerContext* context, const char* method,
                                          auth::Action action, const ByteBuffer* raw,
                                          ByteBuffer* out, Body&& body) {
  unary_running_.fetch_add(1);
  Request request;
  Response response;
  const auto run = [&]() -> absl::Status {
    ROTSYNC_RETURN_IF_ERROR(check_serving());
    absl::StatusOr<Caller> caller = gate_.admit(*context, action, method);
    if (!caller.ok()) return caller.status();
    ROTSYNC_RETURN_IF_ERROR(parse_raw(*raw, &request));
    if (const std::optional<std::string_view> room = room_of(request)) {
      ROTSYNC_RETURN_IF_ERROR(check_id(*room, "room_id"));
      ROTSYNC_RETURN_IF_ERROR(gate_.authorize_room(*caller, *room));
    }
    ROTSYNC_RETURN_IF_ERROR(body(*caller, request, &response));
    return serialize_raw(response, out);
  };
  const absl::Status status = run();
  const ::grpc::Status g = to_grpc(status);
  rpc_finished(method, g);
  auto* reactor = context->DefaultReactor();
  reactor->Finish(g);
  if (unary_running_.fetch_sub(1) == 1) notify_idle();
  return reactor;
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
  std::vector<std::shared_ptr<CallLifecycle>> open;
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
                                         const std::shared_ptr<CallLifecycle>& stream) {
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

void RotsyncService::close_stream(const char* kind, const CallLifecycle* stream) {
  {
    std::lock_guard lock(streams_mu_);
    streams_.erase(stream);
  }
  if (open_streams_.fetch_sub(1) == 1) notify_idle();
  if (deps_.metrics) deps_.metrics->stream_closed(kind);
}

absl::StatusOr<Rooms::Room> RotsyncService::create_room(const std::string& id, double tick_hz) {
  auto room = rooms_.create(id, tick_hz);
  if (room.ok() && deps_.rooms_changed) deps_.rooms_changed();
  return room;
}

// --- rooms ---

ServerUnaryReactor* RotsyncService::CreateRoom(CallbackServerContext* context,
                                               const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::CreateRoomRequest, v1::CreateRoomResponse>(
      context, "CreateRoom", auth::Action::kCreateRoom, raw, out,
      [&](const Caller& caller, const v1::CreateRoomRequest& request,
          v1::CreateRoomResponse* response) -> absl::Status {
        auto hz = codec::parse_tick_hz(request.tick_hz(), deps_.config.tick_hz);
        if (!hz.ok()) return hz.status();
        auto claim = gate_.claim_room(caller);
        if (!claim.ok()) return claim.status();
        auto room = rooms_.create(request.room_id(), *hz, std::move(*claim));
        if (!room.ok()) return room.status();
        if (deps_.rooms_changed) deps_.rooms_changed();
        {
          std::lock_guard lock(room->hub->mu);
          codec::to_proto(room->hub->room, room->hub->create_unix_nanos, response->mutable_room());
        }
        spdlog::info("room '{}' created ({} Hz)", request.room_id(), *hz);
        return absl::OkStatus();
      });
}

ServerUnaryReactor* RotsyncService::GetRoom(CallbackServerContext* context, const ByteBuffer* raw,
                                            ByteBuffer* out) {
  return unary<v1::GetRoomRequest, v1::GetRoomResponse>(
      context, "GetRoom", auth::Action::kGetRoom, raw, out,
      [&](const Caller&, const v1::GetRoomRequest& request,
          v1::GetRoomResponse* response) -> absl::Status {
        auto room = rooms_.get(request.room_id());
        if (!room.ok()) return room.status();
        std::lock_guard lock(room->hub->mu);
        codec::to_proto(room->hub->room, room->hub->create_unix_nanos, response->mutable_room());
        return absl::OkStatus();
      });
}

ServerUnaryReactor* RotsyncService::ListRooms(CallbackServerContext* context,
                                              const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::ListRoomsRequest, v1::ListRoomsResponse>(
      context, "ListRooms", auth::Action::kListRooms, raw, out,
      [&](const Caller&, const v1::ListRoomsRequest& request,
          v1::ListRoomsResponse* response) -> absl::Status {
        auto size = codec::parse_page_size(request.page_size());
        if (!size.ok()) return size.status();
        auto after = codec::parse_page_token(request.page_token());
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

ServerUnaryReactor* RotsyncService::DeleteRoom(CallbackServerContext* context,
                                               const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::DeleteRoomRequest, v1::DeleteRoomResponse>(
      context, "DeleteRoom", auth::Action::kDeleteRoom, raw, out,
      [&](const Caller&, const v1::DeleteRoomRequest& request,
          v1::DeleteRoomResponse*) -> absl::Status {
        ROTSYNC_RETURN_IF_ERROR(rooms_.remove(request.room_id()));
        spdlog::info("room '{}' deleted", request.room_id());
        return absl::OkStatus();
      });
}

// --- objects ---

ServerUnaryReactor* RotsyncService::CreateObject(CallbackServerContext* context,
                                                 const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::CreateObjectRequest, v1::CreateObjectResponse>(
      context, "CreateObject", auth::Action::kCreateObject, raw, out,
      [&](const Caller&, const v1::CreateObjectRequest& request,
          v1::CreateObjectResponse* response) -> absl::Status {
        auto spec = codec::parse_object_spec(request, deps_.config.max_id_bytes);
        if (!spec.ok()) return spec.status();
        auto room = rooms_.get(request.room_id());
        if (!room.ok()) return room.status();
        std::lock_guard lock(room->hub->mu);
        core::Room& r = room->hub->room;
        if (absl::Status s = r.create_object(*spec); !s.ok()) {
          if (absl::IsResourceExhausted(s)) {
            return absl::ResourceExhaustedError(std::string(s.message()) +
                                                " (--max-objects-per-room)");
          }
          return s;
        }
        auto info = r.get_object(spec->id);
        if (!info.ok()) return info.status();
        codec::to_proto(*info, response->mutable_object());
        return absl::OkStatus();
      });
}

ServerUnaryReactor* RotsyncService::GetObject(CallbackServerContext* context,
                                              const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::GetObjectRequest, v1::GetObjectResponse>(
      context, "GetObject", auth::Action::kGetObject, raw, out,
      [&](const Caller&, const v1::GetObjectRequest& request,
          v1::GetObjectResponse* response) -> absl::Status {
        ROTSYNC_RETURN_IF_ERROR(check_id(request.object_id(), "object_id"));
        auto room = rooms_.get(request.room_id());
        if (!room.ok()) return room.status();
        std::lock_guard lock(room->hub->mu);
        auto info = room->hub->room.get_object(request.object_id());
        if (!info.ok()) return info.status();
        codec::to_proto(*info, response->mutable_object());
        return absl::OkStatus();
      });
}

ServerUnaryReactor* RotsyncService::ListObjects(CallbackServerContext* context,
                                                const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::ListObjectsRequest, v1::ListObjectsResponse>(
      context, "ListObjects", auth::Action::kListObjects, raw, out,
      [&](const Caller&, const v1::ListObjectsRequest& request,
          v1::ListObjectsResponse* response) -> absl::Status {
        auto size = codec::parse_page_size(request.page_size());
        if (!size.ok()) return size.status();
        auto after = codec::parse_page_token(request.page_token());
        if (!after.ok()) return after.status();
        auto room = rooms_.get(request.room_id());
        if (!room.ok()) return room.status();
        std::vector<core::ObjectInfo> objects;
        {
          std::lock_guard lock(room->hub->mu);
          objects = room->hub->room.list_objects(*after, *size + 1);
        }
        const bool more = objects.size() > *size;
        if (more) objects.pop_back();
        for (const auto& o : objects) codec::to_proto(o, response->add_objects());
        if (more) response->set_next_page_token(codec::make_page_token(objects.back().id));
        return absl::OkStatus();
      });
}

ServerUnaryReactor* RotsyncService::DeleteObject(CallbackServerContext* context,
                                                 const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::DeleteObjectRequest, v1::DeleteObjectResponse>(
      context, "DeleteObject", auth::Action::kDeleteObject, raw, out,
      [&](const Caller&, const v1::DeleteObjectRequest& request,
          v1::DeleteObjectResponse*) -> absl::Status {
        ROTSYNC_RETURN_IF_ERROR(check_id(request.object_id(), "object_id"));
        auto room = rooms_.get(request.room_id());
        if (!room.ok()) return room.status();
        std::lock_guard lock(room->hub->mu);
        return room->hub->room.delete_object(request.object_id());
      });
}

ServerUnaryReactor* RotsyncService::SetObjectSpeed(CallbackServerContext* context,
                                                   const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::SetObjectSpeedRequest, v1::SetObjectSpeedResponse>(
      context, "SetObjectSpeed", auth::Action::kSetObjectSpeed, raw, out,
      [&](const Caller&, const v1::SetObjectSpeedRequest& request,
          v1::SetObjectSpeedResponse*) -> absl::Status {
        ROTSYNC_RETURN_IF_ERROR(check_id(request.object_id(), "object_id"));
        auto speed = codec::parse_speed(request.max_speed_rad_per_s(), "max_speed_rad_per_s");
        if (!speed.ok()) return speed.status();
        auto room = rooms_.get(request.room_id());
        if (!room.ok()) return room.status();
        std::lock_guard lock(room->hub->mu);
        return room->hub->room.enqueue({request.object_id(), core::SetSpeed{*speed}});
      });
}

// --- targets ---

ServerUnaryReactor* RotsyncService::SetTarget(CallbackServerContext* context,
                                              const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::SetTargetRequest, v1::SetTargetResponse>(
      context, "SetTarget", auth::Action::kSetTargets, raw, out,
      [&](const Caller& caller, const v1::SetTargetRequest& request,
          v1::SetTargetResponse* response) -> absl::Status {
        ROTSYNC_RETURN_IF_ERROR(charge_targets(caller, 1));
        const TargetEntry entry{&request.object_id(),
                                request.has_target() ? &request.target() : nullptr};
        std::optional<math::Quat> resolved;
        ROTSYNC_RETURN_IF_ERROR(apply_targets(caller, request.room_id(), std::span(&entry, 1),
                                              codec::FieldPath(), true, &resolved));
        if (resolved) codec::to_proto(*resolved, response->mutable_resolved());
        return absl::OkStatus();
      });
}

ServerUnaryReactor* RotsyncService::BatchSetTargets(CallbackServerContext* context,
                                                    const ByteBuffer* raw, ByteBuffer* out) {
  return unary<v1::BatchSetTargetsRequest, v1::BatchSetTargetsResponse>(
      context, "BatchSetTargets", auth::Action::kSetTargets, raw, out,
      [&](const Caller& caller, const v1::BatchSetTargetsRequest& request,
          v1::BatchSetTargetsResponse* response) -> absl::Status {
        ROTSYNC_RETURN_IF_ERROR(
            charge_targets(caller, static_cast<std::size_t>(request.targets_size())));
        ROTSYNC_RETURN_IF_ERROR(
            apply_targets(caller, request.room_id(), request.targets(), "targets"));
        response->set_accepted_count(static_cast<std::uint32_t>(request.targets_size()));
        return absl::OkStatus();
      });
}

absl::Status RotsyncService::charge_targets(const Caller& caller, std::size_t n) {
  const limits::Client::TargetGrant grant = gate_.take_targets(caller, n);
  if (grant.granted) return absl::OkStatus();
  return gate_.targets_refused(caller, n, grant);
}

absl::Status RotsyncService::apply_targets(
    const Caller& caller, std::string_view room_id,
    const google::protobuf::RepeatedPtrField<v1::ObjectTarget>& targets,
    const codec::FieldPath& field) {
  std::vector<TargetEntry> entries;
  entries.reserve(static_cast<std::size_t>(targets.size()));
  for (const v1::ObjectTarget& t : targets) {
    entries.push_back({&t.object_id(), t.has_target() ? &t.target() : nullptr});
  }
  return apply_targets(caller, room_id, entries, field, false);
}

absl::Status RotsyncService::apply_targets(const Caller& caller, std::string_view room_id,
                                           std::span<const TargetEntry> entries,
                                           const codec::FieldPath& field, bool single,
                                           std::optional<math::Quat>* resolved) {
  ROTSYNC_RETURN_IF_ERROR(gate_.check_unexpired(caller));
  const std::size_t n = entries.size();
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
    const codec::FieldPath entry = single ? field : field.index(i);
    ROTSYNC_RETURN_IF_ERROR(codec::check_id(*entries[i].object_id, entry.child("object_id"),
                                            deps_.config.max_id_bytes));
    if (entries[i].target == nullptr) {
      return codec::invalid_argument(entry.child("target"), "is required");
    }
    auto p = codec::parse_target(*entries[i].target, entry.child("target"));
    if (!p.ok()) return p.status();
    parsed.push_back(std::move(*p));
  }
  auto room = rooms_.get(room_id);
  if (!room.ok()) return room.status();
  std::vector<core::Command> commands;
  commands.reserve(n);
  const std::uint64_t source = caller.client->id();
  {
    std::lock_guard lock(room->hub->mu);
    core::Room& r = room->hub->room;
    for (std::size_t i = 0; i < n; ++i) {
      const std::string& id = *entries[i].object_id;
      const codec::FieldPath entry = single ? field : field.index(i);
      // The object must exist and be the caller's to steer; a look-at
      // point needs its position.
      auto labels = r.labels(id);
      if (!labels.ok()) return codec::with_field(labels.status(), entry.child("object_id"));
      if (absl::Status s = gate_.authorize_target(caller, room_id, id, labels->owner); !s.ok()) {
        return codec::with_field(s, entry.child("object_id"));
      }
      auto kind = codec::resolve_target(parsed[i], labels->position, id, entry.child("target"));
      if (!kind.ok()) return kind.status();
      commands.push_back({id, std::move(*kind)});
    }
    // The room's queue, and the caller's share of it (so that no client
    // fills it for the others).
    const core::RoomLimits& limits = r.limits();
    if (r.pending_count() + n > limits.max_pending_commands) {
      const absl::Status s = absl::ResourceExhaustedError(
          "room '" + std::string(room_id) + "' has " + std::to_string(r.pending_count()) +
          " commands waiting for its next tick; " + std::to_string(n) +
          " more would pass its limit of " + std::to_string(limits.max_pending_commands) +
          " (--max-pending-commands)");
      gate_.note_limited(caller, "pending", s);
      return s;
    }
    if (r.pending_from(source) + n > limits.max_pending_per_source) {
      const absl::Status s = absl::ResourceExhaustedError(
          caller.principal->describe() + " has " + std::to_string(r.pending_from(source)) +
          " commands waiting for the next tick of room '" + std::string(room_id) + "'; " +
          std::to_string(n) + " more would pass its share of " +
          std::to_string(limits.max_pending_per_source) +
          " (--max-pending-commands-per-principal)");
      gate_.note_limited(caller, "pending", s);
      return s;
    }
    ROTSYNC_RETURN_IF_ERROR(r.enqueue_all(std::move(commands), source));
  }
  if (resolved && n > 0) *resolved = parsed[0].resolved;
  if (deps_.metrics) deps_.metrics->targets_accepted(n);
  return absl::OkStatus();
}

absl::StatusOr<Rooms::Room> RotsyncService::subscription_room(
    const codec::SubscribeOptions& options) {
  auto room = rooms_.get(options.room_id);
  if (!room.ok()) return room.status();
  std::lock_guard lock(room->hub->mu);
  for (const std::string& id : options.object_ids) {
    if (!room->hub->room.has_object(id)) {
      return absl::NotFoundError("object_ids: object '" + id + "' not found in room '" +
                                 options.room_id + "'");
    }
  }
  const core::Tick last = room->hub->room.last_tick();
  if (options.resume_from_tick > last) {
    return absl::InvalidArgumentError(
        "resume_from_tick: " + std::to_string(options.resume_from_tick) + " is after room '" +
        options.room_id + "''s last tick, " + std::to_string(last));
  }
  return room;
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
absl::StatusOr<std::shared_ptr<runtime::RoomHub>> Service::create_room(const std::string& id,
                                                                       double tick_hz) {
  auto room = impl_->create_room(id, tick_hz);
  if (!room.ok()) return room.status();
  return room->hub;
}

}  // namespace rotsync::grpc_service
