#include "server/codec/frame_encoder.h"

#include <algorithm>
#include <array>
#include <functional>
#include <utility>

#include "server/codec/wire_format.h"

namespace rotsync::codec {
namespace {

// Field numbers of rotsync.v1 (rotsync.proto) and google.protobuf.Timestamp.
namespace field {
constexpr std::uint32_t kResponseFrame = 1;  // SubscribeResponse.frame
constexpr std::uint32_t kRoomId = 1, kTick = 2, kServerTime = 3, kKind = 4, kObjects = 5,
                        kRemoved = 6;  // Frame
constexpr std::uint32_t kSeconds = 1, kNanos = 2;  // Timestamp
constexpr std::uint32_t kObjectId = 1, kOrientation = 2, kEuler = 3;  // ObjectState
constexpr std::uint32_t kX = 1, kY = 2, kZ = 3, kW = 4;               // Quaternion
constexpr std::uint32_t kSequence = 1, kFirst = 2, kSecond = 3, kThird = 4, kUnit = 5,
                        kGimbalLock = 6;  // EulerAngles
}  // namespace field

// A Quaternion message's body: the non-default components.
std::size_t put_quaternion(char* out, const glm::quat& q) {
  std::size_t n = 0;
  const std::array<std::pair<std::uint32_t, float>, 4> parts = {
      {{field::kX, q.x}, {field::kY, q.y}, {field::kZ, q.z}, {field::kW, q.w}}};
  for (const auto& [number, value] : parts) {
    if (wire::is_default(value)) continue;
    out[n] = wire::tag(number, wire::kFixed32);
    std::memcpy(out + n + 1, &value, 4);
    n += 5;
  }
  return n;
}

// An EulerAngles field (in degrees); `body` is scratch space, reused.
void put_euler(std::string& out, const math::EulerAngles& e, std::string_view name,
               std::string& body) {
  body.clear();
  wire::put_bytes(body, field::kSequence, name);
  const std::array<std::pair<std::uint32_t, double>, 3> angles = {
      {{field::kFirst, e.angles[0]}, {field::kSecond, e.angles[1]}, {field::kThird, e.angles[2]}}};
  for (const auto& [number, value] : angles) {
    if (!wire::is_default(value)) wire::put_fixed64(body, number, value);
  }
  wire::put_varint_field(body, field::kUnit, v1::ANGLE_UNIT_DEGREES);
  if (e.gimbal_lock) wire::put_varint_field(body, field::kGimbalLock, 1);
  wire::put_bytes(out, field::kEuler, body);
}

}  // namespace

FrameEncoder::FrameEncoder(std::string room_id,
                           std::vector<std::string> object_ids,
                           std::optional<math::EulerSequence> euler,
                           WallClock clock)
    : room_id_(std::move(room_id)),
      object_ids_(std::move(object_ids)),
      euler_(euler),
      euler_name_(euler ? euler->name() : std::string()),
      clock_(clock) {}

void FrameEncoder::begin(core::Tick tick, core::Nanos server_time) {
  tick_ = tick;
  server_time_ = server_time;
  objects_ = 0;
  removed_ = 0;
  objects_bytes_.clear();  // clear() keeps the capacity of the last frame
  removed_bytes_.clear();
}

void FrameEncoder::object(std::string_view id, const glm::quat& orientation) {
  if (!wants(id)) return;
  ++objects_;
  char quaternion[20];
  const std::size_t q_size = put_quaternion(quaternion, orientation);
  std::string& euler = euler_bytes_;
  euler.clear();
  if (euler_.has_value()) {
    // From the float orientation the frame carries, so that the angles and
    // the quaternion a subscriber sees describe the same rotation.
    put_euler(euler, math::to_euler(math::Quat(orientation), *euler_, math::AngleUnit::kDegrees),
              euler_name_, euler_body_);
  }
  const std::size_t id_field =
      id.empty() ? 0 : 1 + wire::varint_size(id.size()) + id.size();
  const std::size_t state_size = id_field + 1 + wire::varint_size(q_size) + q_size + euler.size();
  std::string& out = objects_bytes_;
  out.push_back(wire::tag(field::kObjects, wire::kLengthDelimited));
  wire::put_varint(out, state_size);
  if (!id.empty()) wire::put_bytes(out, field::kObjectId, id);
  out.push_back(wire::tag(field::kOrientation, wire::kLengthDelimited));
  wire::put_varint(out, q_size);
  out.append(quaternion, q_size);
  out += euler;
}

void FrameEncoder::removed(std::string_view id) {
  if (!wants(id)) return;
  ++removed_;
  wire::put_bytes(removed_bytes_, field::kRemoved, id);
}

void FrameEncoder::end() {
  // The kind is sticky (set_kind() before the frame, not reset after it): the
  // service sets it for every frame it asks for, and one encoder that only
  // makes deltas need not repeat itself. Read here rather than in begin() so
  // that a set_kind() between begin() and end() still counts.
  std::string head;
  head.reserve(room_id_.size() + 40);
  if (!room_id_.empty()) wire::put_bytes(head, field::kRoomId, room_id_);
  if (tick_ != 0) wire::put_varint_field(head, field::kTick, tick_);
  const TimestampParts t = timestamp_parts(clock_.unix_nanos(server_time_));
  std::string time;
  if (t.seconds != 0) {
    wire::put_varint_field(time, field::kSeconds, static_cast<std::uint64_t>(t.seconds));
  }
  if (t.nanos != 0) wire::put_varint_field(time, field::kNanos, static_cast<std::uint64_t>(t.nanos));
  wire::put_bytes(head, field::kServerTime, time);
  if (kind_ != 0) wire::put_varint_field(head, field::kKind, static_cast<std::uint64_t>(kind_));

  const std::size_t frame_size = head.size() + objects_bytes_.size() + removed_bytes_.size();
  bytes_.clear();  // keeps its capacity
  bytes_.reserve(1 + wire::varint_size(frame_size) + frame_size);
  bytes_.push_back(wire::tag(field::kResponseFrame, wire::kLengthDelimited));
  wire::put_varint(bytes_, frame_size);
  bytes_ += head;
  bytes_ += objects_bytes_;
  bytes_ += removed_bytes_;
}

bool FrameEncoder::wants(std::string_view id) const {
  return object_ids_.empty() ||
         std::binary_search(object_ids_.begin(), object_ids_.end(), id,
                            std::less<>());
}

}  // namespace rotsync::codec
