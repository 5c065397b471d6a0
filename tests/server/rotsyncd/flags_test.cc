// parse_flags: the three routes, their precedence, the config file syntax,
// --help, --print-config and the one-line errors. Driven from the settings
// table where possible, so a new row is covered without a new test.
#include "server/rotsyncd/flags.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/config/settings_table.h"
#include "tests/server/rotsyncd/test_support.h"

namespace rotsync::rotsyncd {
namespace {

using config::find_setting;
using config::ServerConfig;
using config::Setting;
using config::settings;
using config::ValueKind;
using testing::Env;
using testing::Outcome;
using testing::parse;
using testing::TempDir;
using testing::toml_line;
using testing::values_of;

std::string default_of(const Setting& s) { return s.get(ServerConfig{}); }

// Expects a valid configuration and returns its values by name.
std::map<std::string, std::string> ok_values(const Outcome& o) {
  EXPECT_EQ(o.result.exit_code, kExitOk) << o.err;
  EXPECT_EQ(o.err, "");
  EXPECT_TRUE(o.result.config.has_value()) << o.err;
  if (!o.result.config) return {};
  return values_of(*o.result.config);
}

// Expects exit 2 with one line "rotsyncd: ..." on err, and returns it.
std::string usage_error(const Outcome& o) {
  EXPECT_EQ(o.result.exit_code, kExitUsage) << o.out;
  EXPECT_FALSE(o.result.config.has_value());
  EXPECT_EQ(o.out, "");
  EXPECT_EQ(o.err.rfind("rotsyncd: ", 0), 0u) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_EQ(o.err.back(), '\n');
  return o.err;
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

// The settings a route gives: flags, environment, file, each value by name.
using Values = std::map<std::string, std::string>;

Values all(const std::string& which) {  // "example" or "default"
  Values v;
  for (const Setting& s : settings()) v[s.name] = which == "example" ? s.example : default_of(s);
  return v;
}

// "--name=value" for each: the form every kind takes (a boolean's value
// cannot follow as the next argument).
std::vector<std::string> as_flags(const Values& v) {
  std::vector<std::string> args;
  for (const auto& [name, value] : v) args.push_back("--" + name + "=" + value);
  return args;
}

Env as_env(const Values& v) {
  Env e;
  for (const auto& [name, value] : v) e[find_setting(name)->env()] = value;
  return e;
}

std::string as_file(const Values& v) {
  std::string f;
  for (const auto& [name, value] : v) f += toml_line(*find_setting(name), value) + "\n";
  return f;
}

// Runs with some of: flags, environment, file (each all-example or
// all-default), and returns the values that came out.
Values layered(const Values* flags, const Values* env, const Values* file) {
  TempDir dir;
  std::vector<std::string> args;
  if (flags != nullptr) args = as_flags(*flags);
  Env e;
  if (env != nullptr) e = as_env(*env);
  if (file != nullptr) e["ROTSYNC_CONFIG"] = dir.write("rotsyncd.toml", as_file(*file));
  return ok_values(parse(args, e));
}

// --- precedence ------------------------------------------------------------

// Two values per setting (its default D and its example E) are enough to
// tell every pair apart: the higher route gives one, the lower the other,
// and then the other way round.
TEST(Precedence, NothingGivenIsTheDefault) {
  const Values d = all("default");
  EXPECT_EQ(layered(nullptr, nullptr, nullptr), d);
}

TEST(Precedence, FlagBeatsEnvironment) {
  const Values d = all("default");
  const Values e = all("example");
  EXPECT_EQ(layered(&e, &d, nullptr), e);
  EXPECT_EQ(layered(&d, &e, nullptr), d);
}

TEST(Precedence, EnvironmentBeatsFile) {
  const Values d = all("default");
  const Values e = all("example");
  EXPECT_EQ(layered(nullptr, &e, &d), e);
  EXPECT_EQ(layered(nullptr, &d, &e), d);
}

TEST(Precedence, FlagBeatsFile) {
  const Values d = all("default");
  const Values e = all("example");
  EXPECT_EQ(layered(&e, nullptr, &d), e);
  EXPECT_EQ(layered(&d, nullptr, &e), d);
}

TEST(Precedence, FileBeatsDefault) {
  const Values e = all("example");
  EXPECT_EQ(layered(nullptr, nullptr, &e), e);
}

TEST(Precedence, FlagBeatsEnvironmentAndFileTogether) {
  const Values d = all("default");
  const Values e = all("example");
  EXPECT_EQ(layered(&e, &d, &d), e);
  EXPECT_EQ(layered(&d, &e, &e), d);
  EXPECT_EQ(layered(nullptr, &e, &d), e);
}

TEST(Precedence, LastOfARepeatedFlagWins) {
  const Values d = all("default");
  const Values e = all("example");
  std::vector<std::string> args = as_flags(d);
  for (const std::string& a : as_flags(e)) args.push_back(a);
  EXPECT_EQ(ok_values(parse(args)), e);
}

// "set counts, even empty": an empty variable is a value, not an absence.
TEST(Precedence, EmptyEnvironmentVariableIsAValue) {
  for (const Setting& s : settings()) {
    SCOPED_TRACE(s.name);
    TempDir dir;
    const Env env{{s.env(), ""},
                  {"ROTSYNC_CONFIG", dir.write("f.toml", toml_line(s, s.example) + "\n")}};
    const Outcome o = parse({}, env);
    ServerConfig expected;
    if (!s.set(expected, "").empty()) {
      // Not a value of its kind: an error naming the variable, not a
      // silent fall-through to the file's value.
      EXPECT_CONTAINS(usage_error(o), "rotsyncd: " + s.env() + "=: ");
    } else if (expected.validate().has_value()) {
      const std::string err = usage_error(o);
      EXPECT_CONTAINS(err, s.flag());
      EXPECT_CONTAINS(err, "(set by " + s.env() + "=)");
    } else {
      EXPECT_EQ(ok_values(o).at(s.name), "");
    }
  }
  // The one where empty means something: metrics off.
  EXPECT_EQ(ok_values(parse({}, {{"ROTSYNC_METRICS_LISTEN", ""}})).at("metrics-listen"), "");
  EXPECT_EQ(usage_error(parse({}, {{"ROTSYNC_TICK_HZ", ""}})),
            "rotsyncd: ROTSYNC_TICK_HZ=: not a number\n");
}

TEST(Precedence, OnlyRotsyncVariablesAreRead) {
  const Outcome o = parse({});
  ASSERT_EQ(ok_values(o).size(), settings().size());
  for (const std::string& name : o.env_asked) EXPECT_EQ(name.rfind("ROTSYNC_", 0), 0u) << name;
  for (const Setting& s : settings()) {
    EXPECT_NE(std::find(o.env_asked.begin(), o.env_asked.end(), s.env()), o.env_asked.end())
        << s.env();
  }
}

// --- every setting by every route -------------------------------------------

// Each setting at its example by one route, every other setting at its
// example by flags (some examples need others: --tls-cert needs --tls-key).
// The example differs from the default, so the route reached the field.
TEST(Routes, EverySettingByEveryRoute) {
  const Values expected = all("example");
  for (const Setting& s : settings()) {
    SCOPED_TRACE(s.name);
    Values others = expected;
    others.erase(s.name);
    const std::vector<std::string> rest = as_flags(others);
    const auto with = [&rest](std::vector<std::string> args) {
      args.insert(args.end(), rest.begin(), rest.end());
      return args;
    };
    TempDir dir;
    const std::string file = dir.write("one.toml", toml_line(s, s.example) + "\n");

    if (s.kind == ValueKind::kBool) {
      ASSERT_EQ(s.example, "true");
      EXPECT_EQ(ok_values(parse(with({s.flag()}))), expected) << "--name alone";
    } else {
      EXPECT_EQ(ok_values(parse(with({s.flag(), s.example}))), expected) << "--name value";
    }
    EXPECT_EQ(ok_values(parse(with({s.flag() + "=" + s.example}))), expected) << "--name=value";
    EXPECT_EQ(ok_values(parse(with({}), {{s.env(), s.example}})), expected) << "environment";
    const Outcome by_file = parse(with({"--config", file}));
    EXPECT_EQ(ok_values(by_file), expected) << "file";
    EXPECT_EQ(by_file.result.config_file, file);
  }
}

TEST(Routes, ConfigFileNamedByFlagOrEnvironment) {
  TempDir dir;
  const std::string a = dir.write("a.toml", "max-rooms = 7\n");
  const std::string b = dir.write("b.toml", "max-rooms = 9\n");
  EXPECT_EQ(ok_values(parse({"--config", a})).at("max-rooms"), "7");
  EXPECT_EQ(ok_values(parse({"--config=" + a})).at("max-rooms"), "7");
  EXPECT_EQ(ok_values(parse({}, {{"ROTSYNC_CONFIG", a}})).at("max-rooms"), "7");
  EXPECT_EQ(ok_values(parse({"--config", b}, {{"ROTSYNC_CONFIG", a}})).at("max-rooms"), "9");
  // Empty names no file: the way to switch off a ROTSYNC_CONFIG.
  const Outcome none = parse({"--config="}, {{"ROTSYNC_CONFIG", a}});
  EXPECT_EQ(ok_values(none).at("max-rooms"), "1000");
  EXPECT_EQ(none.result.config_file, "");
  EXPECT_EQ(ok_values(parse({}, {{"ROTSYNC_CONFIG", ""}})).at("max-rooms"), "1000");
}

TEST(Routes, MissingConfigFileIsAnErrorNamingIt) {
  TempDir dir;
  const std::string missing = (dir.path() / "absent.toml").string();
  EXPECT_CONTAINS(usage_error(parse({"--config", missing})),
                  "config file " + missing + " (from --config): cannot read");
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_CONFIG", missing}})),
                  "(from ROTSYNC_CONFIG)");
  EXPECT_CONTAINS(usage_error(parse({"--config", dir.path().string()})), "is a directory");
}

// --- argv -----------------------------------------------------------------

TEST(Argv, ValueForms) {
  EXPECT_EQ(ok_values(parse({"--listen=[::1]:0"})).at("listen"), "[::1]:0");
  EXPECT_EQ(ok_values(parse({"--listen", "[::1]:0"})).at("listen"), "[::1]:0");
  EXPECT_EQ(ok_values(parse({"--metrics-listen="})).at("metrics-listen"), "");
  EXPECT_EQ(ok_values(parse({"--metrics-listen", ""})).at("metrics-listen"), "");
  EXPECT_EQ(ok_values(parse({"--tick-hz", "1.2e2"})).at("tick-hz"), "120");
  EXPECT_EQ(ok_values(parse({"--listen=a=b:1", "--insecure"})).at("listen"),
            "a=b:1");  // the first = splits
}

TEST(Argv, Errors) {
  EXPECT_EQ(usage_error(parse({"--tick-hx", "5"})),
            "rotsyncd: unknown flag --tick-hx (see rotsyncd --help)\n");
  EXPECT_CONTAINS(usage_error(parse({"--tick_hz=5"})), "unknown flag --tick_hz (did you mean --tick-hz?)");
  EXPECT_CONTAINS(usage_error(parse({"-t"})), "unknown flag -t");
  EXPECT_CONTAINS(usage_error(parse({"serve"})), "unexpected argument 'serve'");
  EXPECT_CONTAINS(usage_error(parse({"--tick-hz"})), "--tick-hz needs a value (HZ");
  EXPECT_CONTAINS(usage_error(parse({"--listen", "--tick-hz", "5"})), "--listen needs a value");
  EXPECT_CONTAINS(usage_error(parse({"--config"})), "--config needs a value (FILE");
  EXPECT_CONTAINS(usage_error(parse({"--print-config=yes"})), "--print-config takes no value");
  EXPECT_CONTAINS(usage_error(parse({"--help=1"})), "--help takes no value");
  EXPECT_EQ(usage_error(parse({"--tick-hz=abc"})), "rotsyncd: --tick-hz=abc: not a number\n");
  EXPECT_EQ(usage_error(parse({"--max-rooms", "-3"})),
            "rotsyncd: --max-rooms=-3: not a whole number (decimal digits only)\n");
  EXPECT_EQ(usage_error(parse({"--max-rooms=99999999999"})),
            "rotsyncd: --max-rooms=99999999999: out of range; it must be from 1 to 1000000\n");
  EXPECT_EQ(usage_error(parse({"--log-format=xml"})),
            "rotsyncd: --log-format=xml: not one of human, json\n");
}

TEST(Argv, EnvironmentErrorsNameTheVariable) {
  EXPECT_EQ(usage_error(parse({}, {{"ROTSYNC_TICK_HZ", "abc"}})),
            "rotsyncd: ROTSYNC_TICK_HZ=abc: not a number\n");
  // A bad variable is an error even though nothing else would have been used.
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_MAX_ROOMS", "12 "}})),
                  "ROTSYNC_MAX_ROOMS=12 : not a whole number");
}

TEST(Argv, ValidateErrorsNameTheSettingAndWhereItCameFrom) {
  const std::string by_flag = usage_error(parse({"--tick-hz", "500"}));
  EXPECT_CONTAINS(by_flag, "rotsyncd: --tick-hz is ");
  EXPECT_CONTAINS(by_flag, "from 1 to 240");
  EXPECT_CONTAINS(by_flag, "(set by --tick-hz=500)");
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_MAX_QUEUED_FRAMES", "0"}})),
                  "(set by ROTSYNC_MAX_QUEUED_FRAMES=0)");
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_LOG_LEVEL", "loud"}})),
                  "--log-level is 'loud'");
  TempDir dir;
  const std::string f = dir.write("bad.toml", "# limits\n\nmax-rooms = 0\n");
  const std::string err = usage_error(parse({"--config", f}));
  EXPECT_CONTAINS(err, "--max-rooms is 0");
  EXPECT_CONTAINS(err, "(set by config file " + f + " line 3)");
}

