// rotsyncd's settings table: one row per field of ServerConfig, declared
// once (settings_table.cc), with its name, --help text, kind, bounds and
// text form. The flag (--tick-hz), the environment variable
// (ROTSYNC_TICK_HZ), the config-file key (tick-hz), --help, --print-config,
// the bounds ServerConfig::validate() enforces and the tests all come from
// here (the model is Redis's config table).
//
// Adding a setting: a field in ServerConfig, a row in settings_table.cc
// (with an example value and its check), and, if it constrains other
// settings, a check in validate() (server_config.cc) naming them all.
// tests/server/config and tests/server/rotsyncd then cover the row by
// themselves: the three routes, --help, --print-config and its bounds.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "server/config/server_config.h"

namespace rotsync::config {

// How a setting's value is written (value_text.h has the text forms).
enum class ValueKind {
  kText,      // any text; the row's check judges it (addresses, the log level)
  kWhole,     // a whole number, decimal
  kReal,      // a number (decimal or exponent form)
  kChoice,    // one of a fixed list of words (`choices`)
  kBool,      // true or false; a flag alone means true
  kDuration,  // a whole number and a unit: 1500ms, 30s, 5m, 24h, 7d
  kList       // text entries; comma-separated in flags and the environment
};

struct Setting {
  std::string name;        // "tick-hz": flag --tick-hz, env ROTSYNC_TICK_HZ, file key tick-hz
  std::string group;       // the --help section
  std::string value_name;  // "HZ", in --help
  std::string help;        // what it does, one sentence or two
  ValueKind kind = ValueKind::kText;
  // The inclusive bounds the row's check enforces. kWhole, kReal: of the
  // value. kDuration: of the value in milliseconds. Otherwise 0.
  double min = 0;
  double max = 0;
  // kDuration: the field's resolution in milliseconds (1000 for a field of
  // std::chrono::seconds: "1500ms" is refused there, not rounded).
  std::int64_t resolution_ms = 0;
  // kDuration: what 0 means when it switches something off ("off", "only
  // on SIGHUP"); then "0" is accepted without a unit. Empty: 0 is not
  // special (and is written "0s").
  std::string zero_means;
  // kChoice: the words set() accepts, in --help order.
  std::vector<std::string> choices;
  // What a valid value looks like, for --help and error messages:
  // "from 1 to 240 (hertz)", "one of human, json", "host:port".
  std::string bounds;
  // A valid value other than the default, in the form set() reads: shown by
  // --help and used by the tests to prove each route reaches the field.
  // Every row's example together is a valid configuration.
  std::string example;

  // Reads text (a flag's, the environment's, or the config file's value in
  // value_text.h form) into config. "" when read; otherwise why the text is
  // not of the setting's kind ("not a number", "not one of human, json",
  // "out of range; it must be from 1 to 1000000"). The row's check is left
  // to validate().
  std::function<std::string(ServerConfig& config, std::string_view text)> set;
  // The value in config as text, in the form set() reads back.
  std::function<std::string(const ServerConfig& config)> get;
  // The row's own check of the value in config: "" when within bounds;
  // otherwise the message, starting with the flag ("--max-rooms is 0; it
  // must be from 1 to 1000000").
  std::function<std::string(const ServerConfig& config)> check;

  std::string flag() const { return "--" + name; }  // "--tick-hz"
  std::string env() const;                          // "ROTSYNC_TICK_HZ"
};

// Every setting, in --help order (each group's rows together).
std::span<const Setting> settings();

// The setting called `name` (file key / flag without "--"), or nullptr.
const Setting* find_setting(std::string_view name);

}  // namespace rotsync::config
