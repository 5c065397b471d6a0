#include "server/rotsyncd/tls_setup.h"

#include <grpcpp/security/tls_certificate_provider.h>
#include <grpcpp/security/tls_credentials_options.h>

namespace rotsync::rotsyncd {

std::shared_ptr<::grpc::ServerCredentials> server_credentials(const config::ServerConfig& config,
                                                              const TlsFiles* files) {
  if (files == nullptr) return ::grpc::InsecureServerCredentials();
  std::shared_ptr<::grpc::experimental::CertificateProviderInterface> provider;
  if (files->client_ca_path().empty()) {
    provider = std::make_shared<::grpc::experimental::FileWatcherCertificateProvider>(
        files->key_path(), files->cert_path(), TlsFiles::kGrpcRefreshSeconds);
  } else {
    provider = std::make_shared<::grpc::experimental::FileWatcherCertificateProvider>(
        files->key_path(), files->cert_path(), files->client_ca_path(),
        TlsFiles::kGrpcRefreshSeconds);
  }
  ::grpc::experimental::TlsServerCredentialsOptions options(provider);
  options.watch_identity_key_cert_pairs();
  if (!files->client_ca_path().empty()) options.watch_root_certs();
  switch (config.tls_client_auth) {
    case config::TlsClientAuth::kNone:
      options.set_cert_request_type(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
      break;
    case config::TlsClientAuth::kRequest:
      options.set_cert_request_type(GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY);
      break;
    case config::TlsClientAuth::kRequire:
      options.set_cert_request_type(GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
      break;
  }
  return ::grpc::experimental::TlsServerCredentials(options);
}

}  // namespace rotsync::rotsyncd
