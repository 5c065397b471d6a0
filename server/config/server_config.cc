#include "server/config/server_config.h"

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "server/config/settings_table.h"

namespace rotsync::config {
namespace {

const Setting* row(std::string_view name) {
  const Setting* s = find_setting(name);
  // A misspelt name here is a bug the tests of each check find at once.
  if (s == nullptr) throw std::logic_error("no setting " + std::string(name));
  return s;
}

ConfigError error(std::vector<const Setting*> settings, std::string message) {
  return ConfigError{std::move(settings), std::move(message)};
}

// The checks that involve more than one setting, in the order a user would
// fix them: each names all of its settings.
std::optional<ConfigError> cross_check(const ServerConfig& c) {
  if (c.demo_room.size() > c.max_id_bytes) {
    return error({row("demo-room"), row("max-id-bytes")},
                 "--demo-room is '" + c.demo_room + "'; it must be at most --max-id-bytes (" +
                     std::to_string(c.max_id_bytes) + ") bytes");
  }
  return std::nullopt;
}

}  // namespace

std::optional<ConfigError> ServerConfig::validate() const {
  for (const Setting& s : settings()) {
    if (std::string message = s.check(*this); !message.empty()) {
      return error({&s}, std::move(message));
    }
  }
  return cross_check(*this);
}

}  // namespace rotsync::config