// --- the config file ----------------------------------------------------------

// The syntax in detail: tests/server/rotsyncd/settings_test.cc. Here: that
// the file route reads it, and how its errors are placed.
TEST(ConfigFile, ReadThroughTheFileRoute) {
  TempDir dir;
  const std::string f = dir.write("rotsyncd.toml",
                                  "\xEF\xBB\xBF# rotsyncd\n"
                                  "listen = \"0.0.0.0:50051\"   # everywhere\n"
                                  "insecure = true\r\n"
                                  "max-objects-per-room = 1_000_000\n"
                                  "tick-hz = 1.25e2\n"
                                  "log-format = 'json'\n"
                                  "auth-leeway = \"90s\"\n"
                                  "auth-issuers = [\"https://a.example\", \"https://b.example\"]\n");
  const Values v = ok_values(parse({"--config", f}));
  EXPECT_EQ(v.at("listen"), "0.0.0.0:50051");
  EXPECT_EQ(v.at("insecure"), "true");
  EXPECT_EQ(v.at("max-objects-per-room"), "1000000");
  EXPECT_EQ(v.at("tick-hz"), "125");
  EXPECT_EQ(v.at("log-format"), "json");
  EXPECT_EQ(v.at("auth-leeway"), "90s");
  EXPECT_EQ(v.at("auth-issuers"), "https://a.example,https://b.example");
}

