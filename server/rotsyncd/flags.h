// rotsyncd's command line, environment and config file.
//
// Every setting of the table (server/config/settings_table.h) can be given
// three ways; the first found wins:
//   1. a flag:                   --tick-hz 120   (or --tick-hz=120; the last
//                                                  one wins when repeated)
//   2. an environment variable:  ROTSYNC_TICK_HZ=120  (set counts, even empty)
//   3. the config file:          tick-hz = 120
// and otherwise the default of config::ServerConfig. A boolean flag alone
// means true (--insecure); its value goes after "=" (--insecure=false).
//
// The config file is named by --config FILE (or ROTSYNC_CONFIG); its format
// is flat TOML (server/rotsyncd/settings.h).
//
// (CLI11's own set_config()/envname() are not used: CLI11 2.1.2 reads the
// file before the environment and lets the file win over it.)
#pragma once

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>

#include "server/config/server_config.h"

namespace rotsync::rotsyncd {

// Exit statuses of rotsyncd (the same as build/bin/rotsync's).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // could not start or serve
inline constexpr int kExitUsage = 2;    // bad flag, environment or config file

// The value of an environment variable, or nullopt when it is not set.
using EnvLookup = std::function<std::optional<std::string>(const std::string& name)>;

// The process environment (getenv).
std::optional<std::string> process_env(const std::string& name);

struct FlagsResult {
  // Set: a valid configuration; start the server with it.
  // Unset: exit now with exit_code. --help (kExitOk: help printed on out),
  // --print-config (kExitOk: the configuration printed on out as one JSON
  // object, keys being the setting names), or an error (kExitUsage: one
  // line "rotsyncd: <message naming the setting>" printed on err).
  std::optional<config::ServerConfig> config;
  int exit_code = kExitOk;
  // The config file that was read, empty when none.
  std::string config_file;
};

// Reads argv (argv[0] is the program name), the environment and the config
// file into a ServerConfig and validates it.
FlagsResult parse_flags(int argc, const char* const* argv, std::ostream& out,
                        std::ostream& err, const EnvLookup& env = process_env);

// The configuration as one JSON object (what --print-config prints, without
// the newline): {"listen": "127.0.0.1:50051", "tick-hz": 60, ...}.
std::string config_json(const config::ServerConfig& config);

}  // namespace rotsync::rotsyncd
