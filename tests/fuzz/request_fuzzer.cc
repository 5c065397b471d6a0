// Fuzz target: every rotsync.v1 request message from the bytes a client
// sends, through what the service does with it before it touches a room
// (server/grpc/rotsync_service.cc and the stream reactors): parse_request
// (server/codec/request_parse.h), then the checks of the message's handler
// (check_id, parse_tick_hz, parse_page_size, parse_page_token,
// parse_object_spec, parse_speed, parse_target and resolve_target,
// parse_subscribe), and, for what they accept, the simulation core
// (core::Room) and the frame encoder, as the service would go on.
//
// The first byte, modulo kRequestTypes (request_types.h), selects the
// message; the rest are its bytes.
//
// Invariants beyond not crashing:
//   - parse_request and protobuf agree (it is protobuf's parse), and its
//     explanation finds a malformed field exactly when protobuf refuses;
//   - a parsed request, serialised again, parses to the same bytes;
//   - every refusal is INVALID_ARGUMENT (FAILED_PRECONDITION for a
//     look-at-point target without a position), with a message that is one
//     printable line of UTF-8;
//   - what the codec accepts, the core accepts: ids, specs and commands;
//     accepted targets are unit quaternions; after two ticks at a speed
//     that covers any angle, every object is at its target, unit length,
//     and every frame parses as a SubscribeResponse with the counts the
//     encoder reported;
//   - page tokens: only the canonical token of an id is accepted;
//   - subscriptions: sorted unique valid ids, and frames carry exactly the
//     objects asked for (with Euler angles when asked).
#include <algorithm>
#include <cmath>
#include <limits>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <absl/status/status.h>

#include "rotsync/v1/rotsync.pb.h"
#include "server/auth/verifier.h"
#include "server/codec/field_path.h"
#include "server/codec/frame_encoder.h"
#include "server/codec/ids.h"
#include "server/codec/model_codec.h"
#include "server/codec/request_parse.h"
#include "server/codec/target_codec.h"
#include "server/config/server_config.h"
#include "server/core/room.h"
#include <google/protobuf/stubs/logging.h>

#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_text.h"
#include "tests/fuzz/request_types.h"
#include "tests/fuzz/token_keys.h"

namespace {

using namespace rotsync;
using codec::FieldPath;

const config::ServerConfig& server_config() {
  static const config::ServerConfig* c = new config::ServerConfig();
  return *c;
}

// The position every object of the fuzzed rooms has (look-at-point targets
// resolve against it), and a speed above pi * 240 rad/s: any turn arrives
// within one tick at any tick rate.
constexpr double kPx = 1.5, kPy = -2.0, kPz = 0.25;
constexpr double kFastSpeed = 1000;
// Objects made for one input, at most: bounded work per input.
constexpr std::size_t kMaxObjects = 64;

void check_refusal(const absl::Status& s, std::initializer_list<absl::StatusCode> codes) {
  FUZZ_CHECK(!s.ok(), "a refusal");
  FUZZ_CHECK(std::find(codes.begin(), codes.end(), s.code()) != codes.end(),
             "a refusal of the documented code");
  FUZZ_CHECK(!s.message().empty(), "a refusal says why");
  FUZZ_CHECK(fuzz::printable_utf8(std::string_view(s.message().data(), s.message().size())),
             "a refusal is one printable line of UTF-8");
}
void check_invalid(const absl::Status& s) {
  check_refusal(s, {absl::StatusCode::kInvalidArgument});
}

// What the codec hands the core: a quaternion read from the wire that is
// unit to single precision keeps its bits (codec::parse_quaternion), so its
// norm is within two float epsilons of 1; anything it computes or
// renormalises is unit to double precision.
constexpr double kCodecUnit = 2.0 * static_cast<double>(std::numeric_limits<float>::epsilon()) + 1e-12;

bool unit(const math::Quat& q, double tolerance = kCodecUnit) {
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return std::isfinite(n) && std::abs(n - 1) <= tolerance;
}
bool unit(const v1::Quaternion& q) {
  const double x = q.x(), y = q.y(), z = q.z(), w = q.w();
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  return std::isfinite(n) && std::abs(n - 1) <= 1e-5;
}

bool checked_id(std::string_view id, const FieldPath& field) {
  const absl::Status s = codec::check_id(id, field, server_config().max_id_bytes);
  if (!s.ok()) check_invalid(s);
  return s.ok();
}

void check_command(const core::CommandKind& kind) {
  std::visit(
      [](const auto& c) {
        using T = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<T, core::AbsoluteTarget>) {
          FUZZ_CHECK(unit(c.orientation), "an absolute target is unit");
        } else if constexpr (std::is_same_v<T, core::RelativeTarget>) {
          FUZZ_CHECK(unit(c.rotation), "a relative rotation is unit");
        } else if constexpr (std::is_same_v<T, core::Snap>) {
          FUZZ_CHECK(unit(c.orientation), "a snap is unit");
        } else {
          FUZZ_CHECK(std::isfinite(c.max_speed_rad_per_s) && c.max_speed_rad_per_s >= 0,
                     "a speed is finite and >= 0");
        }
      },
      kind);
}

