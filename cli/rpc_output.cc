// Printing what the server sends: rooms, objects and watch frames, as human
// text and as JSON.
#include "cli/rpc_output.h"

#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <string>
#include <utility>

#include "cli/output.h"
#include "rotsync/client/client.h"
#include "rotsync/math/types.h"

namespace rotsync::cli::rpc_internal {

using math::AngleUnit;
using math::Quat;

namespace {

// The server's numbers are floats: print the shortest text that reads back
// to the same float (0.70710677), not the float's exact double expansion
// (0.7071067690849304), which claims digits the server never computed.
double wire(double v) {
  const float f = static_cast<float>(v);
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, f).ptr;
  double d = 0;
  std::from_chars(buf, end, d);
  return d;
}

// RFC 3339 in UTC with microseconds: "2024-05-01T12:00:00.123456Z".
std::string rfc3339(std::chrono::system_clock::time_point t) {
  using namespace std::chrono;
  const auto us = duration_cast<microseconds>(t.time_since_epoch()).count();
  std::int64_t secs = us / 1'000'000;
  std::int64_t frac = us % 1'000'000;
  if (frac < 0) {
    frac += 1'000'000;
    --secs;
  }
  const std::time_t tt = static_cast<std::time_t>(secs);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%06lldZ", date,
                static_cast<long long>(frac));
  return out;
}

}  // namespace

Quat wire(const Quat& q) {
  return math::quat_xyzw(wire(q.x), wire(q.y), wire(q.z), wire(q.w));
}

Json json_room(const client::Room& r) {
  return {{"room_id", r.room_id},
          {"tick_hz", json_number(r.tick_hz)},
          {"object_count", r.object_count},
          {"moving_count", r.moving_count},
          {"last_tick", r.last_tick},
          {"missed_ticks", r.missed_ticks},
          {"create_time", rfc3339(r.create_time)}};
}

std::string human_room(const client::Room& r) {
  return "room " + r.room_id + ": " + human_number(r.tick_hz) + " Hz, " +
         std::to_string(r.object_count) + " objects (" +
         std::to_string(r.moving_count) + " moving), last tick " +
         std::to_string(r.last_tick) + ", missed ticks " +
         std::to_string(r.missed_ticks) + ", created " +
         rfc3339(r.create_time) + "\n";
}

Json json_object(const client::Object& o) {
  return {{"object_id", o.object_id},
          {"orientation", json_quat(wire(o.orientation))},
          {"target", json_quat(wire(o.target))},
          {"at_target", o.at_target},
          {"max_speed_rad_per_s", json_number(o.max_speed_rad_per_s)},
          {"owner", o.owner},
          {"position", o.position ? json_vec3(*o.position) : Json(nullptr)},
          {"last_changed_tick", o.last_changed_tick}};
}

std::string human_speed(double rad_per_s) {
  return human_number(rad_per_s) + " rad/s (" +
         human_number(math::from_radians(rad_per_s, AngleUnit::kDegrees)) +
         " deg/s)";
}

std::string human_object(const std::string& room, const client::Object& o) {
  return "object " + o.object_id + " in room " + room +
         "\n  orientation (x y z w): " + human_quat(wire(o.orientation)) +
         "\n  target (x y z w): " + human_quat(wire(o.target)) +
         "\n  at target: " + (o.at_target ? "yes" : "no (turning)") +
         "\n  max speed: " + human_speed(o.max_speed_rad_per_s) +
         "\n  owner: " + (o.owner.empty() ? "(none)" : o.owner) +
         "\n  position: " + (o.position ? human_vec3(*o.position) : "(none)") +
         "\n  last changed tick: " + std::to_string(o.last_changed_tick) +
         "\n";
}

std::string human_object_line(const client::Object& o) {
  return o.object_id + " (" + human_quat(wire(o.orientation)) + ") " +
         (o.at_target ? "at target" : "turning") + ", " +
         human_speed(o.max_speed_rad_per_s) +
         (o.owner.empty() ? "" : ", owner " + o.owner) +
         (o.position ? ", position " + human_vec3(*o.position) : "") + "\n";
}

namespace {

// A SEGMENTS frame's motion for objects[i], if any (the decoder lists both
// in the same order).
const client::ObjectMotion* motion_of(const client::Frame& f, std::size_t i) {
  return i < f.motions.size() && f.motions[i].object_id == f.objects[i].object_id ? &f.motions[i]
                                                                                   : nullptr;
}

}  // namespace

Json json_frame(const client::Frame& f) {
  Json objects = Json::array();
  for (std::size_t i = 0; i < f.objects.size(); ++i) {
    const client::ObjectState& s = f.objects[i];
    Json o = {{"id", s.object_id}, {"quat", json_quat(wire(s.orientation))}};
    if (s.euler) {
      o["euler"] = {{"sequence", s.euler->sequence},
                    {"angles", json_vec3(s.euler->angles_deg)},
                    {"gimbal_lock", s.euler->gimbal_lock},
                    {"unit", "degrees"}};
    }
    if (const client::ObjectMotion* m = motion_of(f, i); m != nullptr && m->turning) {
      o["turn"] = {{"origin_tick", m->origin},
                   {"arrival_tick", m->origin + m->steps},
                   {"start", json_quat(m->start)},
                   {"target", json_quat(m->target)},
                   {"fraction_per_step", m->fraction_per_step}};
    }
    objects.push_back(std::move(o));
  }
  Json frame = {{"room_id", f.room_id},
                {"tick", f.tick},
                {"server_time", rfc3339(f.server_time)},
                {"kind", client::frame_kind_name(f.kind)},
                {"objects", std::move(objects)},
                {"removed", f.removed_object_ids}};
  if (f.encoding != client::FrameEncoding::kProto) {
    frame["component_bits"] = f.component_bits;
    frame["max_error_deg"] = f.max_error_deg;
  }
  return frame;
}

// "tick 1234 delta 3 objects: a (x y z w) b (x y z w) YXZ(90 0 0); removed: c";
// SEGMENTS turns add "turning to (x y z w) by tick 1300".
std::string human_frame(const client::Frame& f) {
  std::string line = "tick " + std::to_string(f.tick) + " " +
                     client::frame_kind_name(f.kind) + " " +
                     std::to_string(f.objects.size()) + " objects";
  for (std::size_t i = 0; i < f.objects.size(); ++i) {
    const client::ObjectState& s = f.objects[i];
    line += (i == 0 ? ": " : " ") + s.object_id + " (" +
            human_quat(wire(s.orientation)) + ")";
    if (s.euler) {
      line += " " + s.euler->sequence + "(" + human_vec3(s.euler->angles_deg) +
              (s.euler->gimbal_lock ? ", gimbal lock" : "") + ")";
    }
    if (const client::ObjectMotion* m = motion_of(f, i); m != nullptr && m->turning) {
      line += " turning to (" + human_quat(m->target) + ") by tick " +
              std::to_string(m->origin + m->steps);
    }
  }
  if (!f.removed_object_ids.empty()) {
    line += "; removed:";
    for (const std::string& id : f.removed_object_ids) line += " " + id;
  }
  return line + "\n";
}

}  // namespace rotsync::cli::rpc_internal
