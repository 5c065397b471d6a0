// COMPACT frames' pieces (rotsync.v1.CompactFrame, whose comment in
// proto/rotsync/v1/rotsync.proto is the normative description): the
// smallest-three quantisation of orientations and its error bound, the
// bit packing, and index lists. Shared by the server's encoder, the C++
// client's decoder and rotsync-load.
//
// Quaternions are (x, y, z, w) with w the scalar, as everywhere in rotsync.
// Angles in radians unless a name says degrees.
//
// Pure functions and small value types; thread-safe (one object per thread).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/ext/quaternion_double.hpp>
#include <glm/ext/quaternion_float.hpp>

namespace rotsync::wire {

// Bits per quantised component.
inline constexpr int kMinComponentBits = 4;
inline constexpr int kMaxComponentBits = 16;
// The default precision of a COMPACT subscription.
inline constexpr double kDefaultMaxErrorDeg = 0.3;

// The largest angle between a unit quaternion and its decoded smallest-three
// form at `bits` bits per component, proven for the worst case (see
// compact.cc), with 1e-6 rad to spare for float rounding. Precondition:
// bits in [kMinComponentBits, kMaxComponentBits].
double max_error_rad(int bits) noexcept;
inline double max_error_deg(int bits) noexcept {
  return max_error_rad(bits) * 57.295779513082320876798154814105;
}
// The fewest bits whose bound is at most `max_error_deg` (more than the
// 4-bit bound: 4); nullopt when even 16 bits cannot promise it.
std::optional<int> component_bits_for(double max_error_deg) noexcept;
// Bits one packed orientation takes: 2 + 3 x bits.
constexpr int orientation_bits(int bits) noexcept { return 2 + 3 * bits; }

// Appends values of up to 32 bits, least significant bit first, to a byte
// string (the last byte padded with zeros at finish()).
class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void put(std::uint32_t value, int bits);
  void finish();  // flushes the partial byte; call once, after the last put()

 private:
  std::string& out_;
  std::uint64_t acc_ = 0;
  int used_ = 0;
};

// Reads what BitWriter wrote; false once the bytes run out.
class BitReader {
 public:
  explicit BitReader(std::string_view bytes) : bytes_(bytes) {}
  bool get(int bits, std::uint32_t& value);

 private:
  std::string_view bytes_;
  std::size_t next_ = 0;  // the next byte to load
  std::uint64_t acc_ = 0;
  int held_ = 0;
};

// One orientation, smallest-three at `bits` bits per component. `q` should
// be unit (the server's orientations are, to float precision).
void put_orientation(BitWriter& out, const glm::quat& q, int bits);
// The decoded unit quaternion; nullopt when the bytes run out.
std::optional<glm::dquat> get_orientation(BitReader& in, int bits);

// An index list (strictly increasing indexes as (gap, extra) varint pairs).
class IndexListWriter {
 public:
  explicit IndexListWriter(std::string& out) : out_(out) {}
  // Precondition: greater than the previous index added.
  void add(std::uint32_t index);
  void finish();  // writes the last run; call once, after the last add()

 private:
  std::string& out_;
  std::uint64_t end_ = 0;        // the end of the last run written
  std::uint64_t run_start_ = 0;  // the run being built
  std::uint64_t run_size_ = 0;   // 0: none yet
};

// Decodes an index list into `out` (cleared first). Refuses (false, with a
// reason in *error) a truncated or over-long varint, an index beyond
// 2^32 - 1, and lists of more than `max_indexes` indexes (a bound against
// a hostile peer's run lengths).
bool read_index_list(std::string_view bytes, std::size_t max_indexes,
                     std::vector<std::uint32_t>& out, std::string* error);

}  // namespace rotsync::wire
