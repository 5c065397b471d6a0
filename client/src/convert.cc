#include "convert.h"

#include <cstddef>
#include <utility>
#include <variant>

namespace rotsync::client::internal {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

v1::AngleUnit unit_to_proto(math::AngleUnit unit) noexcept {
  return unit == math::AngleUnit::kDegrees ? v1::ANGLE_UNIT_DEGREES
                                           : v1::ANGLE_UNIT_RADIANS;
}

v1::ForwardAxis forward_to_proto(math::Forward forward) noexcept {
  return forward == math::Forward::kMinusZ ? v1::FORWARD_AXIS_MINUS_Z
                                           : v1::FORWARD_AXIS_PLUS_Z;
}

void euler_to_proto(const Rotation::Euler& e, v1::EulerAngles* out) {
  out->set_sequence(e.sequence);
  out->set_first(e.angles.x);
  out->set_second(e.angles.y);
  out->set_third(e.angles.z);
  out->set_unit(unit_to_proto(e.unit));
}

void axis_angle_to_proto(const Rotation::AxisAngle& a, v1::AxisAngle* out) {
  to_proto(a.axis, out->mutable_axis());
  out->set_angle(a.angle);
  out->set_unit(unit_to_proto(a.unit));
}

// The three rotation forms go to the same three fields of Target and of
// RelativeRotation, which are different message types.
template <typename Message>
void rotation_to_proto(const Rotation& r, Message* out) {
  std::visit(Overloaded{
                 [&](const math::Quat& q) { to_proto(q, out->mutable_quaternion()); },
                 [&](const Rotation::Euler& e) { euler_to_proto(e, out->mutable_euler()); },
                 [&](const Rotation::AxisAngle& a) {
                   axis_angle_to_proto(a, out->mutable_axis_angle());
                 },
             },
             r.form());
}

FrameKind kind_from_proto(v1::FrameKind kind) noexcept {
  switch (kind) {
    case v1::FRAME_KIND_SNAPSHOT:
      return FrameKind::kSnapshot;
    case v1::FRAME_KIND_DELTA:
      return FrameKind::kDelta;
    case v1::FRAME_KIND_COALESCED:
      return FrameKind::kCoalesced;
    default:
      return FrameKind::kUnspecified;
  }
}

}  // namespace

absl::StatusCode to_absl_code(grpc::StatusCode code) noexcept {
  switch (code) {
    case grpc::StatusCode::OK:
      return absl::StatusCode::kOk;
    case grpc::StatusCode::CANCELLED:
      return absl::StatusCode::kCancelled;
    case grpc::StatusCode::UNKNOWN:
      return absl::StatusCode::kUnknown;
    case grpc::StatusCode::INVALID_ARGUMENT:
      return absl::StatusCode::kInvalidArgument;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return absl::StatusCode::kDeadlineExceeded;
    case grpc::StatusCode::NOT_FOUND:
      return absl::StatusCode::kNotFound;
    case grpc::StatusCode::ALREADY_EXISTS:
      return absl::StatusCode::kAlreadyExists;
    case grpc::StatusCode::PERMISSION_DENIED:
      return absl::StatusCode::kPermissionDenied;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return absl::StatusCode::kResourceExhausted;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return absl::StatusCode::kFailedPrecondition;
    case grpc::StatusCode::ABORTED:
      return absl::StatusCode::kAborted;
    case grpc::StatusCode::OUT_OF_RANGE:
      return absl::StatusCode::kOutOfRange;
    case grpc::StatusCode::UNIMPLEMENTED:
      return absl::StatusCode::kUnimplemented;
    case grpc::StatusCode::INTERNAL:
      return absl::StatusCode::kInternal;
    case grpc::StatusCode::UNAVAILABLE:
      return absl::StatusCode::kUnavailable;
    case grpc::StatusCode::DATA_LOSS:
      return absl::StatusCode::kDataLoss;
    case grpc::StatusCode::UNAUTHENTICATED:
      return absl::StatusCode::kUnauthenticated;
    default:
      // DO_NOT_USE and codes a future gRPC may add.
      return absl::StatusCode::kUnknown;
  }
}

absl::Status to_absl(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(to_absl_code(status.error_code()),
                      status.error_message());
}

void to_proto(const math::Quat& q, v1::Quaternion* out) {
  out->set_x(static_cast<float>(q.x));
  out->set_y(static_cast<float>(q.y));
  out->set_z(static_cast<float>(q.z));
  out->set_w(static_cast<float>(q.w));
}