TEST(ConfigFile, StringEscapes) {
  TempDir dir;
  // listen keeps any text validate() accepts as a host, so it shows the
  // decoded string exactly.
  const std::string f = dir.write(
      "e.toml", "insecure = true\nlisten = \"a\\\"b\\\\c\\td\\u00e9\\U0001D11E:1\"\n");
  EXPECT_EQ(ok_values(parse({"--config", f})).at("listen"),
            "a\"b\\c\td\xC3\xA9\xF0\x9D\x84\x9E:1");
  const std::string lit = dir.write("l.toml", "insecure = true\nlisten = 'x\\y\\n\"z:1'\n");
  EXPECT_EQ(ok_values(parse({"--config", lit})).at("listen"), "x\\y\\n\"z:1");
}

TEST(ConfigFile, ErrorsNameFileAndLine) {
  struct Case {
    std::string text;
    int line;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"# x\n\ntick_hz = 60\n", 3, "unknown key tick_hz (did you mean tick-hz?)"},
      {"[server]\nlisten = \"a:1\"\n", 1, "tables are not supported"},
      {"max-rooms = 1\nmax-rooms = 2\n", 2, "max-rooms"},
      {"tick-hz = \"120\"\n", 1,
       "tick-hz = \"120\": a number goes without quotes, e.g. tick-hz = 120"},
      {"listen = \"a:1\"\nmax-rooms = [1, 2]\n", 2, "takes one value, not an array"},
      // What set() refuses is placed like what TOML refuses.
      {"\nmax-rooms = -1\n", 2, "max-rooms = -1: not a whole number (decimal digits only)"},
      {"log-format = \"xml\"\n", 1, "log-format = \"xml\": not one of human, json"},
      {"auth-leeway = \"30\"\n", 1, "auth-leeway = \"30\": a duration needs a unit"},
  };
  TempDir dir;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string f = dir.write("rotsyncd.toml", c.text);
    const std::string expected_prefix =
        "rotsyncd: config file " + f + " line " + std::to_string(c.line) + ": ";
    const std::string err = usage_error(parse({"--config", f}));
    EXPECT_EQ(err.rfind(expected_prefix, 0), 0u) << err;
    EXPECT_CONTAINS(err, c.message);
  }
}