// A room of fuzzed objects, ticked into a frame encoder as rotsyncd does.
class FuzzRoom {
 public:
  explicit FuzzRoom(std::string id = "room", double tick_hz = 60,
                    std::vector<std::string> only = {},
                    std::optional<math::EulerSequence> euler = std::nullopt)
      : room_(id, tick_hz, core::Nanos(0)),
        encoder_(id, std::move(only), euler, codec::WallClock{}),
        euler_(euler) {}

  core::Room& room() { return room_; }

  // Creates the object if it is new (and there is room for it).
  bool add(const std::string& id, std::optional<math::Vec3> position = math::Vec3(kPx, kPy, kPz)) {
    if (room_.has_object(id)) return true;
    if (room_.object_count() >= kMaxObjects) return false;
    core::ObjectSpec spec;
    spec.id = id;
    spec.max_speed_rad_per_s = kFastSpeed;
    spec.position = position;
    const absl::Status s = room_.create_object(spec);
    FUZZ_CHECK(s.ok(), "the core accepts every id the codec accepts");
    return true;
  }

  // One tick; its frame must parse and agree with the encoder.
  void tick() {
    ++tick_;
    encoder_.set_kind(v1::FRAME_KIND_DELTA);
    room_.run_tick(tick_, core::Nanos(static_cast<std::int64_t>(tick_) * 1'000'000), 0,
                   encoder_);
    check_frame(tick_);
  }

  // A snapshot frame, as a new subscriber gets.
  const v1::SubscribeResponse& snapshot() {
    encoder_.set_kind(v1::FRAME_KIND_SNAPSHOT);
    room_.snapshot(encoder_);
    check_frame(room_.last_tick());
    return frame_;
  }

  // Every object at rest, where its target is, unit length.
  void check_arrived() {
    for (const core::ObjectInfo& o : room_.list_objects("", kMaxObjects + 1)) {
      FUZZ_CHECK(unit(o.orientation, 1e-5), "orientations stay unit");
      FUZZ_CHECK(o.at_target, "an object turning at 1000 rad/s arrives within a tick");
      FUZZ_CHECK(room_.moving_count() == 0, "nothing moves once arrived");
    }
  }

 private:
  void check_frame(core::Tick tick) {
    const std::string_view bytes = encoder_.bytes();
    frame_.Clear();
    FUZZ_CHECK(frame_.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())),
               "an encoded frame parses");
    const v1::Frame& f = frame_.frame();
    FUZZ_CHECK(f.tick() == tick, "the frame's tick");
    FUZZ_CHECK(static_cast<std::size_t>(f.objects_size()) == encoder_.object_count(),
               "the frame's objects are those the encoder counted");
    FUZZ_CHECK(static_cast<std::size_t>(f.removed_object_ids_size()) == encoder_.removed_count(),
               "the frame's removals are those the encoder counted");
    for (const v1::ObjectState& o : f.objects()) {
      FUZZ_CHECK(unit(o.orientation()), "frames carry unit quaternions");
      FUZZ_CHECK(encoder_.wants(o.object_id()), "only objects the subscription sees");
      if (euler_) {
        FUZZ_CHECK(o.has_euler() && o.euler().sequence() == euler_->name(),
                   "Euler angles in the sequence asked for");
        FUZZ_CHECK(std::isfinite(o.euler().first()) && std::isfinite(o.euler().second()) &&
                       std::isfinite(o.euler().third()),
                   "finite Euler angles");
      } else {
        FUZZ_CHECK(!o.has_euler(), "no Euler angles unless asked for");
      }
    }
  }

  core::Room room_;
  codec::FrameEncoder encoder_;
  std::optional<math::EulerSequence> euler_;
  core::Tick tick_ = 0;
  v1::SubscribeResponse frame_;
};

