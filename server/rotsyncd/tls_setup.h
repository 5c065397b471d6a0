// rotsyncd's server credentials, from its TLS settings.
//
// Without --tls-cert: plaintext (config validation allows that beyond
// loopback only with authentication configured, or --insecure). With it:
// TLS through gRPC's file-watcher certificate provider, which re-reads the
// certificate chain, key and client CAs every --tls-reload-interval, so a
// rotated certificate is served to new connections without a restart
// (connections already open keep theirs). Client certificates are asked
// for per --tls-client-auth: none; request (verified against
// --tls-client-ca when given); require (a connection without one is
// refused in the handshake).
//
// The files are checked here once before the server starts (each readable
// PEM, the key matching the certificate, the CA file holding at least one
// certificate), so that a mistake stops the start with a message naming
// the file, rather than failing every handshake later. Key material is
// never logged.
#pragma once

#include <memory>

#include <absl/status/statusor.h>
#include <grpcpp/security/server_credentials.h>

#include "server/config/server_config.h"

namespace rotsync::rotsyncd {

absl::StatusOr<std::shared_ptr<::grpc::ServerCredentials>> server_credentials(
    const config::ServerConfig& config);

// Checks a PEM certificate chain, its private key and (if not empty) a CA
// bundle, as server_credentials() does. FAILED_PRECONDITION naming the
// setting and the file.
absl::Status check_tls_files(const std::string& cert, const std::string& key,
                             const std::string& client_ca);

}  // namespace rotsync::rotsyncd
