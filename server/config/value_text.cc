#include "server/config/value_text.h"

#include <array>
#include <charconv>
#include <limits>
#include <system_error>

namespace rotsync::config {
namespace {

bool all_digits(std::string_view s) {
  if (s.empty()) return false;
  for (const char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

struct Unit {
  std::string_view name;
  std::int64_t ms;
};

// Longest name first where one is a prefix of another ("ms" before "m").
constexpr std::array<Unit, 5> kUnits{{{"ms", 1},
                                      {"s", 1000},
                                      {"m", 60'000},
                                      {"h", 3'600'000},
                                      {"d", 86'400'000}}};

}  // namespace

std::string read_whole(std::string_view text, std::uint64_t& out) {
  // Digits only: from_chars alone would take "-1" for an unsigned type's
  // error and CLI11/strtoul would read "010" as 8 and "-1" as 2^64-1.
  if (!all_digits(text)) return "not a whole number (decimal digits only)";
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  // Saturated rather than refused, so the caller's range check words it.
  if (ec == std::errc::result_out_of_range) out = std::numeric_limits<std::uint64_t>::max();
  return "";
}

std::string whole_text(std::uint64_t value) { return std::to_string(value); }

std::string read_real(std::string_view text, double& out) {
  // from_chars takes no "+" and no leading spaces, and no hex without a
  // format flag: the same numbers on every route.
  if (text.empty()) return "not a number";
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(text.data(), last, out);
  if (ec != std::errc() || end != last) return "not a number";
  return "";
}

std::string real_text(double value) {
  // Positional when that is short (200000, not the shorter 2e+05), else the
  // shortest form; both read back exactly.
  char buf[32];
  if (const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value,
                                           std::chars_format::fixed);
      ec == std::errc()) {
    return std::string(buf, end);
  }
  char wide[64];
  const auto [end, ec] = std::to_chars(wide, wide + sizeof wide, value);
  return ec == std::errc() ? std::string(wide, end) : std::to_string(value);
}

std::string read_bool(std::string_view text, bool& out) {
  if (text == "true" || text == "1") {
    out = true;
  } else if (text == "false" || text == "0") {
    out = false;
  } else {
    return "not true or false (nor 1 or 0)";
  }
  return "";
}

std::string bool_text(bool value) { return value ? "true" : "false"; }

std::string read_duration(std::string_view text, bool bare_zero,
                          std::chrono::milliseconds& out) {
  std::size_t digits = 0;
  while (digits < text.size() && text[digits] >= '0' && text[digits] <= '9') ++digits;
  const std::string_view number = text.substr(0, digits);
  const std::string_view unit_name = text.substr(digits);
  if (number.empty()) {
    return "not a duration (a whole number and a unit: ms, s, m, h or d; e.g. 30s)";
  }
  std::uint64_t n = 0;
  read_whole(number, n);  // digits only, so read (saturated when huge)
  if (unit_name.empty()) {
    if (n == 0 && bare_zero) {
      out = std::chrono::milliseconds(0);
      return "";
    }
    return "a duration needs a unit (ms, s, m, h or d), e.g. " + std::string(number) + "s";
  }
  for (const Unit& unit : kUnits) {
    if (unit_name != unit.name) continue;
    const auto limit = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() /
                                                  unit.ms);
    if (n > limit) return "too long a duration";
    out = std::chrono::milliseconds(static_cast<std::int64_t>(n) * unit.ms);
    return "";
  }
  if (unit_name.front() == '.') return "not a whole number of units (1.5s is 1500ms)";
  return "unknown unit '" + std::string(unit_name) + "' (ms, s, m, h or d)";
}

std::string duration_text(std::chrono::milliseconds value, bool bare_zero) {
  const std::int64_t ms = value.count();
  if (ms == 0) return bare_zero ? "0" : "0s";
  if (ms < 0) return std::to_string(ms) + "ms";
  for (auto unit = kUnits.rbegin(); unit != kUnits.rend(); ++unit) {
    if (unit->name == "d" && ms < 2 * unit->ms) continue;
    if (ms % unit->ms == 0) return std::to_string(ms / unit->ms) + std::string(unit->name);
  }
  return std::to_string(ms) + "ms";  // not reached: every count is whole ms
}

std::string read_list(std::string_view text, std::vector<std::string>& out) {
  std::vector<std::string> values;
  if (!text.empty()) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = text.find(',', start);
      const std::string_view entry = text.substr(start, comma - start);
      // An empty entry is likelier a slip ("a,,b", a trailing comma) than a
      // wish for an empty name; refusing it keeps the form reversible.
      if (entry.empty()) {
        return "an empty entry (entries are separated by single commas; \"\" is no entries)";
      }
      values.emplace_back(entry);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  }
  out = std::move(values);
  return "";
}

std::string list_text(const std::vector<std::string>& values) {
  std::string text;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) text += ',';
    text += values[i];
  }
  return text;
}

std::string list_problem(const std::vector<std::string>& values) {
  for (const std::string& v : values) {
    if (v.empty()) return "has an empty entry";
    if (v.find(',') != std::string::npos) return "has an entry with a comma ('" + v + "')";
  }
  return "";
}

}  // namespace rotsync::config
