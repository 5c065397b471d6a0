#include "rotsync/wire/segments.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <numbers>

#include "rotsync/wire/protobuf_writer.h"

namespace rotsync::wire {
double segments_max_error_rad(int bits) noexcept {
  if (bits == kFloatComponentBits) return kFloatSegmentsErrorRad;
  // Endpoints s', t' within e (3D angle; e/2 as 4-vectors) of s, t, and the
  // same fraction x of both arcs. To first order the point moves along
  // the arc by at most (1 - x) e_s + x e_t <= e, and across it by the
  // Jacobi field of the great circle, (sin((1 - x) a) e_s + sin(x a) e_t) /
  // sin(a) <= e cos((x - 1/2) a) / cos(a / 2) <= sqrt(2) e for an arc a of
  // at most pi/2 as 4-vectors (a turn of at most 180 degrees): both shares
  // of one endpoint's error together, at most sqrt(2) e. The second-order
  // terms are below e^2 (tests/wire/segments_test.cc measures the whole
  // bound over random turns, 180-degree ones included).
  const double e = max_error_rad(bits);
  return std::numbers::sqrt2 * e + e * e + 1e-6;
}

std::optional<int> segments_bits_for(double max_error_deg) noexcept {
  if (!(max_error_deg > 0)) return std::nullopt;  // NaN too
  for (int bits = kMinComponentBits; bits <= kMaxComponentBits; ++bits) {
    if (segments_max_error_deg(bits) <= max_error_deg) return bits;
  }
  if (segments_max_error_deg(kFloatComponentBits) <= max_error_deg) return kFloatComponentBits;
  return std::nullopt;
}

double smallest_three_sign(const glm::quat& q) noexcept {
  // As put_orientation: the first of the largest magnitudes, x y z w order.
  const std::array<float, 4> c = {q.x, q.y, q.z, q.w};
  int largest = 0;
  for (int i = 1; i < 4; ++i) {
    if (std::abs(static_cast<double>(c[i])) > std::abs(static_cast<double>(c[largest]))) {
      largest = i;
    }
  }
  return c[largest] < 0 ? -1.0 : 1.0;
}

void put_segment_orientation(BitWriter& out, const glm::quat& q, int bits) {
  if (bits != kFloatComponentBits) {
    put_orientation(out, q, bits);
    return;
  }
  for (const float c : {q.x, q.y, q.z, q.w}) out.put(std::bit_cast<std::uint32_t>(c), 32);
}

std::optional<glm::dquat> get_segment_orientation(BitReader& in, int bits,
                                                  bool* not_a_rotation) {
  if (bits != kFloatComponentBits) return get_orientation(in, bits);
  std::array<double, 4> c{};
  for (double& v : c) {
    std::uint32_t u = 0;
    if (!in.get(32, u)) return std::nullopt;
    v = static_cast<double>(std::bit_cast<float>(u));
  }
  const double norm = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  // A hostile peer's zero or non-finite floats: the identity, never NaN.
  if (!(norm >= 1e-3) || !std::isfinite(norm)) {
    if (not_a_rotation != nullptr) *not_a_rotation = true;
    return glm::dquat(1, 0, 0, 0);
  }
  return glm::dquat(c[3] / norm, c[0] / norm, c[1] / norm, c[2] / norm);
}

glm::dquat turn_at_tick(const Turn& turn, double tick) noexcept {
  const double k = tick - static_cast<double>(turn.origin);
  if (!(k > 0)) return turn.start;  // NaN too
  if (k >= static_cast<double>(turn.steps)) return turn.target;
  const glm::dquat& s = turn.start;
  const glm::dquat& t = turn.target;
  const double x = std::min(1.0, k * turn.fraction);
  const double dot = std::clamp(s.x * t.x + s.y * t.y + s.z * t.z + s.w * t.w, -1.0, 1.0);
  const double a = std::acos(dot);
  glm::dquat q;
  if (a < 1e-6) {
    q = s + x * (t - s);
  } else {
    const double sa = std::sin(a);
    q = (std::sin((1 - x) * a) / sa) * s + (std::sin(x * a) / sa) * t;
  }
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return n > 0 ? q / n : t;
}

void put_turn_record(std::string& out, const TurnRecord& record) {
  put_varint(out, record.step_now);
  put_varint(out, (std::uint64_t{record.steps} << 1) | (record.negate ? 1u : 0u));
  const auto f = std::bit_cast<std::uint32_t>(record.fraction);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((f >> (8 * i)) & 0xff));
}

bool get_turn_record(std::string_view bytes, std::size_t& at, TurnRecord& record,
                     std::string* error) {
  const auto fail = [&](const char* why) {
    if (error != nullptr) *error = why;
    return false;
  };
  std::uint64_t step_now = 0, steps2 = 0;
  if (!get_varint(bytes, at, step_now)) return fail("truncated or over-long varint (step)");
  if (!get_varint(bytes, at, steps2)) return fail("truncated or over-long varint (steps)");
  const std::uint64_t steps = steps2 >> 1;
  if (steps == 0 || steps > 0x7fffffff) return fail("steps outside 1..2^31-1");
  if (bytes.size() - at < 4) return fail("truncated fraction");
  std::uint32_t f = 0;
  for (int i = 0; i < 4; ++i) {
    f |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
  }
  at += 4;
  const float fraction = std::bit_cast<float>(f);
  if (!std::isfinite(fraction) || !(fraction > 0)) return fail("fraction not finite and positive");
  record.step_now = step_now;
  record.steps = static_cast<std::uint32_t>(steps);
  record.negate = (steps2 & 1) != 0;
  record.fraction = fraction;
  return true;
}

}  // namespace rotsync::wire