TEST(ConfigFile, SyntaxErrorsCountEvenWhenOverridden) {
  TempDir dir;
  const std::string f = dir.write("f.toml", "tick_hz = 5\n");
  EXPECT_CONTAINS(usage_error(parse({"--config", f, "--tick-hz", "5"})), "unknown key tick_hz");
}

// --- --help -------------------------------------------------------------------

TEST(Help, DocumentsEverySetting) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--help"}, {"-h"}}) {
    const Outcome o = parse(args);
    EXPECT_EQ(o.result.exit_code, kExitOk);
    EXPECT_FALSE(o.result.config.has_value());
    EXPECT_EQ(o.err, "");
    const std::string& help = o.out;
    for (const char* word : {"--config", "ROTSYNC_CONFIG", "--print-config", "--help"}) {
      EXPECT_CONTAINS(help, word);
    }
    for (const Setting& s : settings()) {
      SCOPED_TRACE(s.name);
      // The setting's own paragraph: from its flag to the next one.
      const std::string usage = s.kind == ValueKind::kBool
                                    ? s.flag() + "[=" + s.value_name + "]"
                                    : s.flag() + " " + s.value_name;
      const std::size_t start = help.find("\n  " + usage + "\n");
      ASSERT_NE(start, std::string::npos);
      const std::size_t end = help.find("\n  -", start + 1);
      const std::string block = help.substr(start, end - start);
      const std::string def = default_of(s);
      EXPECT_CONTAINS(block, "\n      Default: " + (def.empty() ? std::string("\"\" (empty)") : def) + "\n");
      EXPECT_CONTAINS(block, "\n      Valid: " + s.bounds + "\n");
      EXPECT_CONTAINS(block, s.help);
      EXPECT_CONTAINS(block, s.flag() + "=" + s.example);
      EXPECT_CONTAINS(block, s.env() + "=" + s.example);
      EXPECT_CONTAINS(block, "config file: " + toml_line(s, s.example));
    }
  }
}

