#include "server/rotsyncd/flags.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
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

#include "server/rotsyncd/settings.h"

namespace rotsync::rotsyncd {
namespace {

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

bool is_digits(std::string_view s) {
  if (s.empty()) return false;
  for (const char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

// What is wrong with text that setting.set() refused.
std::string kind_problem(const Setting& setting, std::string_view text) {
  switch (setting.kind) {
    case ValueKind::kWhole:
      if (is_digits(text)) return "out of range; it must be " + setting.bounds;
      return "not a whole number (decimal digits only)";
    case ValueKind::kReal:
      return "not a number";
    case ValueKind::kChoice:
      return "not " + setting.bounds;
    case ValueKind::kText:
      break;
  }
  return "not a valid value (" + setting.bounds + ")";
}

bool is_numeric(const Setting& setting) {
  return setting.kind == ValueKind::kWhole || setting.kind == ValueKind::kReal;
}

// "tick_hz", "--tick-hz", "TICK_HZ": the setting the user probably meant.
const Setting* near_setting(std::string_view name) {
  while (!name.empty() && name.front() == '-') name.remove_prefix(1);
  std::string key;
  for (const char c : name) {
    key += c == '_' ? '-' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return find_setting(key);
}

std::string did_you_mean(std::string_view name, std::string_view prefix) {
  const Setting* s = near_setting(name);
  return s != nullptr ? " (did you mean " + std::string(prefix) + s->name + "?)" : "";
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
    const Setting* setting = find_setting(name);
    if (setting == nullptr && name != "config") {
      fail("unknown flag --" + name + did_you_mean(name, "--") + " (see rotsyncd --help)");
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

// --- the config file (a TOML subset) --------------------------------------

bool is_space(char c) { return c == ' ' || c == '\t'; }

bool is_key_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
         c == '_' || c == '-';
}

void skip_space(std::string_view line, std::size_t& pos) {
  while (pos < line.size() && is_space(line[pos])) ++pos;
}

void append_utf8(std::string& out, std::uint32_t cp) {
  const auto put = [&out](std::uint32_t b) { out += static_cast<char>(b); };
  if (cp < 0x80) {
    put(cp);
  } else if (cp < 0x800) {
    put(0xC0 | (cp >> 6));
    put(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    put(0xE0 | (cp >> 12));
    put(0x80 | ((cp >> 6) & 0x3F));
    put(0x80 | (cp & 0x3F));
  } else {
    put(0xF0 | (cp >> 18));
    put(0x80 | ((cp >> 12) & 0x3F));
    put(0x80 | ((cp >> 6) & 0x3F));
    put(0x80 | (cp & 0x3F));
  }
}

bool is_control(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u < 0x20 && c != '\t') || u == 0x7F;
}

// A "basic" string from line[pos] (the opening quote); pos ends after the
// closing quote. TOML's escapes: \b \t \n \f \r \" \\ \uXXXX \UXXXXXXXX.
std::string basic_string(std::string_view line, std::size_t& pos) {
  std::string out;
  for (++pos; pos < line.size(); ++pos) {
    const char c = line[pos];
    if (c == '"') {
      ++pos;
      return out;
    }
    if (is_control(c)) throw Usage("control character in a string (write it as an escape)");
    if (c != '\\') {
      out += c;
      continue;
    }
    if (++pos == line.size()) break;
    switch (const char e = line[pos]) {
      case 'b': out += '\b'; break;
      case 't': out += '\t'; break;
      case 'n': out += '\n'; break;
      case 'f': out += '\f'; break;
      case 'r': out += '\r'; break;
      case '"': out += '"'; break;
      case '\\': out += '\\'; break;
      case 'u':
      case 'U': {
        const std::size_t digits = e == 'u' ? 4 : 8;
        const std::string_view hex = line.substr(pos + 1, digits);
        std::uint32_t cp = 0;
        bool ok = hex.size() == digits;
        for (const char h : hex) {
          const auto u = static_cast<unsigned char>(h);
          const int d = std::isdigit(u) ? h - '0'
                        : (h >= 'a' && h <= 'f') ? h - 'a' + 10
                        : (h >= 'A' && h <= 'F') ? h - 'A' + 10
                                                 : -1;
          ok = ok && d >= 0;
          cp = (cp << 4) | static_cast<std::uint32_t>(d & 0xF);
        }
        if (!ok || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
          throw Usage("bad escape \\" + std::string(1, e) + std::string(hex) +
                      " in a string (\\u takes 4 hex digits, \\U 8, of a Unicode scalar value)");
        }
        append_utf8(out, cp);
        pos += digits;
        break;
      }
      default:
        throw Usage("unknown escape \\" + std::string(1, e) +
                    " in a string (escapes: \\\" \\\\ \\n \\t \\r \\b \\f \\uXXXX)");
    }
  }
  throw Usage("unterminated string (no closing \")");
}

// A 'literal' string: no escapes.
std::string literal_string(std::string_view line, std::size_t& pos) {
  const std::size_t close = line.find('\'', pos + 1);
  if (close == std::string_view::npos) throw Usage("unterminated string (no closing ')");
  const std::string_view body = line.substr(pos + 1, close - pos - 1);
  for (const char c : body) {
    if (is_control(c)) throw Usage("control character in a string");
  }
  pos = close + 1;
  return std::string(body);
}

// digit *( ["_"] digit ): TOML's digits with separators between them.
bool digit_run(std::string_view s, std::size_t& pos) {
  const auto digit = [&](std::size_t k) { return k < s.size() && s[k] >= '0' && s[k] <= '9'; };
  if (!digit(pos)) return false;
  ++pos;
  while (digit(pos) || (pos < s.size() && s[pos] == '_' && digit(pos + 1))) ++pos;
  return true;
}

// A bare TOML decimal integer or float, as text setting.set() reads (no
// separators, no "+"), or nullopt when `token` is not one.
std::optional<std::string> toml_number(std::string_view token) {
  std::string_view t = token;
  std::string sign;
  if (!t.empty() && (t.front() == '+' || t.front() == '-')) {
    if (t.front() == '-') sign = "-";
    t.remove_prefix(1);
  }
  if (t == "inf" || t == "nan") return sign + std::string(t);
  std::size_t pos = 0;
  if (!digit_run(t, pos)) return std::nullopt;
  if (pos > 1 && t[0] == '0') return std::nullopt;  // TOML: no leading zeros
  if (pos < t.size() && t[pos] == '.') {
    ++pos;
    if (!digit_run(t, pos)) return std::nullopt;
  }
  if (pos < t.size() && (t[pos] == 'e' || t[pos] == 'E')) {
    ++pos;
    if (pos < t.size() && (t[pos] == '+' || t[pos] == '-')) ++pos;
    if (!digit_run(t, pos)) return std::nullopt;
  }
  if (pos != t.size()) return std::nullopt;
  std::string out = sign;
  for (const char c : t) {
    if (c != '_') out += c;
  }
  return out;
}

struct FileValue {
  Given given;
  int line = 0;
};

std::string toml_value_text(const Setting& s, std::string_view raw, std::size_t& pos) {
  const std::string_view rest = raw.substr(pos);
  if (rest.empty() || rest.front() == '#') throw Usage("missing value after =");
  if (rest.substr(0, 3) == "\"\"\"" || rest.substr(0, 3) == "'''") {
    throw Usage("multi-line strings are not supported");
  }
  const char first = rest.front();
  if (first == '[') throw Usage("arrays are not supported; " + s.name + " takes one value");
  if (first == '{') throw Usage("inline tables are not supported");
  if (first == '"' || first == '\'') {
    const std::size_t start = pos;
    std::string text = first == '"' ? basic_string(raw, pos) : literal_string(raw, pos);
    if (is_numeric(s)) {
      const std::string_view inner = raw.substr(start + 1, pos - start - 2);
      throw Usage(s.name + " = " + std::string(raw.substr(start, pos - start)) +
                  ": a number goes without quotes, e.g. " + s.name + " = " +
                  (inner.empty() ? s.example : std::string(inner)));
    }
    return text;
  }
  std::size_t end = pos;
  while (end < raw.size() && !is_space(raw[end]) && raw[end] != '#') ++end;
  const std::string token(raw.substr(pos, end - pos));
  pos = end;
  if (!is_numeric(s)) {
    throw Usage(s.name + " = " + token + ": a string goes in quotes, e.g. " + s.name +
                " = \"" + token + "\"");
  }
  std::optional<std::string> number = toml_number(token);
  if (!number) throw Usage(s.name + " = " + token + ": not a number");
  return *number;
}

std::map<const Setting*, FileValue> read_config_file(const std::string& path,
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
  std::map<const Setting*, FileValue> values;
  std::string raw_line;
  int number = 0;
  while (std::getline(in, raw_line)) {
    ++number;
    std::string_view line = raw_line;
    if (number == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string at = where + " line " + std::to_string(number);
    try {
      std::size_t pos = 0;
      skip_space(line, pos);
      if (pos == line.size() || line[pos] == '#') continue;
      if (line[pos] == '[') {
        throw Usage("sections ([...]) are not supported; settings are flat key = value lines");
      }
      const std::size_t key_start = pos;
      while (pos < line.size() && is_key_char(line[pos])) ++pos;
      const std::string key(line.substr(key_start, pos - key_start));
      skip_space(line, pos);
      if (key.empty() || pos == line.size() || line[pos] != '=') {
        throw Usage("expected key = value, got '" + std::string(line.substr(key_start)) + "'");
      }
      const Setting* setting = find_setting(key);
      if (setting == nullptr) throw Usage("unknown key " + key + did_you_mean(key, ""));
      if (const auto it = values.find(setting); it != values.end()) {
        throw Usage(key + " is given twice (first on line " + std::to_string(it->second.line) +
                    ")");
      }
      ++pos;
      skip_space(line, pos);
      const std::size_t value_start = pos;
      std::string text = toml_value_text(*setting, line, pos);
      const std::string written(line.substr(value_start, pos - value_start));
      skip_space(line, pos);
      if (pos < line.size() && line[pos] != '#') {
        throw Usage("unexpected '" + std::string(line.substr(pos)) + "' after the value");
      }
      values[setting] = FileValue{Given{std::move(text), at + ": " + key + " = " + written, at},
                                  number};
    } catch (const Usage& e) {
      throw Usage(at + ": " + e.what());
    }
  }
  if (in.bad()) throw Usage(where + ": read error: " + std::strerror(errno));
  return values;
}

// --- --help ---------------------------------------------------------------

std::string file_form(const Setting& s, const std::string& value) {
  if (is_numeric(s)) return s.name + " = " + value;
  return s.name + " = " + nlohmann::json(value).dump(-1, ' ', false,
                                                     nlohmann::json::error_handler_t::replace);
}

std::string shown(const std::string& value) { return value.empty() ? "\"\" (empty)" : value; }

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
         "and otherwise its default.\n"
         "\n"
         "Options:\n"
         "  --config FILE   The config file; also ROTSYNC_CONFIG (the flag wins); empty:\n"
         "                  none. TOML, flat: `key = value` lines, keys being the setting\n"
         "                  names below; strings in \"double\" (with \\\" \\\\ \\n \\t escapes)\n"
         "                  or 'single' quotes, numbers bare (1_000 allowed); # comments.\n"
         "                  Sections, arrays, unknown keys and repeated keys are errors.\n"
         "  --print-config  Print the effective configuration as one JSON object and exit.\n"
         "  -h, --help      Print this help and exit.\n";
  const config::ServerConfig defaults;
  std::string group;
  for (const Setting& s : settings()) {
    if (s.group != group) {
      group = s.group;
      out << "\n" << group << ":\n";
    }
    out << "  " << s.flag() << " " << s.value_name << "\n"
        << "      " << s.help << "\n"
        << "      Default: " << shown(s.get(defaults)) << "\n"
        << "      Valid: " << s.bounds << "\n"
        << "      e.g. " << s.flag() << "=" << s.example << ", " << s.env() << "=" << s.example
        << ", config file: " << file_form(s, s.example) << "\n";
  }
  out << "\n"
         "Exit status: 0 served and stopped cleanly (or --help, --print-config);\n"
         "1 could not start or serve; 2 a bad flag, environment variable or config file.\n";
}

// --- layering ---------------------------------------------------------------

// validate()'s messages start with the flag of the setting at fault.
const Setting* setting_named_in(std::string_view message) {
  const Setting* best = nullptr;
  for (const Setting& s : settings()) {
    const std::string flag = s.flag();
    if (message.size() > flag.size() && message.substr(0, flag.size()) == flag &&
        message[flag.size()] == ' ' && (best == nullptr || flag.size() > best->flag().size())) {
      best = &s;
    }
  }
  return best;
}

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
  std::map<const Setting*, FileValue> file;
  if (!config_path.empty()) {
    file = read_config_file(config_path, named_by);
    result.config_file = config_path;
  }

  config::ServerConfig config;
  std::map<const Setting*, std::string> origins;
  for (const Setting& s : settings()) {
    Given from_env;
    const Given* given = nullptr;
    if (const auto it = args.flags.find(&s); it != args.flags.end()) {
      given = &it->second;
    } else if (std::optional<std::string> v = env(s.env())) {
      const std::string written = s.env() + "=" + *v;
      from_env = Given{*v, written, written};
      given = &from_env;
    } else if (const auto f = file.find(&s); f != file.end()) {
      given = &f->second.given;
    }
    if (given == nullptr) continue;
    if (!s.set(config, given->text)) {
      throw Usage(given->as_written + ": " + kind_problem(s, given->text));
    }
    origins[&s] = given->origin;
  }

  if (const absl::Status status = config.validate(); !status.ok()) {
    std::string message(status.message());
    if (const Setting* s = setting_named_in(message); s != nullptr) {
      if (const auto it = origins.find(s); it != origins.end()) {
        message += " (set by " + it->second + ")";
      }
    }
    throw Usage(message);
  }

  if (args.print_config) {
    out << config_json(config) << "\n";
    return result;
  }
  result.config = config;
  return result;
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
  for (const Setting& s : settings()) {
    if (json.size() > 1) json += ", ";
    json += nlohmann::json(s.name).dump() + ": ";
    const std::string value = s.get(config);
    if (s.kind == ValueKind::kWhole) {
      json += value;
    } else if (s.kind == ValueKind::kReal) {
      // get() writes the shortest form that reads back exactly, which is
      // also a JSON number, except for what JSON has no number for.
      const double d = std::strtod(value.c_str(), nullptr);
      json += std::isfinite(d) ? value : "null";
    } else {
      json += nlohmann::json(value).dump(-1, ' ', false,
                                         nlohmann::json::error_handler_t::replace);
    }
  }
  return json + "}";
}

}  // namespace rotsync::rotsyncd
