// The few pieces of protobuf's wire format that rotsync's encoders write by hand
// (and the varints its decoders read)
// (https://protobuf.dev/programming-guides/encoding/): varints, tags,
// little-endian fixed-width numbers, length-delimited fields.
//
// Pure functions appending to a std::string; thread-safe.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace rotsync::wire {

static_assert(std::endian::native == std::endian::little,
              "fixed-width fields are copied as they are in memory");

enum WireType : std::uint32_t { kVarint = 0, kFixed64 = 1, kLengthDelimited = 2, kFixed32 = 5 };

constexpr std::size_t varint_size(std::uint64_t v) noexcept {
  std::size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

inline void put_varint(std::string& out, std::uint64_t v) {
  char buf[10];
  std::size_t n = 0;
  while (v >= 0x80) {
    buf[n++] = static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  buf[n++] = static_cast<char>(v);
  out.append(buf, n);
}

// Writes v at p, which has room for varint_size(v) bytes; returns the end.
// Reads a varint at `at` (advanced past it); false when the bytes end
// first or it runs past 10 bytes.
inline bool get_varint(std::string_view bytes, std::size_t& at, std::uint64_t& v) noexcept {
  v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (at == bytes.size()) return false;
    const auto b = static_cast<unsigned char>(bytes[at++]);
    v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
    if ((b & 0x80) == 0) return true;
  }
  return false;
}

inline char* put_varint_raw(char* p, std::uint64_t v) noexcept {
  while (v >= 0x80) {
    *p++ = static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  *p++ = static_cast<char>(v);
  return p;
}

// Field numbers here are below 16: a tag is one byte.
constexpr char tag(std::uint32_t field, WireType type) noexcept {
  return static_cast<char>((field << 3) | type);
}

inline void put_fixed64(std::string& out, std::uint32_t field, double v) {
  char buf[9];
  buf[0] = tag(field, kFixed64);
  std::memcpy(buf + 1, &v, 8);
  out.append(buf, 9);
}

inline void put_varint_field(std::string& out, std::uint32_t field, std::uint64_t v) {
  out.push_back(tag(field, kVarint));
  put_varint(out, v);
}

inline void put_bytes(std::string& out, std::uint32_t field, std::string_view bytes) {
  out.push_back(tag(field, kLengthDelimited));
  put_varint(out, bytes.size());
  out.append(bytes.data(), bytes.size());
}

// proto3 omits a scalar field whose value is its default; for floating point
// protobuf compares the bits, so -0.0 is written and +0.0 is not.
inline bool is_default(float v) noexcept { return std::bit_cast<std::uint32_t>(v) == 0; }
inline bool is_default(double v) noexcept { return std::bit_cast<std::uint64_t>(v) == 0; }

}  // namespace rotsync::wire
