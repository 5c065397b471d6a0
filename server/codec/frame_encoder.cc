#include "server/codec/frame_encoder.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cstring>
#include <functional>
#include <utility>

#include "rotsync/wire/protobuf_writer.h"
#include "server/codec/frame_head.h"

namespace rotsync::codec {
namespace {

// Field numbers, from the generated messages.
namespace field {
constexpr std::uint32_t kObjects = v1::Frame::kObjectsFieldNumber;
constexpr std::uint32_t kRemoved = v1::Frame::kRemovedObjectIdsFieldNumber;
constexpr std::uint32_t kObjectId = v1::ObjectState::kObjectIdFieldNumber;
constexpr std::uint32_t kOrientation = v1::ObjectState::kOrientationFieldNumber;
constexpr std::uint32_t kEuler = v1::ObjectState::kEulerFieldNumber;
constexpr std::uint32_t kX = v1::Quaternion::kXFieldNumber, kY = v1::Quaternion::kYFieldNumber,
                        kZ = v1::Quaternion::kZFieldNumber, kW = v1::Quaternion::kWFieldNumber;
constexpr std::uint32_t kSequence = v1::EulerAngles::kSequenceFieldNumber,
                        kFirst = v1::EulerAngles::kFirstFieldNumber,
                        kSecond = v1::EulerAngles::kSecondFieldNumber,
                        kThird = v1::EulerAngles::kThirdFieldNumber,
                        kUnit = v1::EulerAngles::kUnitFieldNumber,
                        kGimbalLock = v1::EulerAngles::kGimbalLockFieldNumber;
}  // namespace field

using wire::put_varint_raw;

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
  // The head is written last, into the room left for it before the objects.
  end_ = head_room();
  if (buf_.size() < end_) buf_.resize(end_);
  start_ = end_;
  removed_bytes_.clear();  // clear() keeps the capacity of the last frame
}

std::size_t FrameEncoder::head_room() const noexcept {
  // The largest head: frame tag and length (1 + 5), room id (1 + 5 +
  // size), tick (1 + 10), server time (1 + 1, seconds 1 + 10, nanos 1 + 5),
  // kind (1 + 1): 44 + size.
  return 44 + room_id_.size();
}

char* FrameEncoder::room_for(std::size_t n) {
  if (buf_.size() - end_ < n) {
    // Grows geometrically; the frame's bytes so far are kept.
    buf_.resize(std::max(buf_.size() * 2, end_ + n));
  }
  return buf_.data() + end_;
}

void FrameEncoder::object(std::string_view id, core::ObjectIndex /*index*/,
                          const glm::quat& orientation) {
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
  char* const first = room_for(1 + wire::varint_size(state_size) + state_size);
  char* p = first;
  *p++ = wire::tag(field::kObjects, wire::kLengthDelimited);
  p = put_varint_raw(p, state_size);
  if (!id.empty()) {
    *p++ = wire::tag(field::kObjectId, wire::kLengthDelimited);
    p = put_varint_raw(p, id.size());
    std::memcpy(p, id.data(), id.size());
    p += id.size();
  }
  *p++ = wire::tag(field::kOrientation, wire::kLengthDelimited);
  *p++ = static_cast<char>(q_size);  // at most 20: one byte
  std::memcpy(p, quaternion, q_size);
  p += q_size;
  if (!euler.empty()) {
    std::memcpy(p, euler.data(), euler.size());
    p += euler.size();
  }
  end_ += static_cast<std::size_t>(p - first);
}

void FrameEncoder::removed(std::string_view id, core::ObjectIndex /*index*/) {
  if (!wants(id)) return;
  ++removed_;
  wire::put_bytes(removed_bytes_, field::kRemoved, id);
}

void FrameEncoder::end() {
  // The kind is sticky (set_kind() before the frame, not reset after it): the
  // service sets it for every frame it asks for, and one encoder that only
  // makes deltas need not repeat itself. Read here rather than in begin() so
  // that a set_kind() between begin() and end() still counts.
  std::string& head = head_;
  head.clear();
  put_frame_head(head, room_id_, tick_, clock_.unix_nanos(server_time_), kind_);

  // Removals follow the objects (field order).
  std::memcpy(room_for(removed_bytes_.size()), removed_bytes_.data(), removed_bytes_.size());
  end_ += removed_bytes_.size();
  const std::size_t body = end_ - head_room();  // objects and removals
  const std::size_t frame_size = head.size() + body;
  char prefix[6];
  prefix[0] = wire::tag(v1::SubscribeResponse::kFrameFieldNumber, wire::kLengthDelimited);
  const std::size_t prefix_size =
      static_cast<std::size_t>(put_varint_raw(prefix + 1, frame_size) - prefix);
  // Right-aligned against the objects, so nothing after the head moves.
  start_ = head_room() - head.size() - prefix_size;
  assert(start_ <= head_room());  // head_room() bounds every head
  std::memcpy(buf_.data() + start_, prefix, prefix_size);
  std::memcpy(buf_.data() + start_ + prefix_size, head.data(), head.size());
}

bool FrameEncoder::wants(std::string_view id) const { return subscribed(object_ids_, id); }

}  // namespace rotsync::codec
