// Text checks shared by the fuzz targets' invariants.
#pragma once

#include <cstddef>
#include <string_view>

#include "server/text/utf8.h"

namespace rotsync::fuzz {

// Whether `s` is strict UTF-8 (RFC 3629) without control characters:
// text that is safe in a log line or a client's error message, whatever
// bytes the input held. Strict: no C0, DEL or C1 (what the API's id rule
// calls control characters). Otherwise (c0_only): no C0, so one line
// without terminal escapes.
inline bool printable_utf8(std::string_view s, bool c0_only = false) {
  for (std::size_t i = 0; i < s.size();) {
    char32_t cp = 0;
    const std::size_t n = text::decode_utf8(s, i, cp);
    if (n == 0) return false;
    if (c0_only ? cp < 0x20 : text::is_control(cp)) return false;
    i += n;
  }
  return true;
}

}  // namespace rotsync::fuzz
