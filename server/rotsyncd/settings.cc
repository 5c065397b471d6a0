#include "server/rotsyncd/settings.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/config/value_text.h"

// toml++, compiled into this file, the only one that includes it: no
// libtomlplusplus.so to install next to rotsyncd (docker/Dockerfile's
// runtime stage), and errors as values rather than exceptions.
//
// It states assumptions about its input (TOML_ASSERT_ASSUME) that some
// inputs break, "[\x02" or "[1, }", and then refuses those inputs with its
// own checks: assert() would abort on them first and, with NDEBUG, clang's
// __builtin_assume would make them undefined behaviour. So it is compiled
// here with NDEBUG unset and its assertions as no-ops, after every other
// header so that nothing else sees the change.
#define TOML_HEADER_ONLY 1
#define TOML_EXCEPTIONS 0
#define TOML_ENABLE_FORMATTERS 0
#define TOML_ASSERT(expr) static_cast<void>(0)
#pragma push_macro("NDEBUG")
#undef NDEBUG
#include <toml++/toml.h>
#pragma pop_macro("NDEBUG")

namespace rotsync::rotsyncd {
namespace {

using config::Setting;
using config::ValueKind;

// The most dots a line may have outside strings and comments (see
// ascii_toml below).
constexpr std::size_t kMaxDotsPerLine = 256;

constexpr const char* kNoTables =
    "tables are not supported ([sections], dotted keys, inline tables): settings are flat "
    "key = value lines";

// A config-file problem: "<what is wrong>", placed after "<origin> line N: ".
struct Problem {
  std::size_t line = 0;
  std::string message;
};

std::string json_quoted(std::string_view s) {
  return nlohmann::json(std::string(s))
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// Control characters escaped, so that the message stays one line.
std::string one_line(std::string_view s) {
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(u));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

bool is_bare_key(std::string_view key) {
  if (key.empty()) return false;
  for (const char c : key) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  }
  return true;
}

std::string shown_key(std::string_view key) {
  return is_bare_key(key) ? std::string(key) : json_quoted(key);
}

// A value as TOML, for messages (arrays shortened).
std::string rendered(const toml::node& node, int depth = 0) {
  if (const auto* s = node.as_string()) return json_quoted(s->get());
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* f = node.as_floating_point()) return config::real_text(f->get());
  if (const auto* b = node.as_boolean()) return config::bool_text(b->get());
  if (const auto* a = node.as_array()) {
    if (depth > 0) return "[...]";
    std::string out = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i == 4) {
        out += ", ...";
        break;
      }
      out += (i > 0 ? ", " : "") + rendered(*a->get(i), depth + 1);
    }
    return out + "]";
  }
  if (node.is_table()) return "{...}";
  return "a date or time";
}

bool is_number(ValueKind kind) { return kind == ValueKind::kWhole || kind == ValueKind::kReal; }

std::string toml_example(const Setting& s) { return config_file_line(s, s.example); }

