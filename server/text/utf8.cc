#include "server/text/utf8.h"

namespace rotsync::text {

std::size_t decode_utf8(std::string_view s, std::size_t i, char32_t& cp,
                        std::size_t* bad) noexcept {
  const auto fail = [&](std::size_t at) -> std::size_t {
    if (bad) *bad = at;
    return 0;
  };
  const auto byte = [&](std::size_t k) -> unsigned { return static_cast<unsigned char>(s[k]); };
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
    return fail(i);
  }
  for (std::size_t k = 1; k < len; ++k) {
    if (i + k >= s.size()) return fail(s.size());
    const unsigned b = byte(i + k);
    if (b < (k == 1 ? lo : 0x80u) || b > (k == 1 ? hi : 0xBFu)) return fail(i + k);
    cp = (cp << 6) | (b & 0x3F);
  }
  return len;
}

}  // namespace rotsync::text
