// The text forms of setting values: what a flag, an environment variable
// or (after the TOML reader's conversion) a config-file value holds, what
// Setting::set() reads and Setting::get() writes back. One form per kind,
// whichever route the text came by.
//
//   whole     decimal digits only: "1000" ("010" is ten; no sign, no spaces)
//   real      a decimal or exponent-form number: "60", "59.94", "1.2e2"
//   bool      "true", "false", "1", "0"
//   duration  a whole number and a unit, no space: "1500ms", "30s", "5m",
//             "24h", "7d"; "0" alone where 0 means off
//   list      entries separated by single commas, nothing trimmed: "a,b";
//             "" is the empty list
//
// The readers return "" when the text is of the form, else what is wrong
// with it, worded to follow "--NAME=TEXT: ".
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace rotsync::config {

// Digits beyond 2^64-1 read as 2^64-1: out of every setting's range, so
// the range check words the refusal.
std::string read_whole(std::string_view text, std::uint64_t& out);
std::string whole_text(std::uint64_t value);

std::string read_real(std::string_view text, double& out);
// Text that reads back as `value`, positional when short: "60", "0.5",
// "200000", "1000000000", "1e+300", "nan".
std::string real_text(double value);

std::string read_bool(std::string_view text, bool& out);
std::string bool_text(bool value);  // "true", "false"

// bare_zero: "0" without a unit is accepted (for settings whose 0 means off).
// Values beyond what milliseconds hold in 64 bits are refused.
std::string read_duration(std::string_view text, bool bare_zero,
                          std::chrono::milliseconds& out);
// The largest unit that states `value` exactly ("1500ms", "30s", "5m",
// "24h"; days from 2d on, since a day reads better as 24h). Zero is "0"
// when bare_zero, else "0s". Negative values are written in ms ("-5ms").
std::string duration_text(std::chrono::milliseconds value, bool bare_zero);

// Entries are never empty and never contain a comma, so list_text() and
// read_list() are inverses.
std::string read_list(std::string_view text, std::vector<std::string>& out);
std::string list_text(const std::vector<std::string>& values);
// What is wrong with a list however it was filled: "" or the problem.
std::string list_problem(const std::vector<std::string>& values);

}  // namespace rotsync::config