TEST(Help, WinsOverEverythingElse) {
  const Outcome o = parse({"--nonsense", "--help", "--tick-hz"}, {{"ROTSYNC_TICK_HZ", "x"}});
  EXPECT_EQ(o.result.exit_code, kExitOk);
  EXPECT_CONTAINS(o.out, "Usage: rotsyncd");
  EXPECT_EQ(o.err, "");
}

// --- --print-config -------------------------------------------------------------

nlohmann::json printed(const Outcome& o) {
  EXPECT_EQ(o.result.exit_code, kExitOk) << o.err;
  EXPECT_FALSE(o.result.config.has_value());
  EXPECT_EQ(o.err, "");
  EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1);
  return nlohmann::json::parse(o.out);
}

// The printed object written back as a config file: JSON's string escapes
// are TOML's too, JSON numbers are TOML numbers.
std::string json_to_toml(const nlohmann::json& j) {
  std::string toml;
  for (const auto& [key, value] : j.items()) toml += key + " = " + value.dump() + "\n";
  return toml;
}

TEST(PrintConfig, OneObjectOfEverySettingInTableOrder) {
  const nlohmann::json j = printed(parse({"--print-config"}));
  ASSERT_TRUE(j.is_object());
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  std::vector<std::string> names;
  for (const Setting& s : settings()) names.push_back(s.name);
  std::vector<std::string> sorted_names = names;
  std::sort(sorted_names.begin(), sorted_names.end());
  EXPECT_EQ(keys, sorted_names);  // nlohmann's object is sorted
  for (const Setting& s : settings()) {
    const nlohmann::json& v = j.at(s.name);
    switch (s.kind) {
      case ValueKind::kWhole:
      case ValueKind::kReal:
        EXPECT_TRUE(v.is_number()) << s.name;
        break;
      case ValueKind::kBool:
        EXPECT_TRUE(v.is_boolean()) << s.name;
        break;
      case ValueKind::kList:
        EXPECT_TRUE(v.is_array()) << s.name;
        break;
      case ValueKind::kText:
      case ValueKind::kChoice:
      case ValueKind::kDuration:
        EXPECT_TRUE(v.is_string()) << s.name;
        break;
    }
  }
  const nlohmann::json e = printed(parse(
      {"--print-config", "--auth-issuers=a,b", "--insecure", "--auth-leeway=90s"}));
  EXPECT_EQ(e.at("auth-issuers"), nlohmann::json::array({"a", "b"}));
  EXPECT_EQ(e.at("auth-backend-principals"), nlohmann::json::array());
  EXPECT_EQ(e.at("insecure"), true);
  EXPECT_EQ(e.at("auth-leeway"), "90s");
  EXPECT_EQ(e.at("auth-max-ttl"), "24h");
  EXPECT_EQ(e.at("max-connection-idle"), "0");
  const std::string text = config_json(ServerConfig{});
  std::size_t last = 0;
  for (const std::string& name : names) {
    const std::size_t at = text.find("\"" + name + "\": ");
    ASSERT_NE(at, std::string::npos) << name;
    EXPECT_GT(at, last) << name << " out of table order";
    last = at;
  }
  EXPECT_EQ(text.rfind("{\"listen\": \"127.0.0.1:50051\", \"tick-hz\": 60, ", 0), 0u) << text;
}

