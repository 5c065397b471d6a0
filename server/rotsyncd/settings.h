// rotsyncd's settings from a config file's text (--config FILE): TOML,
// read with toml++, flat. Keys are the setting names of the table
// (server/config/settings_table.h):
//
//   listen = "0.0.0.0:50051"      # text and choices: strings
//   tick-hz = 120                 # whole and real numbers: bare (1_000 allowed)
//   insecure = true               # booleans: bare
//   auth-leeway = "30s"           # durations: strings with a unit ("0" for off)
//   auth-issuers = ["https://a.example", "https://b.example"]   # lists: arrays
//
// Anything else is refused with its line: tables ([sections], dotted keys,
// inline tables), unknown keys (with a did-you-mean), a key given twice,
// arrays for a setting that is not a list, values of the wrong type ("a
// number goes without quotes"). Whether a value is in its setting's range
// is left to Setting::set() and ServerConfig::validate(), as for flags.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <absl/status/statusor.h>

#include "server/config/settings_table.h"

namespace rotsync::rotsyncd {

// One setting's value from a config file.
struct FileValue {
  const config::Setting* setting = nullptr;
  // In Setting::set()'s form (value_text.h): "120", "30s", "a,b", "true".
  std::string text;
  // The key and value as TOML, for errors about the value: "tick-hz = 120".
  std::string as_written;
  int line = 0;  // of the key, from 1
};

// The settings `text` gives, in file order; or INVALID_ARGUMENT with one
// line, "<origin> line 3: <what is wrong>" (origin: "config file
// /etc/rotsyncd.toml"). Never throws, crashes or hangs, whatever the
// bytes: a fuzz target calls it with arbitrary input (invalid UTF-8, NULs,
// deep nesting, huge numbers are all errors).
absl::StatusOr<std::vector<FileValue>> parse_config_text(std::string_view text,
                                                         std::string_view origin);

// "name = value" for `setting` in the config file's syntax, `value` being
// in set()'s form: tick-hz = 120, listen = "[::1]:50051", auth-leeway =
// "30s", auth-issuers = ["a", "b"]. For --help and messages.
std::string config_file_line(const config::Setting& setting, const std::string& value);

// " (did you mean <prefix>tick-hz?)" when `name` is a setting's name
// written another way (tick_hz, TICK_HZ, --tick-hz); else "".
std::string did_you_mean(std::string_view name, std::string_view prefix);

}  // namespace rotsync::rotsyncd
