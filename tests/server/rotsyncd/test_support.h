// Helpers for the rotsyncd configuration tests: running parse_flags with an
// injected environment, config files in a private temporary directory, and
// writing values in the config file's syntax.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "server/config/settings_table.h"
#include "server/rotsyncd/flags.h"

namespace rotsync::rotsyncd::testing {

using config::Setting;
using config::ValueKind;

using Env = std::map<std::string, std::string>;

struct Outcome {
  FlagsResult result;
  std::string out;
  std::string err;
  std::vector<std::string> env_asked;  // every name parse_flags looked up
};

// parse_flags("rotsyncd", args...) with `env` as the whole environment.
Outcome parse(const std::vector<std::string>& args, const Env& env = {});

// A directory under temp_directory_path() of its own, removed with
// everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // Writes `content` to a file `name` in the directory; its path.
  std::string write(const std::string& name, const std::string& content) const;

 private:
  std::filesystem::path path_;
};

// `text` as a TOML basic string, quotes included (written here, not taken
// from the code under test, so the parser is checked against TOML itself).
std::string toml_quoted(const std::string& text);

// "name = value" for `setting`: numbers and booleans bare, lists as arrays
// of strings, everything else quoted.
std::string toml_line(const Setting& setting, const std::string& value);

// Every setting's value in `config`, as text, keyed by name.
std::map<std::string, std::string> values_of(const config::ServerConfig& config);

// The config with every setting at its example value.
config::ServerConfig example_config();

}  // namespace rotsync::rotsyncd::testing