// The value of `node` for `s` in set()'s form, or what is wrong with its
// TOML type ("" for the message means `out` holds the text).
std::string text_of(const Setting& s, const toml::node& node, std::string& out) {
  const std::string written = s.name + " = " + rendered(node);
  if (node.is_array() && s.kind != ValueKind::kList) {
    return written + ": " + s.name + " takes one value, not an array (arrays are for lists)";
  }
  switch (s.kind) {
    case ValueKind::kWhole:
    case ValueKind::kReal:
      if (const auto* i = node.as_integer()) {
        out = std::to_string(i->get());
        return "";
      }
      if (const auto* f = node.as_floating_point()) {
        if (s.kind == ValueKind::kWhole) return written + ": not a whole number";
        out = config::real_text(f->get());
        return "";
      }
      if (const auto* str = node.as_string()) {
        // The user's own number when it is one, else the row's example.
        config::ServerConfig probe;
        const bool reads = !str->get().empty() && s.set(probe, str->get()).empty();
        return written + ": a number goes without quotes, e.g. " +
               (reads ? s.name + " = " + str->get() : toml_example(s));
      }
      return written + ": not a number";
    case ValueKind::kBool:
      if (const auto* b = node.as_boolean()) {
        out = config::bool_text(b->get());
        return "";
      }
      if (node.is_string()) {
        return written + ": a boolean goes without quotes, e.g. " + s.name + " = true";
      }
      return written + ": not true or false";
    case ValueKind::kDuration:
      if (const auto* str = node.as_string()) {
        out = str->get();
        return "";
      }
      // 0 is a number in any unit: "max-connection-idle = 0" reads as it
      // would on the command line.
      if (const auto* i = node.as_integer(); i != nullptr && i->get() == 0) {
        out = "0";
        return "";
      }
      return written + ": a duration is a string with a unit, e.g. " + toml_example(s);
    case ValueKind::kList: {
      const auto* array = node.as_array();
      if (array == nullptr) {
        return written + ": a list is an array of strings, e.g. " + toml_example(s);
      }
      std::vector<std::string> entries;
      for (const toml::node& entry : *array) {
        const auto* str = entry.as_string();
        if (str == nullptr) return written + ": entries are strings, in quotes";
        if (str->get().empty()) return written + ": an entry is empty";
        if (str->get().find(',') != std::string::npos) {
          return written + ": an entry contains a comma (" + json_quoted(str->get()) + ")";
        }
        entries.push_back(str->get());
      }
      out = config::list_text(entries);
      return "";
    }
    case ValueKind::kText:
    case ValueKind::kChoice:
      break;
  }
  if (const auto* str = node.as_string()) {
    out = str->get();
    return "";
  }
  return written + ": a string goes in quotes, e.g. " + s.name + " = " +
         json_quoted(rendered(node));
}

// For a line toml++ could not read: when it is "known-key = bare words"
// for a setting that takes a string, the likely slip (30s for "30s").
std::string hint_for(std::string_view text, std::size_t line) {
  std::size_t start = 0;
  for (std::size_t n = 1; n < line; ++n) {
    start = text.find('\n', start);
    if (start == std::string_view::npos) return "";
    ++start;
  }
  std::string_view l = text.substr(start, text.find('\n', start) - start);
  l = l.substr(0, l.find('#'));
  const auto trim = [](std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
      s.remove_suffix(1);
    }
    return s;
  };
  const std::size_t eq = l.find('=');
  if (eq == std::string_view::npos) return "";
  const Setting* s = config::find_setting(trim(l.substr(0, eq)));
  const std::string_view value = trim(l.substr(eq + 1));
  if (s == nullptr || value.empty() || value.front() == '"' || value.front() == '\'' ||
      value.front() == '[' || is_number(s->kind) || s->kind == ValueKind::kBool) {
    return "";
  }
  const std::string quoted = json_quoted(value);
  if (s->kind == ValueKind::kList) {
    return " (a list is an array of strings, e.g. " + s->name + " = [" + quoted + "])";
  }
  return " (a string goes in quotes, e.g. " + s->name + " = " + quoted + ")";
}

