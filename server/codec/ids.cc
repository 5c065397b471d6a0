#include "server/codec/ids.h"

#include <cstddef>
#include <cstdio>
#include <string>

#include <absl/strings/escaping.h>

namespace rotsync::codec {
namespace {

constexpr std::size_t kOk = static_cast<std::size_t>(-1);

struct Utf8Scan {
  std::size_t bad_byte = kOk;      // offset of the first byte that is not UTF-8
  std::size_t control_at = kOk;    // offset of the first control character
  char32_t control = 0;
};

bool is_control(char32_t c) {
  return c < 0x20 || c == 0x7F || (c >= 0x80 && c <= 0x9F);
}

// Strict UTF-8 (RFC 3629): no overlong forms, no surrogates, nothing above
// U+10FFFF; the same set protobuf and every other language accept.
Utf8Scan scan(std::string_view s) {
  Utf8Scan r;
  std::size_t i = 0;
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  while (i < s.size()) {
    const unsigned b0 = byte(i);
    std::size_t len;
    char32_t cp;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (b0 < 0x80) {
      len = 1;
      cp = b0;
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
      r.bad_byte = i;
      return r;
    }
    for (std::size_t k = 1; k < len; ++k) {
      if (i + k >= s.size()) {
        r.bad_byte = i + k;
        return r;
      }
      const unsigned b = byte(i + k);
      const unsigned min = k == 1 ? lo : 0x80u;
      const unsigned max = k == 1 ? hi : 0xBFu;
      if (b < min || b > max) {
        r.bad_byte = i + k;
        return r;
      }
      cp = (cp << 6) | (b & 0x3F);
    }
    if (r.control_at == kOk && is_control(cp)) {
      r.control_at = i;
      r.control = cp;
    }
    i += len;
  }
  return r;
}

std::string quoted(std::string_view s) {
  return "\"" + absl::CHexEscape(absl::string_view(s.data(), s.size())) + "\"";
}

std::string hex(unsigned value, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%0*X", digits, value);
  return buf;
}

absl::Status bad_utf8(std::string_view value, const FieldPath& field, std::size_t at) {
  const unsigned b = static_cast<unsigned char>(at < value.size() ? value[at] : 0);
  const std::string what = at < value.size()
                               ? "byte 0x" + hex(b, 2) + " at offset " + std::to_string(at)
                               : "a character cut off at the end";
  // A request may carry megabytes in one field: show the bytes around the
  // bad one, not all of them.
  constexpr std::size_t kShown = 64;
  std::string shown;
  if (value.size() <= kShown) {
    shown = quoted(value);
  } else {
    const std::size_t from = at > kShown / 2 ? at - kShown / 2 : 0;
    shown = (from > 0 ? "..." : "") + quoted(value.substr(from, kShown)) +
            (from + kShown < value.size() ? "..." : "");
  }
  return invalid_argument(field, "must be valid UTF-8, got " + shown + " (" + what + ")");
}

absl::Status check(std::string_view value, const FieldPath& field,
                   std::uint32_t max_bytes, bool allow_empty) {
  if (value.empty()) {
    if (allow_empty) return absl::OkStatus();
    return invalid_argument(field, "must not be empty");
  }
  if (value.size() > max_bytes) {
    return invalid_argument(field, "is " + std::to_string(value.size()) +
                                       " bytes; the maximum is " +
                                       std::to_string(max_bytes));
  }
  const Utf8Scan r = scan(value);
  if (r.bad_byte != kOk) return bad_utf8(value, field, r.bad_byte);
  if (r.control_at != kOk) {
    return invalid_argument(
        field, "must not contain control characters, got " + quoted(value) +
                   " (U+" + hex(static_cast<unsigned>(r.control), 4) +
                   " at byte " + std::to_string(r.control_at) + ")");
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status check_id(std::string_view value, const FieldPath& field,
                      std::uint32_t max_bytes) {
  return check(value, field, max_bytes, false);
}

absl::Status check_label(std::string_view value, const FieldPath& field,
                         std::uint32_t max_bytes) {
  return check(value, field, max_bytes, true);
}

absl::Status check_utf8(std::string_view value, const FieldPath& field) {
  const Utf8Scan r = scan(value);
  if (r.bad_byte != kOk) return bad_utf8(value, field, r.bad_byte);
  return absl::OkStatus();
}

}  // namespace rotsync::codec