TEST(PrintConfig, RoundTripsThroughAConfigFile) {
  TempDir dir;
  for (const Values& given : {all("default"), all("example")}) {
    std::vector<std::string> args = as_flags(given);
    args.push_back("--print-config");
    const nlohmann::json j = printed(parse(args));
    const std::string f = dir.write("printed.toml", json_to_toml(j));
    EXPECT_EQ(ok_values(parse({"--config", f})), given);
  }
  // Values that need care: a fractional rate, an escaped string.
  Values odd = all("default");
  odd["tick-hz"] = "59.94005994005994";
  odd["listen"] = "we\"ird\\host\t:1";
  odd["insecure"] = "true";
  odd["auth-issuers"] = "a\"b,c\\d, e ";
  std::vector<std::string> args = as_flags(odd);
  args.push_back("--print-config");
  const Outcome o = parse(args);
  const std::string f = dir.write("odd.toml", json_to_toml(printed(o)));
  EXPECT_EQ(ok_values(parse({"--config", f})), odd);
}

TEST(PrintConfig, ValidatesFirst) {
  EXPECT_CONTAINS(usage_error(parse({"--print-config", "--max-streams", "0"})),
                  "--max-streams is 0");
}

// --- the kinds by flag and environment ----------------------------------------

TEST(Kinds, BooleanFlagAloneMeansTrue) {
  EXPECT_EQ(ok_values(parse({"--insecure"})).at("insecure"), "true");
  EXPECT_EQ(ok_values(parse({"--insecure=true"})).at("insecure"), "true");
  EXPECT_EQ(ok_values(parse({"--insecure", "--insecure=false"})).at("insecure"), "false");
  EXPECT_EQ(ok_values(parse({"--insecure", "--max-rooms", "5"})).at("max-rooms"), "5");
  EXPECT_EQ(usage_error(parse({"--insecure", "false"})),
            "rotsyncd: --insecure takes its value after =: --insecure=false\n");
  EXPECT_EQ(usage_error(parse({"--insecure=yes"})),
            "rotsyncd: --insecure=yes: not true or false (nor 1 or 0)\n");
  for (const auto& [text, value] : std::map<std::string, std::string>{
           {"true", "true"}, {"1", "true"}, {"false", "false"}, {"0", "false"}}) {
    EXPECT_EQ(ok_values(parse({}, {{"ROTSYNC_INSECURE", text}})).at("insecure"), value) << text;
  }
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_INSECURE", "on"}})), "ROTSYNC_INSECURE=on: ");
  // The flag wins over the environment, as for every setting.
  EXPECT_EQ(ok_values(parse({"--insecure"}, {{"ROTSYNC_INSECURE", "0"}})).at("insecure"), "true");
}

