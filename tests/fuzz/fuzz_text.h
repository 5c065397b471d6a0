// Text checks shared by the fuzz targets' invariants.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace rotsync::fuzz {

// Whether `s` is strict UTF-8 (RFC 3629) without control characters:
// text that is safe in a log line or a client's error message, whatever
// bytes the input held. Strict: no C0, DEL or C1 (what the API's id rule
// calls control characters). Otherwise (c0_only): no C0, so one line
// without terminal escapes.
inline bool printable_utf8(std::string_view s, bool c0_only = false) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (b < 0x20 || (b == 0x7f && !c0_only)) return false;
    if (b < 0x80) {
      ++i;
      continue;
    }
    std::size_t n = 0;
    std::uint32_t cp = 0;
    unsigned lo = 0x80, hi = 0xBF;
    if (b >= 0xC2 && b <= 0xDF) {
      n = 2, cp = b & 0x1Fu;
    } else if (b >= 0xE0 && b <= 0xEF) {
      n = 3, cp = b & 0x0Fu;
      if (b == 0xE0) lo = 0xA0;
      if (b == 0xED) hi = 0x9F;
    } else if (b >= 0xF0 && b <= 0xF4) {
      n = 4, cp = b & 0x07u;
      if (b == 0xF0) lo = 0x90;
      if (b == 0xF4) hi = 0x8F;
    } else {
      return false;
    }
    if (i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if (c < (k == 1 ? lo : 0x80u) || c > (k == 1 ? hi : 0xBFu)) return false;
      cp = (cp << 6) | (c & 0x3Fu);
    }
    if (!c0_only && cp >= 0x80 && cp <= 0x9F) return false;
    i += n;
  }
  return true;
}

}  // namespace rotsync::fuzz