void to_proto(const math::Vec3& v, v1::Vector3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

void to_proto(const Target& target, v1::Target* out) {
  std::visit(
      Overloaded{
          [&](const Rotation& r) { rotation_to_proto(r, out); },
          [&](const Target::Relative& r) {
            v1::RelativeRotation* rel = out->mutable_relative();
            rotation_to_proto(r.rotation, rel);
            rel->set_frame(r.frame == RelativeFrame::kLocal
                               ? v1::RELATIVE_FRAME_LOCAL
                               : v1::RELATIVE_FRAME_WORLD);
          },
          [&](const Target::LookAtDirection& l) {
            v1::LookAtDirection* m = out->mutable_look_at_direction();
            to_proto(l.direction, m->mutable_direction());
            to_proto(l.up, m->mutable_up());
            m->set_forward(forward_to_proto(l.forward));
          },
          [&](const Target::LookAtPoint& l) {
            v1::LookAtPoint* m = out->mutable_look_at_point();
            to_proto(l.point, m->mutable_point());
            to_proto(l.up, m->mutable_up());
            m->set_forward(forward_to_proto(l.forward));
          },
      },
      target.form());
  out->set_snap(target.snapped());
}

void to_proto(const TargetList& targets,
              google::protobuf::RepeatedPtrField<v1::ObjectTarget>* out) {
  out->Reserve(static_cast<int>(targets.size()));
  for (const auto& [id, target] : targets) {
    v1::ObjectTarget* t = out->Add();
    t->set_object_id(id);
    to_proto(target, t->mutable_target());
  }
}

math::Quat from_proto(const v1::Quaternion& q) noexcept {
  return math::quat_xyzw(q.x(), q.y(), q.z(), q.w());
}

math::Vec3 from_proto(const v1::Vector3& v) noexcept {
  return math::Vec3(v.x(), v.y(), v.z());
}

void to_proto(std::chrono::system_clock::time_point t, google::protobuf::Timestamp* out) {
  const std::int64_t ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  std::int64_t seconds = ns / 1'000'000'000;
  std::int64_t nanos = ns % 1'000'000'000;
  if (nanos < 0) {  // floor division
    nanos += 1'000'000'000;
    --seconds;
  }
  out->set_seconds(seconds);
  out->set_nanos(static_cast<std::int32_t>(nanos));
}

std::chrono::system_clock::time_point from_proto(
    const google::protobuf::Timestamp& t) noexcept {
  const auto since_epoch = std::chrono::seconds(t.seconds()) +
                           std::chrono::nanoseconds(t.nanos());
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          since_epoch));
}

Room from_proto(const v1::Room& room) {
  Room r;
  r.room_id = room.room_id();
  r.tick_hz = room.tick_hz();
  r.object_count = room.object_count();
  r.moving_count = room.moving_count();
  r.last_tick = room.last_tick();
  r.missed_ticks = room.missed_ticks();
  r.create_time = from_proto(room.create_time());
  return r;
}

Object from_proto(const v1::Object& object) {
  Object o;
  o.object_id = object.object_id();
  o.orientation = from_proto(object.orientation());
  o.target = from_proto(object.target());
  o.at_target = object.at_target();
  o.max_speed_rad_per_s = object.max_speed_rad_per_s();
  o.owner = object.owner();
  if (object.has_position()) o.position = from_proto(object.position());
  o.last_changed_tick = object.last_changed_tick();
  return o;
}

Frame from_proto(const v1::Frame& frame) {
  Frame f;
  f.room_id = frame.room_id();
  f.tick = frame.tick();
  f.server_time = from_proto(frame.server_time());
  f.kind = kind_from_proto(frame.kind());
  f.objects.reserve(static_cast<std::size_t>(frame.objects_size()));
  for (const v1::ObjectState& s : frame.objects()) {
    ObjectState state;
    state.object_id = s.object_id();
    state.orientation = from_proto(s.orientation());
    if (s.has_euler()) {
      const v1::EulerAngles& e = s.euler();
      // The proto promises degrees in frames; a server that says radians
      // is still read right.
      const math::AngleUnit unit = e.unit() == v1::ANGLE_UNIT_RADIANS
                                       ? math::AngleUnit::kRadians
                                       : math::AngleUnit::kDegrees;
      const auto deg = [unit](double a) {
        return unit == math::AngleUnit::kDegrees
                   ? a
                   : math::from_radians(a, math::AngleUnit::kDegrees);
      };
      state.euler = EulerReading{
          e.sequence(),
          math::Vec3(deg(e.first()), deg(e.second()), deg(e.third())),
          e.gimbal_lock()};
    }
    f.objects.push_back(std::move(state));
  }
  f.removed_object_ids.assign(frame.removed_object_ids().begin(),
                              frame.removed_object_ids().end());
  return f;
}

}  // namespace rotsync::client::internal

namespace rotsync::client {

const char* frame_kind_name(FrameKind kind) noexcept {
  switch (kind) {
    case FrameKind::kSnapshot:
      return "snapshot";
    case FrameKind::kDelta:
      return "delta";
    case FrameKind::kCoalesced:
      return "coalesced";
    case FrameKind::kUnspecified:
      break;
  }
  return "unspecified";
}

}  // namespace rotsync::client