// The length of the valid UTF-8 sequence at text[i] (2 to 4 bytes) and its
// code point; 0 when there is none (stray, overlong, surrogate, > U+10FFFF).
std::size_t utf8_at(std::string_view text, std::size_t i, std::uint32_t& cp) {
  const auto byte = [&text](std::size_t k) -> unsigned {
    return k < text.size() ? static_cast<unsigned char>(text[k]) : 0u;
  };
  const unsigned b0 = byte(i);
  std::size_t n = 0;
  unsigned lo = 0x80;
  unsigned hi = 0xBF;
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2;
    cp = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    cp = b0 & 0x0F;
    if (b0 == 0xE0) lo = 0xA0;
    if (b0 == 0xED) hi = 0x9F;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    cp = b0 & 0x07;
    if (b0 == 0xF0) lo = 0x90;
    if (b0 == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  for (std::size_t k = 1; k < n; ++k) {
    const unsigned b = byte(i + k);
    if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  return n;
}

// The text as toml++ 3.3 (Debian 12's) can be given it safely: ASCII only,
// and not too deep. Found by following where strings and comments are, as
// TOML has them (in text that is not TOML the two may disagree, but what
// toml++ gets is ASCII either way):
//
// - Its whitespace test reaches __builtin_unreachable for many non-ASCII
//   code points (é, U+FE7F, ...; marzer/tomlplusplus#190, #295), and it
//   applies it wherever whitespace may be, in strings too (after a
//   line-ending backslash). So non-ASCII text is refused outside strings and
//   comments (TOML refuses it there too), written as \u escapes in strings
//   (literal strings become basic ones: the same value), and replaced in
//   comments. Invalid UTF-8 is refused.
// - It builds and frees nested tables recursively, so "a.a.a... = 1" with
//   some ten thousand dots overflows the stack. The depth a line can reach
//   is bounded by its dots outside strings (with toml++'s own limit of 256
//   nested arrays and inline tables); settings need none.
std::optional<Problem> ascii_toml(std::string_view text, std::string& out) {
  enum class In { kCode, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };
  In in = In::kCode;
  std::size_t line = 1;
  std::size_t dots = 0;
  out.clear();
  out.reserve(text.size());
  const auto at = [&text](std::size_t k) { return k < text.size() ? text[k] : '\0'; };
  std::size_t i = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;  // a byte order mark
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (static_cast<unsigned char>(c) >= 0x80) {
      std::uint32_t cp = 0;
      const std::size_t n = utf8_at(text, i, cp);
      if (n == 0) return Problem{line, "invalid UTF-8"};
      switch (in) {
        case In::kCode:
          return Problem{line, "a non-ASCII character outside a string or comment"};
        case In::kComment:
          out += '?';
          break;
        default: {
          char escape[16];
          std::snprintf(escape, sizeof escape, cp > 0xFFFF ? "\\U%08X" : "\\u%04X",
                        static_cast<unsigned>(cp));
          out += escape;
        }
      }
      i += n - 1;
      continue;
    }
    if (c == '\n') {
      ++line;
      dots = 0;
      // A one-line string or comment ends here (unterminated: toml++'s error).
      if (in == In::kBasic || in == In::kLiteral || in == In::kComment) in = In::kCode;
      out += c;
      continue;
    }
    const bool literal = in == In::kLiteral || in == In::kMultiLiteral;
    switch (in) {
      case In::kCode:
        if (c == '#') {
          in = In::kComment;
        } else if (c == '"' || c == '\'') {
          const bool multi = at(i + 1) == c && at(i + 2) == c;
          in = c == '"' ? (multi ? In::kMultiBasic : In::kBasic)
                        : (multi ? In::kMultiLiteral : In::kLiteral);
          out += multi ? "\"\"\"" : "\"";
          if (multi) i += 2;
          continue;
        } else if (c == '.' && ++dots > kMaxDotsPerLine) {
          return Problem{line, "more than " + std::to_string(kMaxDotsPerLine) +
                                   " dots on one line (settings are flat key = value lines)"};
        }
        out += c;
        break;
      case In::kComment:
        out += c;
        break;
      case In::kBasic:
      case In::kLiteral:
        if (c == (in == In::kBasic ? '"' : '\'')) {
          in = In::kCode;
          out += '"';
        } else if (literal && (c == '\\' || c == '"')) {
          out += '\\';
          out += c;
        } else if (!literal && c == '\\') {
          // An escape: copied whole, unless what follows is not ASCII (no
          // escape is, and toml++ would test it for whitespace).
          if (static_cast<unsigned char>(at(i + 1)) >= 0x80) {
            return Problem{line, "an unknown escape (a backslash before a non-ASCII character)"};
          }
          out += c;
          if (i + 1 < text.size() && text[i + 1] != '\n') out += text[++i];
        } else {
          out += c;
        }
        break;
      case In::kMultiBasic:
      case In::kMultiLiteral: {
        const char quote = in == In::kMultiBasic ? '"' : '\'';
        if (c == quote && at(i + 1) == quote && at(i + 2) == quote) {
          // Up to two quotes of the content may precede the closing three.
          std::size_t run = 3;
          while (run < 5 && at(i + run) == quote) ++run;
          out.append(run - 3, quote);
          out += "\"\"\"";
          i += run - 1;
          in = In::kCode;
        } else if (literal && (c == '\\' || c == '"')) {
          out += '\\';
          out += c;
        } else if (!literal && c == '\\') {
          if (static_cast<unsigned char>(at(i + 1)) >= 0x80) {
            return Problem{line, "an unknown escape (a backslash before a non-ASCII character)"};
          }
          out += c;
          // The escaped character; a line-ending backslash's whitespace and
          // newline are left to the loop (which counts the lines).
          const char next = at(i + 1);
          if (i + 1 < text.size() && next != '\n' && next != ' ' && next != '\t' &&
              next != '\r') {
            out += text[++i];
          }
        } else {
          out += c;
        }
        break;
      }
    }
  }
  return std::nullopt;
}

std::vector<FileValue> read(std::string_view text, std::optional<Problem>& problem) {
  std::string ascii;
  if ((problem = ascii_toml(text, ascii))) return {};
  toml::parse_result parsed = toml::parse(ascii);
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    const std::size_t line = e.source().begin.line;
    problem = Problem{line, one_line(e.description()) + hint_for(text, line)};
    return {};
  }
  const toml::table& table = parsed.table();

  // toml++ keeps keys sorted; errors and values go in file order.
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (const auto& [key, node] : table) entries.emplace_back(&key, &node);
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const toml::source_position pa = a.first->source().begin;
    const toml::source_position pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });

  std::vector<FileValue> values;
  for (const auto& [key, node] : entries) {
    const std::size_t line = key->source().begin.line;
    if (node->is_table() || node->is_array_of_tables()) {
      problem = Problem{line, kNoTables};
      return {};
    }
    const Setting* setting = config::find_setting(key->str());
    if (setting == nullptr) {
      problem = Problem{line, "unknown key " + one_line(shown_key(key->str())) +
                                  did_you_mean(key->str(), "")};
      return {};
    }
    FileValue v;
    v.setting = setting;
    v.line = static_cast<int>(line);
    v.as_written = one_line(setting->name + " = " + rendered(*node));
    if (std::string wrong = text_of(*setting, *node, v.text); !wrong.empty()) {
      problem = Problem{line, one_line(wrong)};
      return {};
    }
    values.push_back(std::move(v));
  }
  return values;
}

}  // namespace

