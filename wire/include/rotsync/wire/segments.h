// SEGMENTS frames' pieces (rotsync.v1.SegmentsFrame, whose comment in
// proto/rotsync/v1/rotsync.proto is the normative description): the error
// bound of a turn evaluated from quantised endpoints, orientations packed
// either as smallest-three or as floats, a turn's record, and the closed
// form a client evaluates. Shared by the server's encoder, the C++
// client's decoder and rotsync-load.
//
// Quaternions are (x, y, z, w) with w the scalar; angles in radians unless
// a name says degrees; ticks are room tick numbers.
//
// Pure functions and small value types; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <glm/ext/quaternion_double.hpp>
#include <glm/ext/quaternion_float.hpp>

#include "rotsync/wire/compact.h"

namespace rotsync::wire {

// component_bits of orientations sent as four floats.
inline constexpr int kFloatComponentBits = 32;
// The bound with float orientations: float storage and rounding of the
// fraction only (the server's own stepping is within 1e-6 rad of exact).
inline constexpr double kFloatSegmentsErrorRad = 1e-5;

// The largest angle between an orientation a client evaluates from a
// SEGMENTS frame at `bits` bits (4..16, or kFloatComponentBits) and the
// server's, at any tick: sqrt(2) times the endpoints' bound (max_error_rad),
// the worst case of a point between them (see segments.cc), plus the
// second-order term; kFloatSegmentsErrorRad for floats.
double segments_max_error_rad(int bits) noexcept;
inline double segments_max_error_deg(int bits) noexcept {
  return segments_max_error_rad(bits) * 57.295779513082320876798154814105;
}
// The fewest bits whose bound is at most `max_error_deg`: 4..16, or
// kFloatComponentBits when only floats can promise it; nullopt below the
// float bound (or for NaN, or <= 0).
std::optional<int> segments_bits_for(double max_error_deg) noexcept;

// The sign smallest-three gives q on the wire (+1 or -1: the one that makes
// its largest component positive, as put_orientation chooses it).
double smallest_three_sign(const glm::quat& q) noexcept;

// One orientation at `bits` (4..16: smallest-three, which loses the sign;
// kFloatComponentBits: four floats, sign kept). nullopt when the bytes run
// out; floats that are no rotation (non-finite, or of length below 1e-3,
// which no encoder writes) read as the identity, with *not_a_rotation set
// when it is given (a strict reader refuses the frame).
void put_segment_orientation(BitWriter& out, const glm::quat& q, int bits);
std::optional<glm::dquat> get_segment_orientation(BitReader& in, int bits,
                                                  bool* not_a_rotation = nullptr);

// A turn as a client evaluates it (SegmentsFrame): at tick T, step
// k = T - origin; `target` when k >= steps, slerp(start, target, k *
// fraction) when 0 <= k < steps, `start` before the origin. A turn started
// at a room's first tick, 0, has its origin at -1.
struct Turn {
  std::int64_t origin = 0;  // -1 for a turn started at tick 0
  glm::dquat start{1, 0, 0, 0};   // (w, x, y, z) as GLM orders its arguments
  glm::dquat target{1, 0, 0, 0};  // with the sign the turn needs
  double fraction = 1;            // of the arc per step, > 0
  std::uint32_t steps = 1;        // arrival step, >= 1
};
// The orientation of `turn` at `tick` (unit; as the proto's formula says),
// a whole tick or one between two (for rendering: k need not be whole).
glm::dquat turn_at_tick(const Turn& turn, double tick) noexcept;

// A turn's record in SegmentsFrame.turns: varint k0 (the turn's step at
// the frame's tick), varint 2 steps + negate, fixed32 fraction.
struct TurnRecord {
  std::uint64_t step_now = 0;  // k0
  std::uint32_t steps = 1;
  bool negate = false;
  float fraction = 1;
};
void put_turn_record(std::string& out, const TurnRecord& record);
// Reads one record at `at` (advanced); false with a reason in *error for a
// truncated or over-long varint, steps of 0 or beyond 2^31 - 1, or a
// fraction that is not finite and positive.
bool get_turn_record(std::string_view bytes, std::size_t& at, TurnRecord& record,
                     std::string* error);

}  // namespace rotsync::wire