TEST(Kinds, Durations) {
  EXPECT_EQ(ok_values(parse({"--auth-max-ttl", "7d"})).at("auth-max-ttl"), "7d");
  EXPECT_EQ(ok_values(parse({"--keepalive-time=120000ms"})).at("keepalive-time"), "2m");
  EXPECT_EQ(ok_values(parse({"--max-connection-age=0"})).at("max-connection-age"), "0");
  EXPECT_EQ(ok_values(parse({}, {{"ROTSYNC_HANDSHAKE_TIMEOUT", "250ms"}}))
                .at("handshake-timeout"),
            "250ms");
  EXPECT_EQ(usage_error(parse({"--auth-leeway=30"})),
            "rotsyncd: --auth-leeway=30: a duration needs a unit (ms, s, m, h or d), e.g. "
            "30s\n");
  EXPECT_EQ(usage_error(parse({"--keepalive-time=0"})),
            "rotsyncd: --keepalive-time=0: a duration needs a unit (ms, s, m, h or d), e.g. "
            "0s\n");
  EXPECT_EQ(usage_error(parse({"--tls-reload-interval=2500ms"})),
            "rotsyncd: --tls-reload-interval=2500ms: not a whole number of seconds\n");
  EXPECT_EQ(usage_error(parse({"--auth-max-ttl=31d"})),
            "rotsyncd: --auth-max-ttl is 31d; it must be from 1s to 30d (set by "
            "--auth-max-ttl=31d)\n");
}

