// rotsyncd's logger: one spdlog logger named "rotsyncd", writing one line per
// record, in the format config.log_format names, timestamps in UTC:
//
//   human: 2026-12-15T19:20:01.123Z info  rotsyncd: message
//          (level padded to 5 columns; control characters in the message are
//          written as \n, \r, \t, \xNN or \uNNNN so that a record is one line
//          and cannot drive the terminal; invalid UTF-8 becomes U+FFFD)
//   json:  {"ts":"2026-12-15T19:20:01.123456Z","level":"info","logger":"rotsyncd","msg":"message"}
//          (one object a line; msg is a valid JSON string whatever the
//          message holds: quotes, backslashes and control characters are
//          escaped, invalid UTF-8 becomes U+FFFD)
//
// Level names are those of --log-level: trace debug info warn error critical.
//
// The loggers are thread-safe (_mt sinks) and are not registered with
// spdlog's registry; main() may make one the default with
// spdlog::set_default_logger().
#pragma once

#include <iosfwd>
#include <memory>
#include <string>
#include <string_view>

#include <spdlog/formatter.h>
#include <spdlog/logger.h>

#include "server/config/server_config.h"

namespace rotsync::rotsyncd {

inline constexpr std::string_view kLoggerName = "rotsyncd";

// The spdlog level of a --log-level name (trace ... off). Throws
// std::invalid_argument for any other name (config::ServerConfig::validate()
// rejects those first).
spdlog::level::level_enum log_level(std::string_view name);

// A formatter writing records in `format` (see above), for any sink.
std::unique_ptr<spdlog::formatter> make_log_formatter(config::LogFormat format);

// The "rotsyncd" logger on stderr, level config.log_level, format
// config.log_format. config must be valid (validate()).
std::shared_ptr<spdlog::logger> make_logger(const config::ServerConfig& config);

// The same logger writing to `sink` instead (its formatter is replaced).
std::shared_ptr<spdlog::logger> make_logger(const config::ServerConfig& config,
                                            spdlog::sink_ptr sink);

// The same logger writing to `out`, flushed after each record (for tests);
// `out` must outlive the logger.
std::shared_ptr<spdlog::logger> make_logger(const config::ServerConfig& config,
                                            std::ostream& out);

}  // namespace rotsync::rotsyncd
