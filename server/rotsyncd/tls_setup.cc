#include "server/rotsyncd/tls_setup.h"

#include <cstdio>
#include <memory>
#include <string>

#include <grpcpp/security/tls_certificate_provider.h>
#include <grpcpp/security/tls_credentials_options.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

namespace rotsync::rotsyncd {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct PkeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};

absl::Status problem(const std::string& setting, const std::string& path,
                     const std::string& what) {
  ERR_clear_error();
  return absl::FailedPreconditionError(setting + " " + path + ": " + what);
}

std::unique_ptr<BIO, BioFree> open_file(const std::string& path) {
  return std::unique_ptr<BIO, BioFree>(BIO_new_file(path.c_str(), "r"));
}

}  // namespace

absl::Status check_tls_files(const std::string& cert, const std::string& key,
                             const std::string& client_ca) {
  auto cert_bio = open_file(cert);
  if (!cert_bio) return problem("--tls-cert", cert, "cannot be read");
  std::unique_ptr<X509, X509Free> leaf(PEM_read_bio_X509(cert_bio.get(), nullptr, nullptr, nullptr));
  if (!leaf) return problem("--tls-cert", cert, "holds no PEM certificate");
  auto key_bio = open_file(key);
  if (!key_bio) return problem("--tls-key", key, "cannot be read");
  std::unique_ptr<EVP_PKEY, PkeyFree> pkey(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  if (!pkey) {
    return problem("--tls-key", key, "holds no unencrypted PEM private key");
  }
  if (X509_check_private_key(leaf.get(), pkey.get()) != 1) {
    return problem("--tls-key", key, "does not match the certificate in --tls-cert " + cert);
  }
  if (!client_ca.empty()) {
    auto ca_bio = open_file(client_ca);
    if (!ca_bio) return problem("--tls-client-ca", client_ca, "cannot be read");
    std::unique_ptr<X509, X509Free> ca(PEM_read_bio_X509(ca_bio.get(), nullptr, nullptr, nullptr));
    if (!ca) return problem("--tls-client-ca", client_ca, "holds no PEM certificate");
  }
  ERR_clear_error();
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<::grpc::ServerCredentials>> server_credentials(
    const config::ServerConfig& config) {
  if (config.tls_cert.empty()) return ::grpc::InsecureServerCredentials();
  if (auto s = check_tls_files(config.tls_cert, config.tls_key, config.tls_client_ca); !s.ok()) {
    return s;
  }
  const auto interval = static_cast<unsigned>(config.tls_reload_interval.count());
  std::shared_ptr<::grpc::experimental::CertificateProviderInterface> provider;
  if (config.tls_client_ca.empty()) {
    provider = std::make_shared<::grpc::experimental::FileWatcherCertificateProvider>(
        config.tls_key, config.tls_cert, interval);
  } else {
    provider = std::make_shared<::grpc::experimental::FileWatcherCertificateProvider>(
        config.tls_key, config.tls_cert, config.tls_client_ca, interval);
  }
  ::grpc::experimental::TlsServerCredentialsOptions options(provider);
  options.watch_identity_key_cert_pairs();
  if (!config.tls_client_ca.empty()) options.watch_root_certs();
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
