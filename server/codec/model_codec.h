// Rooms, objects, subscriptions and pages between rotsync.v1 and the core.
//
// Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <absl/status/statusor.h>

#include "rotsync/math/euler.h"
#include "rotsync/v1/rotsync.pb.h"
#include "server/codec/field_path.h"
#include "server/core/room.h"

namespace rotsync::codec {

// Wall-clock time of a steady (core) time: unix nanoseconds =
// steady nanoseconds + offset. rotsyncd measures the offset once at start,
// so that frame times advance exactly with the tick schedule.
struct WallClock {
  std::int64_t unix_minus_steady_nanos = 0;
  std::int64_t unix_nanos(core::Nanos steady) const noexcept {
    return steady.count() + unix_minus_steady_nanos;
  }
};

// A Timestamp's two fields: nanos in [0, 1e9) also before 1970 (floor).
struct TimestampParts {
  std::int64_t seconds;
  std::int32_t nanos;
};
TimestampParts timestamp_parts(std::int64_t unix_nanos) noexcept;
void to_timestamp(std::int64_t unix_nanos, google::protobuf::Timestamp* out);

// CreateRoomRequest.tick_hz: 0 -> default_hz; otherwise finite, within
// [config::kMinTickHz, config::kMaxTickHz] (INVALID_ARGUMENT naming
// "tick_hz" and the value otherwise).
absl::StatusOr<double> parse_tick_hz(double requested, double default_hz);

// A CreateObjectRequest as a core spec: object_id checked with check_id,
// owner with check_label (max_id_bytes each), orientation unit (unset:
// identity), speed finite and >= 0, position finite when set.
absl::StatusOr<core::ObjectSpec> parse_object_spec(
    const v1::CreateObjectRequest& request, std::uint32_t max_id_bytes);

void to_proto(const core::ObjectInfo& info, v1::Object* out);
// The room's fields (object_count, moving_count, last_tick, missed_ticks
// from the core; create_time from create_unix_nanos).
void to_proto(const core::Room& room, std::int64_t create_unix_nanos,
              v1::Room* out);

// Pages. page_size 0 -> 100, 1..1000 as is, more: INVALID_ARGUMENT
// ("page_size: must be at most 1000, got 5000").
absl::StatusOr<std::size_t> parse_page_size(std::uint32_t page_size);
// Tokens are opaque to clients: "r1." + base64url(last id of the page).
// A token this server did not make is INVALID_ARGUMENT ("page_token: ...").
std::string make_page_token(std::string_view last_id);
// The id after which the page starts ("" for an empty token).
absl::StatusOr<std::string> parse_page_token(std::string_view token);

// What a subscription asks for.
struct SubscribeOptions {
  std::string room_id;
  // Sorted, without duplicates; empty for every object (also those
  // created later).
  std::vector<std::string> object_ids;
  std::optional<math::EulerSequence> euler;  // add Euler angles (degrees)
  enum class Encoding { kProto, kCompact, kSegments };
  Encoding encoding = Encoding::kProto;
  // kCompact: 4..16 (wire::component_bits_for); kSegments: 4..16 or 32
  // (wire::segments_bits_for).
  int component_bits = 0;
  core::Tick frame_interval_ticks = 1;  // 1..kMaxFrameIntervalTicks
  // Resume from this tick (0: no), whose frame had this server time.
  core::Tick resume_from_tick = 0;
  std::int64_t resume_tick_unix_nanos = 0;
};
inline constexpr core::Tick kMaxFrameIntervalTicks = 240;

// room_id and each object_ids[i] checked with check_id; at most
// max_object_ids ids (INVALID_ARGUMENT beyond); euler_sequence empty or a
// valid sequence (PROTO only); frame_interval_ticks at most
// kMaxFrameIntervalTicks; encoding PROTO, COMPACT or unspecified;
// max_error_deg only with COMPACT (finite, promised by 16 bits or fewer)
// or SEGMENTS (finite, promised by 16 bits or floats);
// resume_tick_time set exactly when resume_from_tick is (the room's last
// tick is checked by the service). Every INVALID_ARGUMENT names its field
// and value. `field` prefixes every path ("subscribe" for Sync).
absl::StatusOr<SubscribeOptions> parse_subscribe(
    const v1::SubscribeRequest& request, std::uint32_t max_id_bytes,
    std::size_t max_object_ids, const FieldPath& field = {});

}  // namespace rotsync::codec
