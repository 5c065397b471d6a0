// Fuzz target: rotsyncd's settings from text. The config file (TOML, read
// by toml++ behind the guards of server/rotsyncd/settings.h), the text
// forms of values that flags and the environment carry
// (server/config/value_text.h), each setting's reader (settings_table.h),
// and the host:port checks (host_port.h).
//
// The first byte, modulo 4, chooses the route of the rest:
//   0  a config file: parse_config_text, then each value set into a
//      ServerConfig and the whole validated, as parse_flags does;
//   1  one value reader: the second byte chooses read_whole, read_real,
//      read_bool, read_duration (with and without a bare 0) or read_list;
//   2  one setting's set(), the setting chosen by the second byte (a flag
//      or an environment variable's value);
//   3  host_port_problem, is_loopback_host, find_setting, did_you_mean.
//
// Invariants beyond not crashing (or throwing, or hanging):
//   - config file: a refusal is one line of UTF-8 without C0 controls,
//     "<origin> line N: ..." with N within the text; values come in file order, each
//     setting once, and the line config_file_line() writes for a value
//     reads back as the same value;
//   - readers: what one accepts, the matching writer writes back in a form
//     it reads as the same value (whole, real to the bit, bool, duration,
//     list; list_text() of a read list is the text itself);
//   - set(): what a setting accepts, get() writes in a form set() reads
//     back to the same text.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "server/config/host_port.h"
#include "server/config/server_config.h"
#include "server/config/settings_table.h"
#include "server/config/value_text.h"
#include "server/rotsyncd/settings.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_text.h"

namespace {

using namespace rotsync;

constexpr std::string_view kOrigin = "config file /etc/rotsyncd.toml";

// set(), then get() and set() again: the same text.
void check_setting_round_trip(const config::Setting& s, std::string_view text) {
  config::ServerConfig c;
  const std::string problem = s.set(c, text);
  if (!problem.empty()) return;
  const std::string written = s.get(c);
  config::ServerConfig again;
  FUZZ_CHECK(s.set(again, written).empty(), "set() reads what get() writes");
  FUZZ_CHECK(s.get(again) == written, "get(set(get(x))) == get(x)");
}

void config_file(std::string_view text) {
  const auto values = rotsyncd::parse_config_text(text, kOrigin);
  if (!values.ok()) {
    const std::string_view m(values.status().message().data(), values.status().message().size());
    const std::string prefix = std::string(kOrigin) + " line ";
    FUZZ_CHECK(m.substr(0, prefix.size()) == prefix, "a refusal names the origin and line");
    std::size_t line = 0;
    std::size_t i = prefix.size();
    while (i < m.size() && m[i] >= '0' && m[i] <= '9' && line < (1u << 30)) {
      line = line * 10 + static_cast<std::size_t>(m[i++] - '0');
    }
    FUZZ_CHECK(i > prefix.size() && m.substr(i, 2) == ": ", "line N: ");
    const std::size_t lines =
        static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
    FUZZ_CHECK(line >= 1 && line <= lines, "the line is within the text");
    FUZZ_CHECK(fuzz::printable_utf8(m, /*c0_only=*/true), "a refusal is one line of UTF-8");
    return;
  }
  config::ServerConfig c;
  int last_line = 0;
  std::vector<const config::Setting*> seen;
  for (const rotsyncd::FileValue& v : *values) {
    FUZZ_CHECK(v.setting != nullptr, "a known setting");
    FUZZ_CHECK(v.line >= last_line, "values in file order");
    last_line = v.line;
    FUZZ_CHECK(std::find(seen.begin(), seen.end(), v.setting) == seen.end(), "each key once");
    seen.push_back(v.setting);
    FUZZ_CHECK(v.as_written.rfind(v.setting->name + " = ", 0) == 0, "as written: name = value");
    // The line --help and messages show for this value reads back to it.
    const std::string line = rotsyncd::config_file_line(*v.setting, v.text);
    const auto back = rotsyncd::parse_config_text(line, kOrigin);
    FUZZ_CHECK(back.ok() && back->size() == 1 && (*back)[0].setting == v.setting &&
                   (*back)[0].text == v.text,
               "config_file_line() reads back as the same value");
    v.setting->set(c, v.text);
    check_setting_round_trip(*v.setting, v.text);
  }
  if (const auto e = c.validate()) {
    FUZZ_CHECK(!e->message.empty(), "validate() says why");
  }
}

void value_reader(unsigned which, std::string_view text) {
  switch (which % 6) {
    case 0: {
      std::uint64_t v = 0;
      if (!config::read_whole(text, v).empty()) return;
      FUZZ_CHECK(!text.empty() && text.find_first_not_of("0123456789") == std::string_view::npos,
                 "a whole number is digits");
      std::uint64_t again = 1;
      FUZZ_CHECK(config::read_whole(config::whole_text(v), again).empty() && again == v,
                 "whole_text reads back");
      return;
    }
    case 1: {
      double v = 0;
      if (!config::read_real(text, v).empty()) return;
      double again = 0;
      const std::string written = config::real_text(v);
      FUZZ_CHECK(config::read_real(written, again).empty(), "real_text reads back");
      FUZZ_CHECK(std::isnan(v) ? std::isnan(again) : std::memcmp(&v, &again, sizeof v) == 0,
                 "real_text reads back to the same double");
      return;
    }
    case 2: {
      bool v = false;
      if (!config::read_bool(text, v).empty()) return;
      bool again = !v;
      FUZZ_CHECK(config::read_bool(config::bool_text(v), again).empty() && again == v,
                 "bool_text reads back");
      return;
    }
    case 3:
    case 4: {
      const bool bare_zero = which % 6 == 4;
      std::chrono::milliseconds v{0};
      if (!config::read_duration(text, bare_zero, v).empty()) return;
      FUZZ_CHECK(v.count() >= 0, "a duration is not negative");
      std::chrono::milliseconds again{-1};
      FUZZ_CHECK(config::read_duration(config::duration_text(v, bare_zero), bare_zero, again)
                         .empty() &&
                     again == v,
                 "duration_text reads back");
      return;
    }
    default: {
      std::vector<std::string> v;
      if (!config::read_list(text, v).empty()) return;
      FUZZ_CHECK(config::list_problem(v).empty(), "a read list has no problem");
      FUZZ_CHECK(config::list_text(v) == text, "list_text(read_list(x)) == x");
      return;
    }
  }
}

void one_setting(unsigned which, std::string_view text) {
  const auto all = config::settings();
  const config::Setting& s = all[which % all.size()];
  config::ServerConfig c;
  const std::string problem = s.set(c, text);
  if (problem.empty()) {
    check_setting_round_trip(s, text);
    c.validate();
  }
}

void addresses(std::string_view text) {
  config::host_port_problem(text, "--listen", false);
  const std::string empty_ok = config::host_port_problem(text, "--metrics-listen", true);
  FUZZ_CHECK(!text.empty() || empty_ok.empty(), "empty is allowed when allowed");
  config::is_loopback_host(text);
  if (const config::Setting* s = config::find_setting(text)) {
    FUZZ_CHECK(s->name == text, "find_setting finds its name");
  }
  rotsyncd::did_you_mean(text, "--");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0:
      config_file(rest);
      break;
    case 1:
      if (!rest.empty()) value_reader(static_cast<unsigned char>(rest[0]), rest.substr(1));
      break;
    case 2:
      if (!rest.empty()) one_setting(static_cast<unsigned char>(rest[0]), rest.substr(1));
      break;
    default:
      addresses(rest);
      break;
  }
  return 0;
}
