#include "cli/args.h"

#include <array>
#include <charconv>
#include <system_error>

#include "cli/run.h"
#include "rotsync/math/validate.h"

namespace rotsync::cli {
namespace {

constexpr std::array<std::string_view, 3> kXyz = {"x", "y", "z"};
constexpr std::array<std::string_view, 4> kXyzw = {"x", "y", "z", "w"};

std::string quoted(const std::string& word) { return "'" + word + "'"; }

std::string what_of(std::string_view component) {
  return component.empty() ? std::string()
                           : " (" + std::string(component) + ")";
}

}  // namespace

std::string join_words(std::span<const std::string> words) {
  std::string s;
  for (const std::string& w : words) {
    if (!s.empty()) s += ' ';
    s += w;
  }
  return s;
}

double parse_number(const std::string& word, std::string_view field,
                    std::string_view component) {
  // from_chars takes no leading '+'; people write "+1" for a signed value.
  const char* begin = word.data();
  const char* const end = word.data() + word.size();
  if (word.size() > 1 && word[0] == '+' && word[1] != '-') ++begin;
  double value = 0;
  const auto [ptr, ec] =
      std::from_chars(begin, end, value, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    throw UsageError(std::string(field), quoted(word) + what_of(component) +
                                             " is out of the range of a "
                                             "double-precision number");
  }
  if (ec != std::errc() || ptr != end || word.empty()) {
    throw UsageError(std::string(field),
                     quoted(word) + what_of(component) + " is not a number");
  }
  return value;
}

std::uint64_t parse_count(const std::string& word, std::string_view field,
                          std::uint64_t max) {
  std::uint64_t value = 0;
  const char* const end = word.data() + word.size();
  const auto [ptr, ec] = std::from_chars(word.data(), end, value);
  if (ec != std::errc() || ptr != end || word.empty() || value > max) {
    throw UsageError(std::string(field), "must be a whole number from 0 to " +
                                             std::to_string(max) + ", got " +
                                             quoted(word));
  }
  return value;
}

void require_count(std::span<const std::string> words, std::string_view field,
                   std::span<const std::string_view> names) {
  if (words.size() != names.size()) {
    std::string expected;
    for (std::string_view n : names) {
      if (!expected.empty()) expected += ' ';
      expected += n;
    }
    throw UsageError(std::string(field),
                     "expected " + std::to_string(names.size()) + " values (" +
                         expected + "), got " + std::to_string(words.size()) +
                         (words.empty() ? "" : ": " + join_words(words)));
  }
}

std::vector<double> parse_numbers(std::span<const std::string> words,
                                  std::string_view field,
                                  std::span<const std::string_view> names) {
  require_count(words, field, names);
  std::vector<double> values;
  values.reserve(words.size());
  for (std::size_t i = 0; i < words.size(); ++i) {
    values.push_back(parse_number(words[i], field, names[i]));
  }
  return values;
}

math::Vec3 parse_point(std::span<const std::string> words,
                       std::string_view field) {
  const auto v = parse_numbers(words, field, kXyz);
  return value_or_throw(
      math::check_finite(math::Vec3(v[0], v[1], v[2]), field));
}

math::Vec3 parse_direction(std::span<const std::string> words,
                           std::string_view field) {
  const auto v = parse_numbers(words, field, kXyz);
  return value_or_throw(
      math::check_direction(math::Vec3(v[0], v[1], v[2]), field));
}

math::Quat parse_quat(std::span<const std::string> words,
                      std::string_view field) {
  const auto v = parse_numbers(words, field, kXyzw);
  return math::quat_xyzw(v[0], v[1], v[2], v[3]);
}

math::Quat parse_unit_quat(std::span<const std::string> words,
                           std::string_view field) {
  return value_or_throw(math::check_unit_quat(parse_quat(words, field), field));
}

}  // namespace rotsync::cli
