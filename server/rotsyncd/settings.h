// rotsyncd's settings table: every field of config::ServerConfig, declared
// once (settings.cc), with its name, --help text and bounds. The flag
// (--tick-hz), the environment variable (ROTSYNC_TICK_HZ), the config-file
// key (tick-hz), --help, --print-config and the tests all come from here.
//
// The bounds themselves are enforced by config::ServerConfig::validate();
// the numeric bounds here are what --help says, and tests/server/rotsyncd
// checks that validate() accepts exactly [min, max].
//
// Adding a setting: a field in ServerConfig with its bound in validate(), a
// row in settings.cc (with an example value), a test in tests/server/config.
// tests/server/rotsyncd then covers the new row by itself: the three ways of
// setting it, --help, --print-config and (numeric settings) its bounds.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "server/config/server_config.h"

namespace rotsync::rotsyncd {

enum class ValueKind {
  kText,   // any text; validate() judges it (addresses, the log level)
  kWhole,  // a whole number, decimal
  kReal,   // a number (decimal or exponent form)
  kChoice  // one of a fixed list of words
};

struct Setting {
  std::string name;        // "tick-hz": flag --tick-hz, env ROTSYNC_TICK_HZ, file key tick-hz
  std::string group;       // the --help section
  std::string value_name;  // "HZ", in --help
  std::string help;        // what it does, one sentence
  ValueKind kind = ValueKind::kText;
  // kWhole, kReal: the bounds validate() enforces (inclusive).
  double min = 0;
  double max = 0;
  // What a valid value looks like, for --help and error messages:
  // "from 1 to 240 (hertz)", "one of human, json", "host:port".
  std::string bounds;
  // A valid value other than the default, in the form set() reads: shown by
  // --help and used by the tests to prove each route reaches the field.
  std::string example;
  // Reads text (from a flag, the environment or the file) into config.
  // False when the text is not of the setting's kind (not a number, not
  // one of the choices); bounds are left to validate().
  bool (*set)(config::ServerConfig& config, std::string_view text) = nullptr;
  // The value in config as text, in the form set() reads back.
  std::string (*get)(const config::ServerConfig& config) = nullptr;

  std::string flag() const { return "--" + name; }  // "--tick-hz"
  std::string env() const;                          // "ROTSYNC_TICK_HZ"
};

// Every setting, in --help order.
std::span<const Setting> settings();

// The setting called `name` (file key / flag without "--"), or nullptr.
const Setting* find_setting(std::string_view name);

}  // namespace rotsync::rotsyncd
