// parse_config_text: the config file's TOML, read with toml++, into the
// text each setting's set() reads; its errors, with their lines; and that
// no input, however broken, gets it to throw, crash or hang.
#include "server/rotsyncd/settings.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "tests/server/rotsyncd/test_support.h"

namespace rotsync::rotsyncd {
namespace {

using testing::toml_line;

constexpr std::string_view kOrigin = "config file f.toml";

// name -> text, expecting the text to be read.
std::map<std::string, std::string> read_ok(std::string_view text) {
  const absl::StatusOr<std::vector<FileValue>> r = parse_config_text(text, kOrigin);
  EXPECT_TRUE(r.ok()) << r.status().message();
  std::map<std::string, std::string> out;
  if (!r.ok()) return out;
  for (const FileValue& v : *r) out[v.setting->name] = v.text;
  return out;
}

// The error message, expecting one.
std::string read_error(std::string_view text) {
  const absl::StatusOr<std::vector<FileValue>> r = parse_config_text(text, kOrigin);
  EXPECT_FALSE(r.ok()) << text;
  if (r.ok()) return "";
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string m(r.status().message());
  EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
  return m;
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

TEST(ConfigText, EveryKind) {
  const auto ok = read_ok(
      "\xEF\xBB\xBF# rotsyncd\n"
      "\n"
      "   listen = \"0.0.0.0:50051\"   # everywhere\n"
      "metrics-listen='127.0.0.1:9000'\r\n"
      "\tmax-objects-per-room = 1_000_000\n"
      "max-rooms = +20 # signed\n"
      "max-streams = 0x10\n"
      "tick-hz = 1.25e2\n"
      "log-level = \"\\u0064ebug\"\n"
      "log-format = 'json'\n"
      "\"demo-room\" = \"\"\"de\n"
      "mo\"\"\"\n"
      "insecure = true\n"
      "auth-leeway = \"90s\"\n"
      "max-connection-idle = 0\n"
      "auth-issuers = [\"https://a.example\", 'https://b.example']\n"
      "auth-backend-principals = [\n"
      "  \"matchmaker\",  # trailing comma and comments allowed\n"
      "]\n"
      "auth-keys = \"\"\n"
      "   # the end\n");
  const std::map<std::string, std::string> expected = {
      {"listen", "0.0.0.0:50051"},
      {"metrics-listen", "127.0.0.1:9000"},
      {"max-objects-per-room", "1000000"},
      {"max-rooms", "20"},
      {"max-streams", "16"},
      {"tick-hz", "125"},
      {"log-level", "debug"},
      {"log-format", "json"},
      {"demo-room", "de\nmo"},
      {"insecure", "true"},
      {"auth-leeway", "90s"},
      {"max-connection-idle", "0"},
      {"auth-issuers", "https://a.example,https://b.example"},
      {"auth-backend-principals", "matchmaker"},
      {"auth-keys", ""},
  };
  EXPECT_EQ(ok, expected);
}

TEST(ConfigText, ValuesInFileOrderWithLines) {
  const auto r = parse_config_text("tick-hz = 5\n\nlisten = \"a:1\"\nauth-issuers = []\n",
                                   kOrigin);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].setting->name, "tick-hz");
  EXPECT_EQ((*r)[0].line, 1);
  EXPECT_EQ((*r)[0].as_written, "tick-hz = 5");
  EXPECT_EQ((*r)[1].setting->name, "listen");
  EXPECT_EQ((*r)[1].line, 3);
  EXPECT_EQ((*r)[1].as_written, "listen = \"a:1\"");
  EXPECT_EQ((*r)[2].text, "");  // the empty list
  EXPECT_EQ((*r)[2].line, 4);
  EXPECT_TRUE(read_ok("").empty());
  EXPECT_TRUE(read_ok("# nothing\n\n").empty());
}

// Every row's example, written as TOML by hand (test_support), reads back
// as the example.
TEST(ConfigText, EveryExampleReadsBack) {
  for (const config::Setting& s : config::settings()) {
    const auto v = read_ok(toml_line(s, s.example) + "\n");
    EXPECT_EQ(v.at(s.name), s.example) << s.name;
    EXPECT_EQ(config_file_line(s, s.example), toml_line(s, s.example));
  }
}

// Found by the settings fuzz target: a real value too large for a 64-bit
// integer (2.6e20, from the file's 266666666666666666666.5) was written by
// config_file_line() as digits alone, which TOML reads as an integer and
// refuses; it is written as a float and reads back as itself. Values that
// fit stay as they are.
TEST(ConfigText, LargeRealValuesReadBackAsThemselves) {
  const config::Setting* s = config::find_setting("limit-rpcs-per-s");
  ASSERT_NE(s, nullptr);
  const auto v = read_ok("limit-rpcs-per-s = 266666666666666666666.5\n");
  const std::string text = v.at("limit-rpcs-per-s");
  const std::string line = config_file_line(*s, text);
  EXPECT_EQ(line, "limit-rpcs-per-s = " + text + ".0");
  EXPECT_EQ(read_ok(line + "\n").at("limit-rpcs-per-s"), text);
  EXPECT_EQ(config_file_line(*s, "9223372036854775807"), "limit-rpcs-per-s = 9223372036854775807");
  EXPECT_EQ(config_file_line(*s, "2.5"), "limit-rpcs-per-s = 2.5");
  EXPECT_EQ(read_ok(config_file_line(*s, "9223372036854775808") + "\n").at("limit-rpcs-per-s"),
            "9223372036854775808");
}

TEST(ConfigText, ErrorsNameTheLine) {
  struct Case {
    std::string text;
    int line;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"# x\n\ntick_hz = 60\n", 3, "unknown key tick_hz (did you mean tick-hz?)"},
      {"frobnicate = 1\n", 1, "unknown key frobnicate"},
      {"\"odd key\" = 1\n", 1, "unknown key \"odd key\""},
      {"\"a\\nb\" = 1\n", 1, "unknown key \"a\\nb\""},
      {"[server]\nlisten = \"a:1\"\n", 1, "tables are not supported"},
      {"max-rooms = 1\nserver.listen = \"a:1\"\n", 2, "tables are not supported"},
      {"listen = { host = \"a\" }\n", 1, "tables are not supported"},
      {"[[listen]]\n", 1, "tables are not supported"},
      {"max-rooms = [1, 2]\n", 1,
       "max-rooms = [1, 2]: max-rooms takes one value, not an array (arrays are for lists)"},
      {"max-rooms = 1\nmax-rooms = 2\n", 2, "cannot redefine existing integer 'max-rooms'"},
      {"max-rooms =\n", 1, ""},
      {"max-rooms 5\n", 1, ""},
      {"listen = \"a:1\n", 1, ""},
      {"listen = \"a\\q:1\"\n", 1, "escape"},
      {"listen = 0.0.0.0:1\n", 1,
       "(a string goes in quotes, e.g. listen = \"0.0.0.0:1\")"},
      {"log-format = json  # x\n", 1,
       "(a string goes in quotes, e.g. log-format = \"json\")"},
      {"auth-leeway = 30s\n", 1, "(a string goes in quotes, e.g. auth-leeway = \"30s\")"},
      {"auth-issuers = a\n", 1, "(a list is an array of strings, e.g. auth-issuers = [\"a\"])"},
      {"log-format = 5\n", 1,
       "log-format = 5: a string goes in quotes, e.g. log-format = \"5\""},
      {"tick-hz = \"120\"\n", 1,
       "tick-hz = \"120\": a number goes without quotes, e.g. tick-hz = 120"},
      {"tick-hz = \"fast\"\n", 1,
       "tick-hz = \"fast\": a number goes without quotes, e.g. tick-hz = 120"},
      {"tick-hz = true\n", 1, "tick-hz = true: not a number"},
      {"max-rooms = 1.5\n", 1, "max-rooms = 1.5: not a whole number"},
      {"max-rooms = 010\n", 1, "leading zero"},
      {"max-rooms = 99999999999999999999\n", 1, "not representable in 64 bits"},
      {"insecure = \"true\"\n", 1,
       "insecure = \"true\": a boolean goes without quotes, e.g. insecure = true"},
      {"insecure = 1\n", 1, "insecure = 1: not true or false"},
      {"auth-leeway = 30\n", 1,
       "auth-leeway = 30: a duration is a string with a unit, e.g. auth-leeway = \"1m\""},
      {"auth-issuers = \"a\"\n", 1,
       "auth-issuers = \"a\": a list is an array of strings, e.g. auth-issuers = "
       "[\"https://auth.example.com\", \"https://login.example.org\"]"},
      {"auth-issuers = [\"a\", 1]\n", 1, "auth-issuers = [\"a\", 1]: entries are strings"},
      {"auth-issuers = [\"\"]\n", 1, "an entry is empty"},
      {"auth-issuers = [\"a,b\"]\n", 1, "an entry contains a comma (\"a,b\")"},
      {"auth-issuers = [[\"a\"]]\n", 1, "entries are strings"},
      {"listen = 1979-05-27\n", 1, "listen = a date or time: a string goes in quotes"},
      {"listen = \"a\x01:1\"\n", 1, "control characters"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string m = read_error(c.text);
    const std::string prefix = std::string(kOrigin) + " line " + std::to_string(c.line) + ": ";
    EXPECT_EQ(m.rfind(prefix, 0), 0u) << m;
    EXPECT_CONTAINS(m, c.message);
  }
}

TEST(ConfigText, TheFirstErrorInTheFileIsReported) {
  // toml++ keeps keys sorted: zeta before alpha in the file, zeta reported.
  EXPECT_EQ(read_error("zeta = 1\nalpha = 2\n"),
            std::string(kOrigin) + " line 1: unknown key zeta");
}

// Inputs a fuzzer finds first: each is an error (or read), never a throw,
// a crash or a hang. toml++ itself refuses NULs outside strings, integers
// beyond 64 bits and arrays nested beyond 256; deep dotted keys, invalid
// UTF-8 and non-ASCII text outside strings are refused before it sees them
// (the first would overflow the stack as toml++ builds and frees the nested
// tables, the last reach undefined behaviour in it).
TEST(ConfigText, HostileInputs) {
  std::string deep_dots;
  for (int i = 0; i < 100'000; ++i) deep_dots += "a.";
  deep_dots += "a = 1\n";
  EXPECT_CONTAINS(read_error(deep_dots), "line 1: more than 256 dots on one line");
  std::string deep_inline = "listen = { ";
  for (int i = 0; i < 100'000; ++i) deep_inline += "a.";
  deep_inline += "a = 1 }\n";
  EXPECT_CONTAINS(read_error("\n" + deep_inline), "line 2: more than 256 dots");
  std::string deep_header = "[";
  for (int i = 0; i < 100'000; ++i) deep_header += "a.";
  deep_header += "a]\n";
  EXPECT_CONTAINS(read_error("\n" + deep_header), "line 2: more than 256 dots");
  // Inputs that break toml++'s assumptions (an abort, with assert()).
  EXPECT_CONTAINS(read_error("[\x02]\n"), "line 1: ");
  EXPECT_CONTAINS(read_error("max-rooms = [1, }\n"), "line 1: ");
  EXPECT_CONTAINS(read_error("  [[x]]\n"), "line 1: tables are not supported");
  // A line of a multi-line array may start with "[": an element, not a header.
  EXPECT_CONTAINS(read_error("auth-issuers = [\n  [\"a\"],\n]\n"), "entries are strings");
  // 256 dots is allowed through to toml++ (and refused as a table).
  std::string dots_256;
  for (int i = 0; i < 256; ++i) dots_256 += "a.";
  EXPECT_CONTAINS(read_error(dots_256 + "a = 1\n"), "tables are not supported");

  EXPECT_CONTAINS(read_error("max-rooms = " + std::string(100'000, '[')), "nested");
  EXPECT_CONTAINS(read_error("auth-issuers = " + std::string(100'000, '{')), "line 1: ");
  EXPECT_CONTAINS(read_error("listen = \"\xff\xfe\"\n"), "invalid UTF-8");
  EXPECT_CONTAINS(read_error(std::string("listen = \"a\0b\"\n", 15)), "line 1: ");
  EXPECT_CONTAINS(read_error(std::string("\0", 1)), "line 1: ");
  EXPECT_CONTAINS(read_error("tick-hz = 1e999\n"), "line 1: ");
  EXPECT_CONTAINS(read_error("max-rooms = -99999999999999999999\n"), "line 1: ");
  EXPECT_CONTAINS(read_error(std::string(1 << 20, 'x')), "line 1: ");
  EXPECT_CONTAINS(read_error(std::string(100'000, '\n') + "x"), "line 100001: ");
  // toml++ 3.3 tests text for whitespace with a function that reaches
  // undefined behaviour for many non-ASCII code points (é, U+FE7F;
  // marzer/tomlplusplus#190): it is given ASCII only. Outside strings and
  // comments non-ASCII text is refused (as TOML does), and invalid UTF-8 too.
  EXPECT_EQ(read_error("\xef\xb9\xbf"),
            std::string(kOrigin) + " line 1: a non-ASCII character outside a string or comment");
  EXPECT_CONTAINS(read_error("max-rooms = 1\n\xc3\xa9 = 1\n"), "line 2: a non-ASCII character");
  EXPECT_CONTAINS(read_error("max-rooms = 1 \xcc\xaa\n"), "line 1: a non-ASCII character");
  EXPECT_CONTAINS(read_error("demo-room = \"\\\xc2\xa7\"\n"), "line 1: an unknown escape");
  EXPECT_CONTAINS(read_error("demo-room = \"\"\"\\\xc2\xa7\"\"\"\n"), "an unknown escape");
  for (const char* bad : {"\xc3", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xff"}) {
    EXPECT_EQ(read_error("\n# " + std::string(bad) + "\n"),
              std::string(kOrigin) + " line 2: invalid UTF-8")
        << bad;
    EXPECT_CONTAINS(read_error("demo-room = \"" + std::string(bad) + "\"\n"), "invalid UTF-8");
  }
  // In strings and comments it reads as TOML has it, in every kind of string.
  EXPECT_EQ(read_ok("# caf\xc3\xa9\ndemo-room = \"caf\xc3\xa9\" # \xef\xb9\xbf\n").at("demo-room"),
            "caf\xc3\xa9");
  EXPECT_EQ(read_ok("demo-room = 'caf\xc3\xa9 \\ \"q\"'\n").at("demo-room"),
            "caf\xc3\xa9 \\ \"q\"");
  EXPECT_EQ(read_ok("demo-room = '''\n\xc2\xa7\\n\"\"\"x'''\n").at("demo-room"),
            "\xc2\xa7\\n\"\"\"x");
  EXPECT_EQ(read_ok("demo-room = ''''\xf0\x9f\x99\x82'''''\n").at("demo-room"),
            "'\xf0\x9f\x99\x82''");
  EXPECT_EQ(read_ok("demo-room = \"\"\"\\\n\xc2\xa7\"\"\"\n").at("demo-room"), "\xc2\xa7");
  EXPECT_EQ(read_ok("demo-room = \"\"\"a\\\n   b\xc2\xa7\"\"\"\n").at("demo-room"), "ab\xc2\xa7");
  EXPECT_EQ(read_ok("demo-room = \"\"\"\"\xc2\xa7\"\"\"\"\"\n").at("demo-room"), "\"\xc2\xa7\"\"");
  EXPECT_EQ(read_ok("demo-room = \"\\\"\xc3\xa9\\\\\"\n").at("demo-room"), "\"\xc3\xa9\\");
  EXPECT_EQ(read_ok("'demo-room' = 'x'\n").at("demo-room"), "x");
  EXPECT_CONTAINS(read_error("\"caf\xc3\xa9\".x = 1\n"), "tables are not supported");
  EXPECT_CONTAINS(read_error("listen = 'a\nb'\n"), "line 1: ");
  // Lines stay where they were.
  EXPECT_CONTAINS(read_error("demo-room = '''\n\xc3\xa9\n'''\nmax-rooms = \"\xc3\xa9\"\n"),
                  "line 4: max-rooms = \"\xc3\xa9\": a number goes without quotes");
  // A string's \u0000 is valid TOML: read, and left to the setting.
  EXPECT_EQ(read_ok("listen = \"a\\u0000b:1\"\n").at("listen"), std::string("a\0b:1", 5));
}

// Mutations of a valid file (bytes flipped, inserted, dropped): whatever
// comes out, an error of one line or values, and no exception.
TEST(ConfigText, MutatedFilesNeverThrow) {
  std::string base;
  for (const config::Setting& s : config::settings()) base += toml_line(s, s.example) + "\n";
  std::mt19937 random(20240611);  // fixed: the same inputs every run
  const std::string alphabet = "[]{}=\"'.,#\\\n\t 0aZ_-+:\x00\xff\xc3\xa9";
  int errors = 0;
  for (int round = 0; round < 2000; ++round) {
    std::string text = base;
    const int edits = 1 + static_cast<int>(random() % 8);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t at = random() % text.size();
      const char c = alphabet[random() % alphabet.size()];
      switch (random() % 3) {
        case 0: text[at] = c; break;
        case 1: text.insert(text.begin() + static_cast<std::ptrdiff_t>(at), c); break;
        default: text.erase(at, 1 + random() % 16); break;
      }
    }
    absl::StatusOr<std::vector<FileValue>> r;
    ASSERT_NO_THROW(r = parse_config_text(text, kOrigin)) << text;
    if (!r.ok()) {
      ++errors;
      const std::string m(r.status().message());
      ASSERT_EQ(m.rfind(std::string(kOrigin), 0), 0u) << m;
      ASSERT_EQ(m.find('\n'), std::string::npos) << m;
    } else {
      for (const FileValue& v : *r) ASSERT_NE(v.setting, nullptr);
    }
  }
  EXPECT_GT(errors, 100);  // the mutations do break files
}

TEST(ConfigText, DidYouMean) {
  EXPECT_EQ(did_you_mean("tick_hz", "--"), " (did you mean --tick-hz?)");
  EXPECT_EQ(did_you_mean("TICK_HZ", ""), " (did you mean tick-hz?)");
  EXPECT_EQ(did_you_mean("--Max-Rooms", ""), " (did you mean max-rooms?)");
  EXPECT_EQ(did_you_mean("frobnicate", "--"), "");
}

}  // namespace
}  // namespace rotsync::rotsyncd
