// rotsyncd's server credentials, from its TLS settings.
//
// Without --tls-cert: plaintext (config validation allows that beyond
// loopback only with authentication configured, or --insecure). With it:
// TLS through gRPC's file-watcher certificate provider, pointed at the
// checked copies TlsFiles keeps (tls_files.h: a rotated certificate is
// served to new connections without a restart; a bad one never reaches
// gRPC). Client certificates are asked for per --tls-client-auth: none;
// request (verified against --tls-client-ca when given); require (a
// connection without one is refused in the handshake).
#pragma once

#include <memory>

#include <grpcpp/security/server_credentials.h>

#include "server/config/server_config.h"
#include "server/rotsyncd/tls_files.h"

namespace rotsync::rotsyncd {

// `files` is null exactly when config.tls_cert is empty, and outlives the
// server the credentials are used by.
std::shared_ptr<::grpc::ServerCredentials> server_credentials(const config::ServerConfig& config,
                                                              const TlsFiles* files);

}  // namespace rotsync::rotsyncd
