#include "server/auth/text.h"

#include <cstdint>

namespace rotsync::auth {
namespace {

bool is_control(char32_t c) {
  return c < 0x20 || c == 0x7F || (c >= 0x80 && c <= 0x9F);
}

// The length of the UTF-8 character starting at s[i] and its code point,
// or 0 when the bytes there are not a valid character (RFC 3629 table).
std::size_t decode_one(std::string_view s, std::size_t i, char32_t& cp) {
  const auto byte = [&](std::size_t k) -> unsigned {
    return static_cast<unsigned char>(s[k]);
  };
  const unsigned b0 = byte(i);
  std::size_t len;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (b0 < 0x80) {
    cp = b0;
    return 1;
  } else if (b0 >= 0xC2 && b0 <= 0xDF) {
    len = 2;
    cp = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    len = 3;
    cp = b0 & 0x0F;
    if (b0 == 0xE0) lo = 0xA0;  // overlong
    if (b0 == 0xED) hi = 0x9F;  // surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    len = 4;
    cp = b0 & 0x07;
    if (b0 == 0xF0) lo = 0x90;  // overlong
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const unsigned b = byte(i + k);
    if (b < (k == 1 ? lo : 0x80u) || b > (k == 1 ? hi : 0xBFu)) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  return len;
}

void append_hex(std::string& out, unsigned char b) {
  constexpr char kDigits[] = "0123456789abcdef";
  out += "\\x";
  out += kDigits[b >> 4];
  out += kDigits[b & 15];
}

}  // namespace

std::string id_problem(std::string_view value, std::size_t max_bytes) {
  if (value.empty()) return "must not be empty";
  if (value.size() > max_bytes) {
    return "is " + std::to_string(value.size()) + " bytes; the maximum is " +
           std::to_string(max_bytes);
  }
  for (std::size_t i = 0; i < value.size();) {
    char32_t cp = 0;
    const std::size_t len = decode_one(value, i, cp);
    if (len == 0) return "must be valid UTF-8";
    if (is_control(cp)) return "must not contain control characters";
    i += len;
  }
  return {};
}

std::string quote(std::string_view value, std::size_t max_bytes) {
  std::string out = "'";
  std::size_t i = 0;
  while (i < value.size()) {
    char32_t cp = 0;
    const std::size_t len = decode_one(value, i, cp);
    const std::size_t take = len == 0 ? 1 : len;
    if (i + take > max_bytes) break;
    if (len == 0 || is_control(cp)) {
      for (std::size_t k = 0; k < take; ++k) {
        append_hex(out, static_cast<unsigned char>(value[i + k]));
      }
    } else if (cp == '\\' || cp == '\'') {
      out += '\\';
      out += static_cast<char>(cp);
    } else {
      out.append(value.substr(i, take));
    }
    i += take;
  }
  out += '\'';
  if (i < value.size()) out += "...";
  return out;
}

}  // namespace rotsync::auth
