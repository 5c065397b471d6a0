#include "rotsync/wire/compact.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "rotsync/wire/protobuf_writer.h"

namespace rotsync::wire {
namespace {

constexpr double kSqrt2 = 1.4142135623730950488;
constexpr double kSqrt3 = 1.7320508075688772935;
constexpr double kDegPerRad = 57.295779513082320876798154814105;

constexpr std::uint32_t max_code(int bits) { return (std::uint32_t{1} << bits) - 1; }

}  // namespace

double max_error_rad(int bits) noexcept {
  assert(bits >= kMinComponentBits && bits <= kMaxComponentBits);
  // Let q = (a, w): a the three components sent, w the largest (>= 1/2,
  // made positive), |a|^2 = 1 - w^2. Each decoded a'_i is within e (half a
  // step) of a_i, and w' = sqrt(1 - |a'|^2). Then
  //   |w - w'| = |2 a.d + |d|^2| / (w + w')   (d = a' - a, |d_i| <= e)
  //           <= (2 sqrt(3) e |a| + 3 e^2) / (w + sqrt(1 - (|a| + sqrt(3) e)^2)),
  // largest at the smallest w, 1/2 (|a| = sqrt(3)/2): (3e + 3e^2) / den.
  // |q - q'|^2 = |d|^2 + (w - w')^2 <= 3e^2 + that^2, and the angle between
  // unit quaternions at distance c is 4 asin(c / 2).
  const double e = 1.0 / (kSqrt2 * static_cast<double>(max_code(bits)));
  const double reach = kSqrt3 / 2 + kSqrt3 * e;
  const double den = 0.5 + std::sqrt(std::max(0.0, 1.0 - reach * reach));
  const double dw = (3 * e + 3 * e * e) / den;
  return 4 * std::asin(std::sqrt(3 * e * e + dw * dw) / 2) + 1e-6;
}

std::optional<int> component_bits_for(double max_error_deg) noexcept {
  if (!(max_error_deg > 0)) return std::nullopt;  // NaN too
  for (int bits = kMinComponentBits; bits <= kMaxComponentBits; ++bits) {
    if (max_error_rad(bits) * kDegPerRad <= max_error_deg) return bits;
  }
  return std::nullopt;
}

void BitWriter::put(std::uint32_t value, int bits) {
  assert(bits >= 0 && bits <= 32);
  acc_ |= static_cast<std::uint64_t>(value & ((std::uint64_t{1} << bits) - 1)) << used_;
  used_ += bits;
  while (used_ >= 8) {
    out_.push_back(static_cast<char>(acc_ & 0xff));
    acc_ >>= 8;
    used_ -= 8;
  }
}

void BitWriter::finish() {
  if (used_ > 0) out_.push_back(static_cast<char>(acc_ & 0xff));
  acc_ = 0;
  used_ = 0;
}

bool BitReader::get(int bits, std::uint32_t& value) {
  assert(bits >= 0 && bits <= 32);
  while (held_ < bits) {
    if (next_ == bytes_.size()) return false;
    acc_ |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[next_++])) << held_;
    held_ += 8;
  }
  value = static_cast<std::uint32_t>(acc_ & ((std::uint64_t{1} << bits) - 1));
  acc_ >>= bits;
  held_ -= bits;
  return true;
}

void put_orientation(BitWriter& out, const glm::quat& q, int bits) {
  const std::array<double, 4> c = {static_cast<double>(q.x), static_cast<double>(q.y),
                                   static_cast<double>(q.z), static_cast<double>(q.w)};
  int largest = 0;
  for (int i = 1; i < 4; ++i) {
    if (std::abs(c[i]) > std::abs(c[largest])) largest = i;
  }
  // q and -q are the same rotation: send the one whose largest is positive.
  const double sign = c[largest] < 0 ? -1.0 : 1.0;
  const std::uint32_t m = max_code(bits);
  out.put(static_cast<std::uint32_t>(largest), 2);
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const double unit = (sign * c[i] * kSqrt2 + 1) / 2;  // in [0, 1]
    const double n = std::clamp(std::nearbyint(unit * m), 0.0, static_cast<double>(m));
    out.put(static_cast<std::uint32_t>(n), bits);
  }
}

std::optional<glm::dquat> get_orientation(BitReader& in, int bits) {
  std::uint32_t largest = 0;
  if (!in.get(2, largest)) return std::nullopt;
  const double m = max_code(bits);
  std::array<double, 4> c{};
  double sum = 0;
  for (std::uint32_t i = 0; i < 4; ++i) {
    if (i == largest) continue;
    std::uint32_t n = 0;
    if (!in.get(bits, n)) return std::nullopt;
    c[i] = (2 * n / m - 1) / kSqrt2;
    sum += c[i] * c[i];
  }
  c[largest] = std::sqrt(std::max(0.0, 1 - sum));
  // Codes the encoder never makes (three components summing past 1) still
  // decode to a unit quaternion.
  const double norm = std::sqrt(sum + c[largest] * c[largest]);
  return glm::dquat(c[3] / norm, c[0] / norm, c[1] / norm, c[2] / norm);  // (w, x, y, z)
}

void IndexListWriter::add(std::uint32_t index) {
  if (run_size_ > 0 && index == run_start_ + run_size_) {
    ++run_size_;
    return;
  }
  assert(run_size_ == 0 || index > run_start_ + run_size_);
  if (run_size_ > 0) {
    put_varint(out_, run_start_ - end_);
    put_varint(out_, run_size_ - 1);
    end_ = run_start_ + run_size_;
  }
  run_start_ = index;
  run_size_ = 1;
}

void IndexListWriter::finish() {
  if (run_size_ == 0) return;
  put_varint(out_, run_start_ - end_);
  put_varint(out_, run_size_ - 1);
  end_ = run_start_ + run_size_;
  run_size_ = 0;
}

bool read_index_list(std::string_view bytes, std::size_t max_indexes,
                     std::vector<std::uint32_t>& out, std::string* error) {
  out.clear();
  const auto fail = [&](std::string why) {
    if (error != nullptr) *error = std::move(why);
    return false;
  };
  std::size_t at = 0;
  std::uint64_t end = 0;
  while (at < bytes.size()) {
    std::uint64_t gap = 0, extra = 0;
    if (!get_varint(bytes, at, gap)) return fail("truncated or over-long varint (gap)");
    if (!get_varint(bytes, at, extra)) return fail("truncated or over-long varint (run)");
    constexpr std::uint64_t kLimit = std::uint64_t{1} << 32;
    if (gap >= kLimit || extra >= kLimit || end + gap + extra >= kLimit) {
      return fail("index beyond 2^32 - 1");
    }
    if (extra >= max_indexes - std::min(max_indexes, out.size())) {
      return fail("more than " + std::to_string(max_indexes) + " indexes");
    }
    const std::uint64_t first = end + gap;
    for (std::uint64_t i = 0; i <= extra; ++i) out.push_back(static_cast<std::uint32_t>(first + i));
    end = first + extra + 1;
  }
  return true;
}

}  // namespace rotsync::wire
