#include "server/codec/ids.h"

#include <cstddef>
#include <cstdio>
#include <string>

#include <absl/strings/escaping.h>

#include "server/text/utf8.h"

namespace rotsync::codec {
namespace {

constexpr std::size_t kOk = static_cast<std::size_t>(-1);

struct Utf8Scan {
  std::size_t bad_byte = kOk;      // offset of the first byte that is not UTF-8
  std::size_t control_at = kOk;    // offset of the first control character
  char32_t control = 0;
};

// Strict UTF-8 (server/text/utf8.h) and the first control character.
Utf8Scan scan(std::string_view s) {
  Utf8Scan r;
  std::size_t i = 0;
  while (i < s.size()) {
    char32_t cp = 0;
    std::size_t bad = 0;
    const std::size_t len = text::decode_utf8(s, i, cp, &bad);
    if (len == 0) {
      r.bad_byte = bad;
      return r;
    }
    if (r.control_at == kOk && text::is_control(cp)) {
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
