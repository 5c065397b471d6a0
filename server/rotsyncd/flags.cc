#include "server/rotsyncd/flags.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/config/settings_table.h"
#include "server/config/value_text.h"
#include "server/rotsyncd/settings.h"

namespace rotsync::rotsyncd {
namespace {

using config::Setting;
using config::ValueKind;

// A usage error: the message for "rotsyncd: <message>", exit kExitUsage.
class Usage : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr std::string_view kConfigEnv = "ROTSYNC_CONFIG";

// A value for a setting and where it came from.
struct Given {
  std::string text;
  // The value as the user wrote it, prefixing errors about the value:
  // "--tick-hz=abc", "ROTSYNC_TICK_HZ=abc", "config file f line 3: tick-hz = abc".
  std::string as_written;
  // Where it came from, for errors validate() finds:
  // "--tick-hz=500", "ROTSYNC_TICK_HZ=500", "config file f line 3".
  std::string origin;
};

bool is_bool_word(std::string_view s) {
  bool unused = false;
  return config::read_bool(s, unused).empty();
}

// --- argv ------------------------------------------------------------------

struct Args {
  bool help = false;
  bool print_config = false;
  std::optional<std::string> config;                 // the last --config
  std::map<const Setting*, Given> flags;             // the last of each
  std::optional<std::string> error;                  // the first problem
};

Args read_args(int argc, const char* const* argv) {
  Args args;
  const auto fail = [&args](std::string message) {
    if (!args.error) args.error = std::move(message);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      args.help = true;
      continue;
    }
    if (arg.size() < 3 || arg.compare(0, 2, "--") != 0) {
      if (arg.size() > 1 && arg.front() == '-') {
        fail("unknown flag " + arg + " (see rotsyncd --help)");
      } else {
        fail("unexpected argument '" + arg +
             "': settings are given as --NAME VALUE (see rotsyncd --help)");
      }
      continue;
    }
    const std::size_t eq = arg.find('=');
    const std::string name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    std::optional<std::string> value;
    if (eq != std::string::npos) value = arg.substr(eq + 1);

    if (name == "help" || name == "print-config") {
      if (value) {
        fail("--" + name + " takes no value");
      } else if (name == "help") {
        args.help = true;
      } else {
        args.print_config = true;
      }
      continue;
    }
    const Setting* setting = config::find_setting(name);
    if (setting == nullptr && name != "config") {
      fail("unknown flag --" + name + did_you_mean(name, "--") + " (see rotsyncd --help)");
      continue;
    }
    if (!value && setting != nullptr && setting->kind == ValueKind::kBool) {
      // "--insecure false" would otherwise switch it on and then stop at a
      // stray "false".
      if (i + 1 < argc && is_bool_word(argv[i + 1])) {
        fail("--" + name + " takes its value after =: --" + name + "=" + argv[i + 1]);
        continue;
      }
      args.flags[setting] = Given{"true", "--" + name, "--" + name};
      continue;
    }
    if (!value) {
      // A following flag is not taken for the value: "--listen --tick-hz 5"
      // is far likelier a forgotten value than a listen address.
      if (i + 1 < argc && std::string_view(argv[i + 1]).substr(0, 2) != "--") {
        value = argv[++i];
      } else {
        fail("--" + name + " needs a value (" +
             (setting != nullptr ? setting->value_name : std::string("FILE")) +
             "; a value starting with -- goes as --" + name + "=VALUE)");
        continue;
      }
    }
    if (setting == nullptr) {
      args.config = *value;
    } else {
      const std::string written = "--" + name + "=" + *value;
      args.flags[setting] = Given{*value, written, written};
    }
  }
  return args;
}

// --- the config file ------------------------------------------------------------

std::map<const Setting*, Given> read_config_file(const std::string& path,
                                                 const std::string& named_by) {
  const std::string where = "config file " + path;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Usage(where + " (from " + named_by + "): is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Usage(where + " (from " + named_by + "): cannot read: " + std::strerror(errno));
  }
  std::string text;
  char buf[1 << 14];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw Usage(where + ": read error: " + std::strerror(errno));

  absl::StatusOr<std::vector<FileValue>> parsed = parse_config_text(text, where);
  if (!parsed.ok()) throw Usage(std::string(parsed.status().message()));
  std::map<const Setting*, Given> values;
  for (FileValue& v : *parsed) {
    const std::string at = where + " line " + std::to_string(v.line);
    values[v.setting] = Given{std::move(v.text), at + ": " + v.as_written, at};
  }
  return values;
}

// --- --help ---------------------------------------------------------------

std::string shown(const std::string& value) { return value.empty() ? "\"\" (empty)" : value; }

// "--tick-hz HZ", "--insecure[=true|false]".
std::string usage_of(const Setting& s) {
  if (s.kind == ValueKind::kBool) return s.flag() + "[=" + s.value_name + "]";
  return s.flag() + " " + s.value_name;
}

void print_help(std::ostream& out) {
  out << "Usage: rotsyncd [--config FILE] [--NAME VALUE]... [--print-config] [--help]\n"
         "\n"
         "Serves the rotsync.v1 gRPC service: rooms of objects whose rotations the\n"
         "server interpolates towards their targets and streams to subscribers.\n"
         "\n"
         "Each setting below can be given three ways; the first found wins:\n"
         "  1. a flag:                  --tick-hz 120 or --tick-hz=120 (when repeated,\n"
         "                              the last); a value starting with -- needs the =\n"
         "  2. an environment variable: ROTSYNC_TICK_HZ=120 (set counts, even when empty)\n"
         "  3. the config file:         tick-hz = 120\n"
         "and otherwise its default. A true/false flag alone means true (--insecure);\n"
         "its value goes after = (--insecure=false). Durations are a whole number and\n"
         "a unit: 1500ms, 30s, 5m, 24h, 7d. Lists are comma-separated, no spaces.\n"
         "\n"
         "Options:\n"
         "  --config FILE   The config file; also ROTSYNC_CONFIG (the flag wins); empty:\n"
         "                  none. TOML, flat: `key = value` lines, keys being the setting\n"
         "                  names below; strings (and durations, \"30s\") in quotes,\n"
         "                  numbers and true/false bare, lists as arrays of strings\n"
         "                  ([\"a\", \"b\"]); # comments. Tables, unknown keys and repeated\n"
         "                  keys are errors.\n"
         "  --print-config  Print the effective configuration as one JSON object and exit.\n"
         "  -h, --help      Print this help and exit.\n";
  const config::ServerConfig defaults;
  std::string group;
  for (const Setting& s : config::settings()) {
    if (s.group != group) {
      group = s.group;
      out << "\n" << group << ":\n";
    }
    out << "  " << usage_of(s) << "\n"
        << "      " << s.help << "\n"
        << "      Default: " << shown(s.get(defaults)) << "\n"
        << "      Valid: " << s.bounds << "\n"
        << "      e.g. " << s.flag() << "=" << s.example << ", " << s.env() << "=" << s.example
        << ", config file: " << config_file_line(s, s.example) << "\n";
  }
  out << "\n"
         "Exit status: 0 served and stopped cleanly (or --help, --print-config);\n"
         "1 could not start or serve; 2 a bad flag, environment variable or config file.\n";
}

// --- layering ---------------------------------------------------------------

FlagsResult run(int argc, const char* const* argv, std::ostream& out, const EnvLookup& env) {
  FlagsResult result;
  Args args = read_args(argc, argv);
  if (args.help) {
    print_help(out);
    return result;
  }
  if (args.error) throw Usage(*args.error);

  std::string config_path;
  std::string named_by;
  if (args.config) {
    config_path = *args.config;
    named_by = "--config";
  } else if (std::optional<std::string> v = env(std::string(kConfigEnv))) {
    config_path = *v;
    named_by = std::string(kConfigEnv);
  }
  std::map<const Setting*, Given> file;
  if (!config_path.empty()) {
    file = read_config_file(config_path, named_by);
    result.config_file = config_path;
  }

  config::ServerConfig config;
  std::map<const Setting*, std::string> origins;
  for (const Setting& s : config::settings()) {
    Given from_env;
    const Given* given = nullptr;
    if (const auto it = args.flags.find(&s); it != args.flags.end()) {
      given = &it->second;
    } else if (std::optional<std::string> v = env(s.env())) {
      const std::string written = s.env() + "=" + *v;
      from_env = Given{*v, written, written};
      given = &from_env;
    } else if (const auto f = file.find(&s); f != file.end()) {
      given = &f->second;
    }
    if (given == nullptr) continue;
    if (std::string problem = s.set(config, given->text); !problem.empty()) {
      throw Usage(given->as_written + ": " + problem);
    }
    origins[&s] = given->origin;
  }

  if (const std::optional<config::ConfigError> error = config.validate()) {
    std::string set_by;
    for (const Setting* s : error->settings) {
      if (const auto it = origins.find(s); it != origins.end()) {
        set_by += (set_by.empty() ? "" : ", ") + it->second;
      }
    }
    throw Usage(error->message + (set_by.empty() ? "" : " (set by " + set_by + ")"));
  }

  if (args.print_config) {
    out << config_json(config) << "\n";
    return result;
  }
  result.config = config;
  return result;
}

std::string json_string(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

std::optional<std::string> process_env(const std::string& name) {
  const char* value = std::getenv(name.c_str());
  if (value == nullptr) return std::nullopt;
  return std::string(value);
}

FlagsResult parse_flags(int argc, const char* const* argv, std::ostream& out,
                        std::ostream& err, const EnvLookup& env) {
  try {
    return run(argc, argv, out, env);
  } catch (const Usage& e) {
    err << "rotsyncd: " << e.what() << "\n";
    FlagsResult result;
    result.exit_code = kExitUsage;
    return result;
  } catch (const std::exception& e) {
    err << "rotsyncd: internal error reading the configuration: " << e.what() << "\n";
    FlagsResult result;
    result.exit_code = kExitFailure;
    return result;
  }
}

std::string config_json(const config::ServerConfig& config) {
  std::string json = "{";
  for (const Setting& s : config::settings()) {
    if (json.size() > 1) json += ", ";
    json += json_string(s.name) + ": ";
    const std::string value = s.get(config);
    switch (s.kind) {
      case ValueKind::kWhole:
      case ValueKind::kBool:
        json += value;  // digits; true or false
        break;
      case ValueKind::kReal: {
        // get() writes the shortest form that reads back exactly, which is
        // also a JSON number, except for what JSON has no number for.
        const double d = std::strtod(value.c_str(), nullptr);
        json += std::isfinite(d) ? value : "null";
        break;
      }
      case ValueKind::kList: {
        std::vector<std::string> entries;
        config::read_list(value, entries);
        json += "[";
        for (std::size_t i = 0; i < entries.size(); ++i) {
          json += (i > 0 ? ", " : "") + json_string(entries[i]);
        }
        json += "]";
        break;
      }
      case ValueKind::kText:
      case ValueKind::kChoice:
      case ValueKind::kDuration:
        json += json_string(value);
        break;
    }
  }
  return json + "}";
}

}  // namespace rotsync::rotsyncd
