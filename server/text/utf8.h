// Strict UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing above
// U+10FFFF; the set protobuf and every other language accept) and the
// control characters the API's ids exclude: what the codec's id checks and
// the auth library's token claims both read text with.
//
// Pure functions; thread-safe. No dependencies: the lowest layer.
#pragma once

#include <cstddef>
#include <string_view>

namespace rotsync::text {

// The length of the UTF-8 character starting at s[i] (i < s.size()), with
// its code point in `cp`; 0 when the bytes there are not a valid character,
// and then, when `bad` is given, the offset of the first byte that breaks
// it (s.size() when it is cut off at the end).
std::size_t decode_utf8(std::string_view s, std::size_t i, char32_t& cp,
                        std::size_t* bad = nullptr) noexcept;

// C0 (U+0000..U+001F), DEL and C1 (U+0080..U+009F): they break logs,
// terminals and the text formats other languages print.
constexpr bool is_control(char32_t c) noexcept {
  return c < 0x20 || c == 0x7F || (c >= 0x80 && c <= 0x9F);
}

}  // namespace rotsync::text