// --- the handlers' checks ---

void page(std::uint32_t page_size, const std::string& token) {
  const auto size = codec::parse_page_size(page_size);
  if (size.ok()) {
    FUZZ_CHECK(*size >= 1 && *size <= 1000, "a page of 1 to 1000");
    FUZZ_CHECK(page_size != 0 || *size == 100, "the default page is 100");
  } else {
    check_invalid(size.status());
  }
  if (!token.empty()) {
    const auto back = codec::parse_page_token(codec::make_page_token(token));
    FUZZ_CHECK(back.ok() && *back == token, "parse_page_token(make_page_token(id)) == id");
  }
  const auto after = codec::parse_page_token(token);
  if (!after.ok()) {
    check_invalid(after.status());
    return;
  }
  FUZZ_CHECK(token.empty() == after->empty(), "only the empty token starts at the beginning");
  if (!token.empty()) {
    FUZZ_CHECK(codec::make_page_token(*after) == token, "only the canonical token is accepted");
  }
}

void create_room(const v1::CreateRoomRequest& r) {
  const auto hz = codec::parse_tick_hz(r.tick_hz(), server_config().tick_hz);
  if (!hz.ok()) {
    check_invalid(hz.status());
    return;
  }
  FUZZ_CHECK(*hz >= config::kMinTickHz && *hz <= config::kMaxTickHz, "a tick rate in bounds");
  FUZZ_CHECK(r.tick_hz() != 0 || *hz == server_config().tick_hz, "0 is the default rate");
  FuzzRoom room("room", *hz);
  FUZZ_CHECK(room.room().period().count() > 0, "a positive period");
  room.add("o");
  room.tick();
}

void create_object(const v1::CreateObjectRequest& r) {
  const auto spec = codec::parse_object_spec(r, server_config().max_id_bytes);
  if (!spec.ok()) {
    check_invalid(spec.status());
    return;
  }
  FUZZ_CHECK(unit(spec->orientation), "a unit orientation");
  FuzzRoom room;
  FUZZ_CHECK(room.room().create_object(*spec).ok(), "the core accepts what the codec accepts");
  room.tick();
  const auto info = room.room().get_object(spec->id);
  FUZZ_CHECK(info.ok() && info->owner == spec->owner && info->position == spec->position,
             "the object as created");
  v1::Object proto;
  codec::to_proto(*info, &proto);
  FUZZ_CHECK(unit(proto.orientation()) && unit(proto.target()), "unit on the wire");
  FUZZ_CHECK(std::isfinite(proto.max_speed_rad_per_s()) && proto.max_speed_rad_per_s() >= 0,
             "a finite speed on the wire");
}

void set_speed(const v1::SetObjectSpeedRequest& r) {
  if (!checked_id(r.object_id(), "object_id")) return;
  const auto speed = codec::parse_speed(r.max_speed_rad_per_s(), "max_speed_rad_per_s");
  if (!speed.ok()) {
    check_invalid(speed.status());
    return;
  }
  FuzzRoom room;
  room.add(r.object_id());
  FUZZ_CHECK(room.room().enqueue({r.object_id(), core::SetSpeed{*speed}}).ok(),
             "the core accepts a speed the codec accepts");
  room.tick();
  const auto info = room.room().get_object(r.object_id());
  FUZZ_CHECK(info.ok() && std::isfinite(info->max_speed_rad_per_s) &&
                 info->max_speed_rad_per_s >= 0,
             "a finite speed");
}

struct TargetEntry {
  const std::string* object_id;
  const v1::Target* target;  // null when unset
};

