// Values the rotsync client library hands out and takes in: rooms, objects
// and frames as plain C++ structs, with rotsync's conventions
// (rotsync/math/types.h):
//   * Quaternions are math::Quat (double), x y z w, unit length; q and -q
//     are the same orientation. The server computes and sends single
//     precision (about 1e-7 rad); values read from it are those floats
//     widened exactly to double, values sent to it are rounded to float.
//   * Frames are right-handed; an orientation maps object coordinates to
//     world coordinates (world = q * local).
//   * Angular speeds are radians per second (a true 3D angle); rates hertz.
//   * Times are server wall-clock times as std::chrono::system_clock.
//
// Every type here is a value: copyable, no shared state, no thread-safety
// concerns beyond those of std::string and std::vector.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rotsync/math/types.h"

namespace rotsync::client {

// A room: objects that tick together.
struct Room {
  std::string room_id;
  double tick_hz = 0;               // ticks per second (1 to 240)
  std::uint32_t object_count = 0;   // objects in the room
  std::uint32_t moving_count = 0;   // objects turning toward their targets
  std::uint64_t last_tick = 0;      // deadline number since creation
  std::uint64_t missed_ticks = 0;   // ticks skipped because the server ran late
  std::chrono::system_clock::time_point create_time;
};

// An object's full state, as of its room's last tick.
struct Object {
  std::string object_id;
  math::Quat orientation = math::identity();
  // What it turns toward, sign-aligned with `orientation`.
  math::Quat target = math::identity();
  bool at_target = true;  // orientation == target: not turning
  double max_speed_rad_per_s = 0;
  std::string owner;
  // World coordinates, in the game's length unit; unset when the object was
  // created without one (look-at-point targets then fail).
  std::optional<math::Vec3> position;
  // The tick whose frame last carried a new orientation for the object.
  std::uint64_t last_changed_tick = 0;
};

// What create_object sends. Only object_id is required.
struct ObjectCreate {
  std::string object_id;
  math::Quat orientation = math::identity();  // initial orientation
  double max_speed_rad_per_s = 0;             // finite, >= 0; 0 holds still
  std::string owner;                          // free-form label, <= 128 bytes
  std::optional<math::Vec3> position;         // for look-at-point targets
};

// One page of a listing, for callers that page themselves.
template <typename T>
struct Page {
  std::vector<T> items;
  std::string next_page_token;  // empty on the last page
};

// What a frame contains (rotsync.v1.FrameKind).
enum class FrameKind {
  kUnspecified,  // never sent by a correct server
  kSnapshot,     // every requested object: the first frame of a stream
  kDelta,        // the objects whose orientation changed in this tick
  kCoalesced,    // everything changed since the last frame this subscriber
                 // received (it fell behind; frames in between were skipped)
};

// "snapshot", "delta", "coalesced", "unspecified".
const char* frame_kind_name(FrameKind kind) noexcept;

// An orientation as Euler angles, when the subscription asked for them.
struct EulerReading {
  std::string sequence;  // as requested, e.g. "YXZ" (intrinsic), "xyz"
  // first, second, third angle of the sequence, in DEGREES: first and third
  // in (-180, 180], second in [-90, 90] (Tait-Bryan) or [0, 180] (proper).
  math::Vec3 angles_deg{0, 0, 0};
  // The second angle is at its limit; the first carries the whole rotation
  // about the coinciding first and third axes, the third is 0.
  bool gimbal_lock = false;
};

// An object in a frame.
struct ObjectState {
  std::string object_id;
  math::Quat orientation = math::identity();  // at the frame's tick
  std::optional<EulerReading> euler;           // only if asked for
};

// An object's motion, as SEGMENTS frames carry it: at rest at
// `orientation`, or a turn the client evaluates at any tick with the
// server's closed form (rotsync.v1.SegmentsFrame): step k = tick - origin,
// slerp(start, target, k * fraction_per_step) until step `steps`, which
// lands exactly on `target`.
struct ObjectMotion {
  std::string object_id;
  bool turning = false;
  math::Quat orientation = math::identity();  // at rest: always; turning: at the frame's tick
  std::int64_t origin = 0;  // -1 for a turn started at tick 0
  math::Quat start = math::identity();
  math::Quat target = math::identity();  // with the sign the turn needs
  double fraction_per_step = 1;
  std::uint32_t steps = 1;
  // The orientation at `tick` (a whole tick, or between two for
  // rendering): unit.
  math::Quat orientation_at(double tick) const noexcept;
};

// How a subscription's frames travel (rotsync.v1.FrameEncoding).
enum class FrameEncoding { kProto, kCompact, kSegments };

// A room's state at one tick.
struct Frame {
  std::string room_id;
  // Deadline number since the room was created. Consecutive frames of a
  // healthy server differ by 1; a gap means skipped or coalesced ticks.
  std::uint64_t tick = 0;
  std::chrono::system_clock::time_point server_time;  // the tick's schedule
  FrameKind kind = FrameKind::kUnspecified;
  std::vector<ObjectState> objects;             // created or changed
  std::vector<std::string> removed_object_ids;  // deleted since last frame
  // COMPACT and SEGMENTS frames: the bits per component the server chose
  // (SEGMENTS: 32 for floats) and the bound it guarantees on every
  // orientation's error (SEGMENTS: at every tick); 0 for PROTO frames.
  int component_bits = 0;
  double max_error_deg = 0;
  FrameEncoding encoding = FrameEncoding::kProto;
  // SEGMENTS frames: the motions that changed (or keyframes); `objects`
  // then holds their orientations at this frame's tick. A motion holds
  // until a later frame replaces it or removes its object.
  std::vector<ObjectMotion> motions;
};


// A gRPC health check's answer (grpc.health.v1.HealthCheckResponse).
enum class HealthStatus { kUnknown, kServing, kNotServing, kServiceUnknown };

// "SERVING", "NOT_SERVING", "UNKNOWN", "SERVICE_UNKNOWN" (the proto's names).
const char* health_status_name(HealthStatus s) noexcept;

}  // namespace rotsync::client