absl::StatusOr<std::vector<FileValue>> parse_config_text(std::string_view text,
                                                         std::string_view origin) {
  std::optional<Problem> problem;
  std::vector<FileValue> values;
  try {
    values = read(text, problem);
  } catch (const std::exception& e) {  // std::bad_alloc, in practice
    problem = Problem{0, std::string("cannot read: ") + e.what()};
  } catch (...) {
    problem = Problem{0, "cannot read"};
  }
  if (!problem) return values;
  std::string where(origin);
  if (problem->line > 0) where += " line " + std::to_string(problem->line);
  return absl::InvalidArgumentError(where + ": " + problem->message);
}

std::string config_file_line(const Setting& s, const std::string& value) {
  switch (s.kind) {
    case ValueKind::kReal: {
      // real_text() writes a large whole value positionally
      // ("266666666666666670000"); TOML reads digits alone as an integer,
      // and one beyond 64 bits is an error there, so such a value is
      // written as the float it is.
      std::int64_t as_integer;
      const char* end = value.data() + value.size();
      const auto [ptr, ec] = std::from_chars(value.data(), end, as_integer);
      const bool integer_text = !value.empty() &&
                                value.find_first_not_of("+-0123456789") == std::string::npos;
      if (integer_text && (ec != std::errc() || ptr != end)) return s.name + " = " + value + ".0";
      return s.name + " = " + value;
    }
    case ValueKind::kWhole:
    case ValueKind::kBool:
      return s.name + " = " + value;
    case ValueKind::kList: {
      std::vector<std::string> entries;
      config::read_list(value, entries);
      std::string out = s.name + " = [";
      for (std::size_t i = 0; i < entries.size(); ++i) {
        out += (i > 0 ? ", " : "") + json_quoted(entries[i]);
      }
      return out + "]";
    }
    case ValueKind::kText:
    case ValueKind::kChoice:
    case ValueKind::kDuration:
      break;
  }
  return s.name + " = " + json_quoted(value);
}

std::string did_you_mean(std::string_view name, std::string_view prefix) {
  while (!name.empty() && name.front() == '-') name.remove_prefix(1);
  std::string key;
  for (const char c : name) {
    key += c == '_' ? '-' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  const Setting* s = config::find_setting(key);
  return s != nullptr ? " (did you mean " + std::string(prefix) + s->name + "?)" : "";
}

}  // namespace rotsync::rotsyncd