// RotsyncService::apply_targets, with a room of its own.
void apply_targets(const std::string& room, std::span<const TargetEntry> entries,
                   const FieldPath& field, bool single) {
  if (entries.size() > server_config().max_batch_targets) return;
  std::vector<codec::ParsedTarget> parsed;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const FieldPath entry = single ? field : field.index(i);
    if (!checked_id(*entries[i].object_id, entry.child("object_id"))) return;
    if (entries[i].target == nullptr) return;  // "is required"
    auto p = codec::parse_target(*entries[i].target, entry.child("target"));
    if (!p.ok()) {
      check_invalid(p.status());
      return;
    }
    if (p->resolved) FUZZ_CHECK(unit(*p->resolved), "a resolved target is unit");
    if (!p->needs_position()) check_command(std::get<core::CommandKind>(p->kind));
    parsed.push_back(std::move(*p));
  }
  FuzzRoom r(room);
  std::vector<core::Command> commands;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const std::string& id = *entries[i].object_id;
    const FieldPath entry = single ? field : field.index(i);
    if (!r.add(id)) return;
    if (parsed[i].needs_position()) {
      codec::ParsedTarget nowhere = parsed[i];
      check_refusal(codec::resolve_target(nowhere, std::nullopt, id, entry.child("target"))
                        .status(),
                    {absl::StatusCode::kFailedPrecondition});
    }
    auto kind = codec::resolve_target(parsed[i], math::Vec3(kPx, kPy, kPz), id,
                                      entry.child("target"));
    if (!kind.ok()) {
      check_invalid(kind.status());  // the point is the object's position
      return;
    }
    check_command(*kind);
    FUZZ_CHECK(parsed[i].resolved && unit(*parsed[i].resolved), "resolved, unit");
    commands.push_back({id, std::move(*kind)});
  }
  FUZZ_CHECK(r.room().enqueue_all(std::move(commands), 1).ok(),
             "the core queues every command the codec accepts");
  r.tick();
  r.tick();
  r.check_arrived();
}

void apply_targets(const std::string& room,
                   const google::protobuf::RepeatedPtrField<v1::ObjectTarget>& targets,
                   const FieldPath& field) {
  std::vector<TargetEntry> entries;
  for (const v1::ObjectTarget& t : targets) {
    entries.push_back({&t.object_id(), t.has_target() ? &t.target() : nullptr});
  }
  apply_targets(room, entries, field, false);
}

void subscribe(const v1::SubscribeRequest& r, const FieldPath& field) {
  const auto options = codec::parse_subscribe(r, server_config().max_id_bytes,
                                              server_config().max_objects_per_room, field);
  if (!options.ok()) {
    check_invalid(options.status());
    return;
  }
  FUZZ_CHECK(options->room_id == r.room_id(), "the room asked for");
  const std::vector<std::string>& ids = options->object_ids;
  FUZZ_CHECK(std::adjacent_find(ids.begin(), ids.end(), std::greater_equal<>()) == ids.end(),
             "sorted unique object ids");
  FUZZ_CHECK(ids.size() == std::set<std::string>(r.object_ids().begin(), r.object_ids().end()).size(),
             "every id asked for, once");
  for (const std::string& id : ids) {
    FUZZ_CHECK(codec::check_id(id, "object_ids", server_config().max_id_bytes).ok(), "valid ids");
  }
  FUZZ_CHECK(options->euler.has_value() == !r.euler_sequence().empty(), "Euler when asked");
  FuzzRoom room(options->room_id, 60, ids, options->euler);
  std::size_t seen = 0;
  for (const std::string& id : ids) {
    if (!room.add(id)) break;
    ++seen;
  }
  // One the subscription does not name (when it names any).
  const std::string other = "~other~";
  const bool other_seen = ids.empty() || std::binary_search(ids.begin(), ids.end(), other);
  if (!room.room().has_object(other) && room.add(other) && other_seen) ++seen;
  room.tick();
  const v1::SubscribeResponse& snap = room.snapshot();
  FUZZ_CHECK(static_cast<std::size_t>(snap.frame().objects_size()) == seen,
             "a snapshot has exactly the objects subscribed to");
}

void sync(const v1::SyncRequest& r) {
  switch (r.kind_case()) {
    case v1::SyncRequest::kSubscribe:
      subscribe(r.subscribe(), "subscribe");
      break;
    case v1::SyncRequest::kTargets:
      apply_targets("room", r.targets().targets(), "targets.targets");
      break;
    case v1::SyncRequest::kBearerToken: {
      const auth::Verified v = auth::verify_token(*fuzz::token_keys().keys, r.bearer_token(),
                                                  fuzz::kNow, auth::VerifyOptions{});
      FUZZ_CHECK(v.ok() || fuzz::printable_utf8(v.message), "a printable refusal");
      break;
    }
    case v1::SyncRequest::KIND_NOT_SET:
      break;
  }
}

