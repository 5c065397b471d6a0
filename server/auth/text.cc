#include "server/auth/text.h"

#include "server/text/utf8.h"

#include <cstdint>

namespace rotsync::auth {
namespace {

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
    const std::size_t len = text::decode_utf8(value, i, cp);
    if (len == 0) return "must be valid UTF-8";
    if (text::is_control(cp)) return "must not contain control characters";
    i += len;
  }
  return {};
}

std::string quote(std::string_view value, std::size_t max_bytes) {
  std::string out = "'";
  std::size_t i = 0;
  while (i < value.size()) {
    char32_t cp = 0;
    const std::size_t len = text::decode_utf8(value, i, cp);
    const std::size_t take = len == 0 ? 1 : len;
    if (i + take > max_bytes) break;
    if (len == 0 || text::is_control(cp)) {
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
