#include "server/codec/model_codec.h"

#include <absl/strings/escaping.h>
#include <absl/strings/str_cat.h>
#include <absl/strings/str_format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "rotsync/math/validate.h"
#include "rotsync/wire/compact.h"
#include "rotsync/wire/segments.h"
#include "server/codec/geometry_codec.h"
#include "server/codec/ids.h"
#include "server/codec/target_codec.h"
#include "server/config/server_config.h"

namespace rotsync::codec {
namespace {

constexpr std::size_t kDefaultPageSize = 100;
constexpr std::uint32_t kMaxPageSize = 1000;
constexpr std::string_view kPageTokenPrefix = "r1.";
constexpr std::size_t kMaxQuotedToken = 64;

absl::string_view absl_view(std::string_view s) {
  return absl::string_view(s.data(), s.size());
}

absl::Status bad_page_token(std::string_view token) {
  const bool cut = token.size() > kMaxQuotedToken;
  // CHexEscape rather than the UTF-8-safe form: a cut may split a character,
  // and a token is base64 anyway, so anything else is worth seeing as bytes.
  std::string shown = absl::CHexEscape(
      absl_view(cut ? token.substr(0, kMaxQuotedToken) : token));
  std::string message = "not a token from this server: '" + shown + "'";
  if (cut) message += "... (" + std::to_string(token.size()) + " bytes)";
  return invalid_argument("page_token", message);
}

}  // namespace

TimestampParts timestamp_parts(std::int64_t unix_nanos) noexcept {
  constexpr std::int64_t kNanosPerSecond = 1'000'000'000;
  // Timestamp wants nanos in [0, 1e9) also before 1970: floor, not truncate.
  std::int64_t seconds = unix_nanos / kNanosPerSecond;
  std::int64_t nanos = unix_nanos % kNanosPerSecond;
  if (nanos < 0) {
    nanos += kNanosPerSecond;
    --seconds;
  }
  return {seconds, static_cast<std::int32_t>(nanos)};
}

void to_timestamp(std::int64_t unix_nanos, google::protobuf::Timestamp* out) {
  const TimestampParts t = timestamp_parts(unix_nanos);
  out->set_seconds(t.seconds);
  out->set_nanos(t.nanos);
}

absl::StatusOr<double> parse_tick_hz(double requested, double default_hz) {
  if (requested == 0) return default_hz;
  if (!std::isfinite(requested) || requested < config::kMinTickHz ||
      requested > config::kMaxTickHz) {
    return invalid_argument(
        "tick_hz", "must be from " + math::format_number(config::kMinTickHz) +
                       " to " + math::format_number(config::kMaxTickHz) +
                       " hertz (or 0 for the server's default), got " +
                       math::format_number(requested));
  }
  return requested;
}

absl::StatusOr<core::ObjectSpec> parse_object_spec(
    const v1::CreateObjectRequest& request, std::uint32_t max_id_bytes) {
  core::ObjectSpec spec;
  if (absl::Status s = check_id(request.object_id(), "object_id", max_id_bytes);
      !s.ok()) {
    return s;
  }
  spec.id = request.object_id();
  if (request.has_orientation()) {
    auto q = parse_quaternion(request.orientation(), "orientation");
    if (!q.ok()) return q.status();
    spec.orientation = *q;
  }
  auto speed =
      parse_speed(request.max_speed_rad_per_s(), "max_speed_rad_per_s");
  if (!speed.ok()) return speed.status();
  spec.max_speed_rad_per_s = *speed;
  if (absl::Status s = check_label(request.owner(), "owner", max_id_bytes);
      !s.ok()) {
    return s;
  }
  spec.owner = request.owner();
  if (request.has_position()) {
    auto p = parse_point(request.position(), "position");
    if (!p.ok()) return p.status();
    spec.position = *p;
  }
  return spec;
}

void to_proto(const core::ObjectInfo& info, v1::Object* out) {
  out->Clear();
  out->set_object_id(info.id);
  to_proto(info.orientation, out->mutable_orientation());
  to_proto(info.target, out->mutable_target());
  out->set_at_target(info.at_target);
  out->set_max_speed_rad_per_s(info.max_speed_rad_per_s);
  out->set_owner(info.owner);
  if (info.position.has_value())
    to_proto(*info.position, out->mutable_position());
  out->set_last_changed_tick(info.last_changed_tick);
}

void to_proto(const core::Room& room, std::int64_t create_unix_nanos,
              v1::Room* out) {
  out->Clear();
  out->set_room_id(room.id());
  out->set_tick_hz(room.tick_hz());
  // RoomLimits::max_objects is a uint32, so the counts fit.
  out->set_object_count(static_cast<std::uint32_t>(room.object_count()));
  out->set_moving_count(static_cast<std::uint32_t>(room.moving_count()));
  out->set_last_tick(room.last_tick());
  out->set_missed_ticks(room.schedule().missed_total());
  to_timestamp(create_unix_nanos, out->mutable_create_time());
}

absl::StatusOr<std::size_t> parse_page_size(std::uint32_t page_size) {
  if (page_size == 0) return kDefaultPageSize;
  if (page_size > kMaxPageSize) {
    return invalid_argument("page_size",
                            "must be at most " + std::to_string(kMaxPageSize) +
                                ", got " + std::to_string(page_size));
  }
  return static_cast<std::size_t>(page_size);
}

std::string make_page_token(std::string_view last_id) {
  return std::string(kPageTokenPrefix) +
         absl::WebSafeBase64Escape(absl_view(last_id));
}

absl::StatusOr<std::string> parse_page_token(std::string_view token) {
  if (token.empty()) return std::string();
  if (!token.starts_with(kPageTokenPrefix)) return bad_page_token(token);
  const std::string_view payload = token.substr(kPageTokenPrefix.size());
  std::string id;
  if (payload.empty() ||
      !absl::WebSafeBase64Unescape(absl_view(payload), &id) || id.empty()) {
    return bad_page_token(token);
  }
  // The decoder also takes padding, stray whitespace and unused low bits;
  // only the one encoding this server writes is its token.
  if (absl::WebSafeBase64Escape(id) != payload) return bad_page_token(token);
  return id;
}

absl::StatusOr<SubscribeOptions> parse_subscribe(
    const v1::SubscribeRequest& request, std::uint32_t max_id_bytes,
    std::size_t max_object_ids, const FieldPath& field) {
  SubscribeOptions out;
  if (absl::Status s =
          check_id(request.room_id(), field.child("room_id"), max_id_bytes);
      !s.ok()) {
    return s;
  }
  out.room_id = request.room_id();

  const FieldPath ids = field.child("object_ids");
  const auto count = static_cast<std::size_t>(request.object_ids_size());
  if (count > max_object_ids) {
    return invalid_argument(ids, "has " + std::to_string(count) +
                                     " ids; the maximum is " +
                                     std::to_string(max_object_ids));
  }
  out.object_ids.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::string& id = request.object_ids(static_cast<int>(i));
    if (absl::Status s = check_id(id, ids.index(i), max_id_bytes); !s.ok()) {
      return s;
    }
    out.object_ids.push_back(id);
  }
  std::sort(out.object_ids.begin(), out.object_ids.end());
  out.object_ids.erase(
      std::unique(out.object_ids.begin(), out.object_ids.end()),
      out.object_ids.end());

