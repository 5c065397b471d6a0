#include "server/rotsyncd/logging.h"

#include <array>
#include <chrono>
#include <cstddef>
#include <ctime>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/sinks/stdout_sinks.h>

namespace rotsync::rotsyncd {
namespace {

using spdlog::memory_buf_t;

// Indexed by spdlog::level::level_enum. spdlog's own names say "warning";
// these are the --log-level words, so a log line and the setting agree.
constexpr std::array<std::string_view, 7> kLevelNames = {
    "trace", "debug", "info", "warn", "error", "critical", "off"};

void append(memory_buf_t& dest, std::string_view s) {
  dest.append(s.data(), s.data() + s.size());
}

std::string_view view(spdlog::string_view_t s) { return {s.data(), s.size()}; }

// Length of the well-formed UTF-8 sequence at s[i] (2 to 4 bytes), or 0 when
// the bytes there are not one. Well-formed as RFC 3629 has it: no overlong
// forms, no surrogates, nothing above U+10FFFF; anything else would make the
// JSON line unparsable for strict readers.
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char lead = byte(i);
  std::size_t n = 0;
  unsigned char lo = 0x80;  // the range of the second byte
  unsigned char hi = 0xBF;
  if (lead >= 0xC2 && lead <= 0xDF) {
    n = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    n = 3;
    if (lead == 0xE0) lo = 0xA0;  // overlong
    if (lead == 0xED) hi = 0x9F;  // surrogates
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    n = 4;
    if (lead == 0xF0) lo = 0x90;  // overlong
    if (lead == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (s.size() - i < n || byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
  }
  return n;
}

enum class Escape { kHuman, kJson };

void append_hex(memory_buf_t& dest, std::string_view prefix, unsigned value, int digits) {
  static constexpr char kHex[] = "0123456789abcdef";
  append(dest, prefix);
  for (int shift = 4 * (digits - 1); shift >= 0; shift -= 4) {
    dest.push_back(kHex[(value >> shift) & 0xF]);
  }
}

// The message (or logger name) made safe for one line: for kJson the body of
// a JSON string, for kHuman text without line breaks or terminal controls.
void append_escaped(memory_buf_t& dest, std::string_view s, Escape mode) {
  const bool json = mode == Escape::kJson;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      const std::size_t n = utf8_sequence(s, i);
      if (n == 0) {
        append(dest, "\xEF\xBF\xBD");  // U+FFFD, one per bad byte
        ++i;
      } else if (c == 0xC2 && static_cast<unsigned char>(s[i + 1]) < 0xA0) {
        // C1 controls: legal in JSON, but a UTF-8 terminal takes U+009B for
        // CSI, so a message could still steer whoever tails the log.
        append_hex(dest, "\\u", static_cast<unsigned char>(s[i + 1]), 4);
        i += 2;
      } else {
        append(dest, s.substr(i, n));
        i += n;
      }
      continue;
    }
    ++i;
    switch (c) {
      case '\n': append(dest, "\\n"); continue;
      case '\r': append(dest, "\\r"); continue;
      case '\t': append(dest, "\\t"); continue;
      default: break;
    }
    if (json) {
      switch (c) {
        case '"': append(dest, "\\\""); continue;
        case '\\': append(dest, "\\\\"); continue;
        case '\b': append(dest, "\\b"); continue;
        case '\f': append(dest, "\\f"); continue;
        default: break;
      }
    }
    if (c < 0x20 || c == 0x7F) {
      append_hex(dest, json ? "\\u" : "\\x", c, json ? 4 : 2);
    } else {
      dest.push_back(static_cast<char>(c));
    }
  }
}

class LineFormatter final : public spdlog::formatter {
 public:
  explicit LineFormatter(config::LogFormat log_format) : format_(log_format) {}

  void format(const spdlog::details::log_msg& msg, memory_buf_t& dest) override {
    const auto since_epoch = msg.time.time_since_epoch();
    const auto second = std::chrono::floor<std::chrono::seconds>(since_epoch);
    const auto micros =
        std::chrono::duration_cast<std::chrono::microseconds>(since_epoch - second).count();
    const std::string_view level = level_name(msg.level);

    if (format_ == config::LogFormat::kJson) {
      append(dest, "{\"ts\":\"");
      append(dest, second_text(second));
      fmt::format_to(fmt::appender(dest), ".{:06}Z\",\"level\":\"{}\",\"logger\":\"", micros,
                     level);
      append_escaped(dest, view(msg.logger_name), Escape::kJson);
      append(dest, "\",\"msg\":\"");
      append_escaped(dest, view(msg.payload), Escape::kJson);
      append(dest, "\"}\n");
    } else {
      append(dest, second_text(second));
      fmt::format_to(fmt::appender(dest), ".{:03}Z {:<5} ", micros / 1000, level);
      append_escaped(dest, view(msg.logger_name), Escape::kHuman);
      append(dest, ": ");
      append_escaped(dest, view(msg.payload), Escape::kHuman);
      dest.push_back('\n');
    }
  }

  std::unique_ptr<spdlog::formatter> clone() const override {
    return std::make_unique<LineFormatter>(format_);
  }

 private:
  static std::string_view level_name(spdlog::level::level_enum level) {
    const auto i = static_cast<std::size_t>(level);
    return i < kLevelNames.size() ? kLevelNames[i] : "?";
  }

  // "2026-12-15T19:20:01", remembered for the second it is: records come in
  // bursts, and gmtime_r is most of the cost of a line.
  std::string_view second_text(std::chrono::seconds second) {
    if (second != cached_second_ || cached_text_.empty()) {
      const auto t = static_cast<std::time_t>(second.count());
      std::tm tm{};
      if (gmtime_r(&t, &tm) == nullptr) {
        cached_text_ = "0000-00-00T00:00:00";
      } else {
        cached_text_ = fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}", tm.tm_year + 1900,
                                   tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec);
      }
      cached_second_ = second;
    }
    return cached_text_;
  }

  config::LogFormat format_;
  std::chrono::seconds cached_second_{std::numeric_limits<std::chrono::seconds::rep>::min()};
  std::string cached_text_;
};

}  // namespace

spdlog::level::level_enum log_level(std::string_view name) {
  for (std::size_t i = 0; i < kLevelNames.size(); ++i) {
    if (kLevelNames[i] == name) return static_cast<spdlog::level::level_enum>(i);
  }
  throw std::invalid_argument("unknown log level '" + std::string(name) + "'");
}

std::unique_ptr<spdlog::formatter> make_log_formatter(config::LogFormat format) {
  return std::make_unique<LineFormatter>(format);
}

std::shared_ptr<spdlog::logger> make_logger(const config::ServerConfig& config,
                                            spdlog::sink_ptr sink) {
  const spdlog::level::level_enum level = log_level(config.log_level);
  sink->set_formatter(make_log_formatter(config.log_format));
  auto logger = std::make_shared<spdlog::logger>(std::string(kLoggerName), std::move(sink));
  logger->set_level(level);
  return logger;
}

std::shared_ptr<spdlog::logger> make_logger(const config::ServerConfig& config) {
  // The plain (uncoloured) sink: colour codes would break JSON lines, and the
  // human format has no use for them in a service log. It flushes each line.
  return make_logger(config, std::make_shared<spdlog::sinks::stderr_sink_mt>());
}

std::shared_ptr<spdlog::logger> make_logger(const config::ServerConfig& config,
                                            std::ostream& out) {
  return make_logger(config, std::make_shared<spdlog::sinks::ostream_sink_mt>(out, true));
}

}  // namespace rotsync::rotsyncd
