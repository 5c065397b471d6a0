#include "server/config/server_config.h"

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "server/config/host_port.h"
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

bool asks_client_certs(const ServerConfig& c) {
  return c.tls_client_auth != TlsClientAuth::kNone;
}

// The checks that involve more than one setting, in the order a user would
// fix them: each names all of its settings.
std::optional<ConfigError> cross_check(const ServerConfig& c) {
  if (c.demo_room.size() > c.max_id_bytes) {
    return error({row("demo-room"), row("max-id-bytes")},
                 "--demo-room is '" + c.demo_room + "'; it must be at most --max-id-bytes (" +
                     std::to_string(c.max_id_bytes) + ") bytes");
  }
  if (c.max_pending_commands_per_principal > c.max_pending_commands) {
    return error({row("max-pending-commands-per-principal"), row("max-pending-commands")},
                 "--max-pending-commands-per-principal is " +
                     std::to_string(c.max_pending_commands_per_principal) +
                     "; it must be at most --max-pending-commands (" +
                     std::to_string(c.max_pending_commands) + ")");
  }

  if (c.tls_cert.empty() != c.tls_key.empty()) {
    const bool cert = !c.tls_cert.empty();
    return error({row(cert ? "tls-cert" : "tls-key"), row(cert ? "tls-key" : "tls-cert")},
                 cert ? "--tls-cert needs --tls-key (the certificate's private key)"
                      : "--tls-key needs --tls-cert (the certificate chain of the key)");
  }
  if (!c.tls_client_ca.empty() && c.tls_cert.empty()) {
    return error({row("tls-client-ca"), row("tls-cert"), row("tls-key")},
                 "--tls-client-ca needs --tls-cert and --tls-key: client certificates are "
                 "only asked for over TLS");
  }
  if (asks_client_certs(c) && c.tls_client_ca.empty()) {
    return error({row("tls-client-auth"), row("tls-client-ca")},
                 std::string("--tls-client-auth ") +
                     (c.tls_client_auth == TlsClientAuth::kRequire ? "require" : "request") +
                     " needs --tls-client-ca (the CAs that sign client certificates)");
  }
  if (!c.tls_client_ca.empty() && !asks_client_certs(c)) {
    return error({row("tls-client-ca"), row("tls-client-auth")},
                 "--tls-client-ca does nothing without --tls-client-auth request or require");
  }
  if (!c.auth_backend_principals.empty() && !asks_client_certs(c)) {
    return error({row("auth-backend-principals"), row("tls-client-auth")},
                 "--auth-backend-principals needs --tls-client-auth request or require: "
                 "backends are known by their client certificates");
  }

  // Safe by default: an address beyond this machine is served only with a
  // way to tell callers apart, or when the operator says it may be open.
  const bool authentication = !c.auth_keys.empty() || asks_client_certs(c);
  if (!authentication && !c.insecure && !is_loopback_host(c.listen)) {
    return error({row("listen"), row("insecure"), row("auth-keys"), row("tls-client-auth")},
                 "--listen " + c.listen +
                     " reaches beyond this machine, but no authentication is configured: "
                     "give --auth-keys FILE (tokens) or --tls-client-auth require with "
                     "--tls-client-ca (client certificates), or pass --insecure to serve "
                     "anyone who can reach the port");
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