TEST(Kinds, Lists) {
  EXPECT_EQ(ok_values(parse({"--auth-issuers", "a,b"})).at("auth-issuers"), "a,b");
  EXPECT_EQ(ok_values(parse({"--auth-issuers="})).at("auth-issuers"), "");
  EXPECT_EQ(ok_values(parse({}, {{"ROTSYNC_AUTH_ISSUERS", "x, y"}})).at("auth-issuers"),
            "x, y");
  EXPECT_CONTAINS(usage_error(parse({"--auth-issuers=a,,b"})),
                  "rotsyncd: --auth-issuers=a,,b: an empty entry");
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_AUTH_ISSUERS", "a,"}})),
                  "rotsyncd: ROTSYNC_AUTH_ISSUERS=a,: an empty entry");
}

// --- checks between settings, and where their settings came from -------------------

TEST(CrossChecks, NameWhereEachSettingCameFrom) {
  EXPECT_EQ(usage_error(parse({"--tls-cert", "server.pem"})),
            "rotsyncd: --tls-cert needs --tls-key (the certificate's private key) (set by "
            "--tls-cert=server.pem)\n");
  TempDir dir;
  const std::string f = dir.write("f.toml", "\nmax-pending-commands = 10\n");
  EXPECT_EQ(usage_error(parse({"--config", f},
                              {{"ROTSYNC_MAX_PENDING_COMMANDS_PER_PRINCIPAL", "20"}})),
            "rotsyncd: --max-pending-commands-per-principal is 20; it must be at most "
            "--max-pending-commands (10) (set by ROTSYNC_MAX_PENDING_COMMANDS_PER_PRINCIPAL=20, "
            "config file " + f + " line 2)\n");
  // A default at fault has no origin to name.
  EXPECT_EQ(usage_error(parse({"--max-pending-commands=10"})),
            "rotsyncd: --max-pending-commands-per-principal is 250000; it must be at most "
            "--max-pending-commands (10) (set by --max-pending-commands=10)\n");
}

TEST(SafeByDefault, ListeningBeyondLoopbackNeedsAuthenticationOrInsecure) {
  EXPECT_EQ(usage_error(parse({"--listen", "0.0.0.0:50051"})),
            "rotsyncd: --listen 0.0.0.0:50051 reaches beyond this machine, but no "
            "authentication is configured: give --auth-keys FILE (tokens) or "
            "--tls-client-auth require with --tls-client-ca (client certificates), or pass "
            "--insecure to serve anyone who can reach the port (set by "
            "--listen=0.0.0.0:50051)\n");
  EXPECT_CONTAINS(usage_error(parse({}, {{"ROTSYNC_LISTEN", "[::]:1"}})),
                  "(set by ROTSYNC_LISTEN=[::]:1)");
  EXPECT_CONTAINS(usage_error(parse({"--listen=0.0.0.0:1", "--insecure=false"})),
                  "(set by --listen=0.0.0.0:1, --insecure=false)");
  EXPECT_EQ(ok_values(parse({"--listen", "0.0.0.0:50051", "--insecure"})).at("listen"),
            "0.0.0.0:50051");
  EXPECT_EQ(ok_values(parse({"--listen", "0.0.0.0:50051"}, {{"ROTSYNC_AUTH_KEYS", "k.jwks"}}))
                .at("listen"),
            "0.0.0.0:50051");
  EXPECT_EQ(ok_values(parse({"--listen=[::]:1", "--tls-cert=c", "--tls-key=k",
                             "--tls-client-ca=ca", "--tls-client-auth=require"}))
                .at("listen"),
            "[::]:1");
  EXPECT_EQ(ok_values(parse({"--listen", "localhost:0"})).at("listen"), "localhost:0");
}

}  // namespace
}  // namespace rotsync::rotsyncd
