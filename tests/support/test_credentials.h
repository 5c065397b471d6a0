// Keys, tokens and certificates made at test time, for tests that run a
// rotsyncd with authentication or TLS (tests/support/rotsyncd_process.h).
//
//   auto dir = TempDir::make();
//   auto keys = TestKeys::make(dir->path(), {{"ed", Algorithm::kEdDSA}});
//   auto token = keys->mint("ed", backend("game-1"));
//   auto ca = TestCa::make(dir->path(), "ca");
//   auto server = ca->issue("server", "localhost", "DNS:localhost,IP:127.0.0.1",
//                           CertUse::kServer);
//
// Keys come from rotsync::auth::generate_key (OpenSSL), the JWK Set from
// rotsync::auth::add_to_key_set, tokens from rotsync::auth::mint; the
// certificates from the openssl command-line tool (P-256 keys, 2 days).
// Nothing is reused between runs: every test makes its own.
//
// Thread-safety: one thread at a time per object.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/auth/key_set.h"
#include "server/auth/signer.h"

namespace rotsync::testing {

// A fresh directory under $TMPDIR (or /tmp), removed with everything in it
// when the object goes.
class TempDir {
 public:
  static absl::StatusOr<TempDir> make();
  TempDir(TempDir&& other) noexcept : path_(std::exchange(other.path_, {})) {}
  TempDir& operator=(TempDir&&) = delete;
  TempDir(const TempDir&) = delete;
  ~TempDir();

  const std::string& path() const noexcept { return path_; }
  // path() + "/" + name.
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  explicit TempDir(std::string path) : path_(std::move(path)) {}
  std::string path_;
};

// Writes `text` to `path` (created or truncated) with permission bits
// `mode` (applied with fchmod, whatever the umask).
absl::Status write_file(const std::string& path, const std::string& text, unsigned mode);

// Writes `text` to a temporary file next to `path`, then renames it over
// `path`: the way token and key files are replaced in production.
absl::Status replace_file(const std::string& path, const std::string& text, unsigned mode);

// A token's claims for rotsync::auth::mint: iss "rotsync-test", aud
// "rotsync", iat now, exp now + 1 h.
auth::MintRequest backend(std::string subject);
auth::MintRequest player(std::string subject, std::vector<std::string> rooms,
                         std::vector<std::string> own = {});
auth::MintRequest spectator(std::string subject, std::vector<std::string> rooms);

// The wall clock in unix seconds.
std::int64_t unix_now();

class TestKeys {
 public:
  struct Spec {
    std::string kid;
    auth::Algorithm algorithm;
  };
  // New keys, and their JWK Set written to dir/keys.jwks (mode 0600).
  static absl::StatusOr<TestKeys> make(const std::string& dir, const std::vector<Spec>& specs);

  // The JWK Set file, for rotsyncd --auth-keys.
  const std::string& jwks_path() const noexcept { return jwks_path_; }
  // A token signed by the key `kid`. now_unix_s 0 in `request` means now.
  absl::StatusOr<std::string> mint(const std::string& kid, auth::MintRequest request) const;
  // The private JWK text of `kid` (for a file `rotsync token mint --key`
  // reads).
  const std::string& private_jwk(const std::string& kid) const { return keys_.at(kid).private_jwk; }

 private:
  std::string jwks_path_;
  std::map<std::string, auth::GeneratedKey> keys_;
};

enum class CertUse { kServer, kClient };

struct CertFiles {
  std::string cert_path;  // PEM certificate
  std::string key_path;   // PEM private key (mode 0600)
};

// A certificate authority of its own (self-signed, CA:TRUE).
class TestCa {
 public:
  // dir/NAME.pem and dir/NAME.key.
  static absl::StatusOr<TestCa> make(const std::string& dir, const std::string& name);

  const std::string& cert_path() const noexcept { return files_.cert_path; }

  // A certificate signed by this CA: subject CN `common_name`,
  // subjectAltName `san` (openssl syntax, "DNS:localhost,IP:127.0.0.1";
  // empty for none), extendedKeyUsage serverAuth or clientAuth. Files
  // dir/NAME.pem and dir/NAME.key, dir being the CA's.
  absl::StatusOr<CertFiles> issue(const std::string& name, const std::string& common_name,
                                  const std::string& san, CertUse use) const;

 private:
  std::string dir_;
  CertFiles files_;
};

}  // namespace rotsync::testing