  if (!request.euler_sequence().empty()) {
    auto sequence = parse_euler_sequence(request.euler_sequence(),
                                         field.child("euler_sequence"));
    if (!sequence.ok()) return sequence.status();
    out.euler = *sequence;
  }

  if (request.frame_interval_ticks() > kMaxFrameIntervalTicks) {
    return invalid_argument(field.child("frame_interval_ticks"),
                            "must be at most " + std::to_string(kMaxFrameIntervalTicks) +
                                ", got " + std::to_string(request.frame_interval_ticks()));
  }
  out.frame_interval_ticks = std::max<core::Tick>(1, request.frame_interval_ticks());

  switch (request.encoding()) {
    case v1::FRAME_ENCODING_UNSPECIFIED:
    case v1::FRAME_ENCODING_PROTO:
      out.encoding = SubscribeOptions::Encoding::kProto;
      break;
    case v1::FRAME_ENCODING_COMPACT:
      out.encoding = SubscribeOptions::Encoding::kCompact;
      break;
    case v1::FRAME_ENCODING_SEGMENTS:
      out.encoding = SubscribeOptions::Encoding::kSegments;
      break;
    default:
      return invalid_argument(field.child("encoding"),
                              "unknown encoding " + std::to_string(request.encoding()));
  }
  const double max_error = request.max_error_deg();
  if (out.encoding == SubscribeOptions::Encoding::kProto) {
    if (max_error != 0) {
      return invalid_argument(field.child("max_error_deg"),
                              "applies to the COMPACT and SEGMENTS encodings only (PROTO "
                              "frames carry "
                              "floats), got " + absl::StrCat(max_error));
    }
  } else {
    const bool segments = out.encoding == SubscribeOptions::Encoding::kSegments;
    const char* name = segments ? "SEGMENTS" : "COMPACT";
    if (out.euler) {
      return invalid_argument(field.child("euler_sequence"),
                              std::string(name) + " frames carry no Euler angles; ask for the "
                              "PROTO encoding, got '" + request.euler_sequence() + "'");
    }
    const double wanted = max_error == 0 ? wire::kDefaultMaxErrorDeg : max_error;
    std::optional<int> bits;
    if (std::isfinite(wanted)) {
      bits = segments ? wire::segments_bits_for(wanted) : wire::component_bits_for(wanted);
    }
    if (!bits) {
      const double least = segments ? wire::segments_max_error_deg(wire::kFloatComponentBits)
                                    : wire::max_error_deg(wire::kMaxComponentBits);
      return invalid_argument(
          field.child("max_error_deg"),
          "must be finite and at least " + absl::StrFormat("%.4f", least) +
              (segments ? " (the bound with float orientations)"
                        : " (the bound at 16 bits per component)") +
              ", got " + absl::StrCat(max_error));
    }
    out.component_bits = *bits;
  }

  if (request.resume_from_tick() != 0) {
    if (!request.has_resume_tick_time()) {
      return invalid_argument(field.child("resume_tick_time"),
                              "is required with resume_from_tick (the server_time of "
                              "that frame, as received)");
    }
    out.resume_from_tick = request.resume_from_tick();
    const auto& t = request.resume_tick_time();
    // Timestamp's own range (years 1 to 9999), so that the nanoseconds fit.
    if (t.seconds() < -62'135'596'800 || t.seconds() > 253'402'300'799 || t.nanos() < 0 ||
        t.nanos() > 999'999'999) {
      return invalid_argument(field.child("resume_tick_time"),
                              "is not a valid Timestamp (seconds " + std::to_string(t.seconds()) +
                                  ", nanos " + std::to_string(t.nanos()) + ")");
    }
    out.resume_tick_unix_nanos = t.seconds() * 1'000'000'000 + t.nanos();
  } else if (request.has_resume_tick_time()) {
    return invalid_argument(field.child("resume_tick_time"),
                            "is only for resume_from_tick, which is 0");
  }
  return out;
}

}  // namespace rotsync::codec