// The room a unary request or PushTargets names is checked first, as the
// service does; nothing else is looked at when it is refused.
template <typename Request>
const Request* with_room(const google::protobuf::Message& m) {
  const auto& r = static_cast<const Request&>(m);
  return checked_id(r.room_id(), "room_id") ? &r : nullptr;
}

void handle(unsigned type, const google::protobuf::Message& m) {
  switch (type) {
    case fuzz::kCreateRoom:
      if (const auto* r = with_room<v1::CreateRoomRequest>(m)) create_room(*r);
      return;
    case fuzz::kGetRoom:
      with_room<v1::GetRoomRequest>(m);
      return;
    case fuzz::kListRooms: {
      const auto& r = static_cast<const v1::ListRoomsRequest&>(m);
      return page(r.page_size(), r.page_token());
    }
    case fuzz::kDeleteRoom:
      with_room<v1::DeleteRoomRequest>(m);
      return;
    case fuzz::kCreateObject:
      if (const auto* r = with_room<v1::CreateObjectRequest>(m)) create_object(*r);
      return;
    case fuzz::kGetObject:
      if (const auto* r = with_room<v1::GetObjectRequest>(m)) checked_id(r->object_id(), "object_id");
      return;
    case fuzz::kListObjects:
      if (const auto* r = with_room<v1::ListObjectsRequest>(m)) page(r->page_size(), r->page_token());
      return;
    case fuzz::kDeleteObject:
      if (const auto* r = with_room<v1::DeleteObjectRequest>(m)) checked_id(r->object_id(), "object_id");
      return;
    case fuzz::kSetObjectSpeed:
      if (const auto* r = with_room<v1::SetObjectSpeedRequest>(m)) set_speed(*r);
      return;
    case fuzz::kSetTarget:
      if (const auto* r = with_room<v1::SetTargetRequest>(m)) {
        const TargetEntry entry{&r->object_id(), r->has_target() ? &r->target() : nullptr};
        apply_targets(r->room_id(), std::span(&entry, 1), FieldPath(), true);
      }
      return;
    case fuzz::kBatchSetTargets:
      if (const auto* r = with_room<v1::BatchSetTargetsRequest>(m)) {
        apply_targets(r->room_id(), r->targets(), "targets");
      }
      return;
    case fuzz::kPushTargets:
      if (const auto* r = with_room<v1::PushTargetsRequest>(m)) {
        apply_targets(r->room_id(), r->targets(), "targets");
      }
      return;
    case fuzz::kSubscribe:
      return subscribe(static_cast<const v1::SubscribeRequest&>(m), FieldPath());
    default:
      return sync(static_cast<const v1::SyncRequest&>(m));
  }
}

constexpr std::string_view kNoFault = "protobuf refused it, and no malformed field was found";

}  // namespace

// Protobuf logs every string field that is not UTF-8: quiet, as the
// fuzzer makes many.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned type = data[0] % fuzz::kRequestTypes;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::unique_ptr<google::protobuf::Message> request = fuzz::new_request(type);
  const google::protobuf::Descriptor& descriptor = *request->GetDescriptor();

  const absl::Status parsed = codec::parse_request(bytes, request.get());
  const std::string explanation = codec::explain_parse_failure(descriptor, bytes);
  if (!parsed.ok()) {
    check_invalid(parsed);
    const std::string prefix = "the request is not a valid " + descriptor.full_name() + ": ";
    FUZZ_CHECK(parsed.message().substr(0, prefix.size()) == prefix, "names the message");
    FUZZ_CHECK(explanation != kNoFault, "every refusal of protobuf's is explained");
    return 0;
  }
  FUZZ_CHECK(explanation == kNoFault, "no fault is found in what protobuf accepts");

  // Serialised again, the request parses to the same bytes.
  std::string again;
  FUZZ_CHECK(request->SerializeToString(&again), "a parsed request serialises");
  const std::unique_ptr<google::protobuf::Message> copy = fuzz::new_request(type);
  FUZZ_CHECK(codec::parse_request(again, copy.get()).ok(), "a reserialised request parses");
  std::string twice;
  FUZZ_CHECK(copy->SerializeToString(&twice) && twice == again,
             "a reserialised request parses to the same bytes");

  handle(type, *request);
  return 0;
}
