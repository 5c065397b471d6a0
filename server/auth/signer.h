// Signing: keys that mint tokens, for the `rotsync token keygen|mint` CLI
// and for tests. rotsyncd itself never signs; it holds only what
// verifies (key_set.h).
//
// Private JWKs (RFC 7517):
//   {"kty":"OKP","crv":"Ed25519","d":...,"x":...,"kid":...,"alg":"EdDSA"}
//   {"kty":"oct","k":...,"kid":...,"alg":"HS256"}
// with the key set's rules for kid, alg, kty, crv and the key members
// (key_set.h), "key_ops" (if present) containing "sign", and "x" matching
// "d".
//
// Thread-safety: a SigningKey is immutable after it is made; sign_token,
// sign_compact and mint may be called with one key from several threads.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <absl/status/statusor.h>

#include "server/auth/crypto.h"
#include "server/auth/key_set.h"
#include "server/auth/principal.h"

namespace rotsync::auth {

class SigningKey {
 public:
  SigningKey(SigningKey&&) noexcept;
  SigningKey& operator=(SigningKey&&) noexcept;
  ~SigningKey();

  const std::string& kid() const { return kid_; }
  Algorithm algorithm() const { return algorithm_; }

  // The raw signature of `signing_input`: 32 bytes of HMAC-SHA256 or 64 of
  // Ed25519 (deterministic, RFC 8032). INTERNAL if OpenSSL fails.
  absl::StatusOr<std::string> sign(std::string_view signing_input) const;

  // EdDSA: the raw 32-byte public key ("x"); nullopt for HS256 or when
  // OpenSSL fails.
  std::optional<std::string> ed25519_public_key() const;

 private:
  friend absl::StatusOr<SigningKey> make_signing_key(std::string kid, Algorithm algorithm,
                                                     std::string_view material);
  SigningKey(std::string kid, Algorithm algorithm);

  std::string kid_;
  Algorithm algorithm_;
  std::unique_ptr<const crypto::Hmac256> hmac_;  // HS256
  crypto::PkeyPtr private_key_;                  // EdDSA
};

// A signing key from the HS256 secret or the Ed25519 private key ("d",
// raw 32 bytes). INVALID_ARGUMENT for a secret under 32 bytes or a private
// key that is not 32; INTERNAL when OpenSSL fails. The kid is not checked.
absl::StatusOr<SigningKey> make_signing_key(std::string kid, Algorithm algorithm,
                                            std::string_view material);

// A private JWK's text to a signing key. INVALID_ARGUMENT naming the
// member ("signing key (kid 'a'): \"x\" does not match \"d\""); a public
// Ed25519 JWK (no "d") is refused. Messages never quote "k" or "d".
absl::StatusOr<SigningKey> parse_signing_jwk(std::string_view json);

// Reads and parses a private JWK file. NOT_FOUND, PERMISSION_DENIED,
// INVALID_ARGUMENT as KeySet::load; FAILED_PRECONDITION when group or
// others may read it (a private key: "chmod 600 it").
absl::StatusOr<SigningKey> load_signing_key(const std::string& path);

struct GeneratedKey {
  std::string private_jwk;  // the signing key, for `rotsync token mint`
  std::string public_jwk;   // for rotsyncd's key set; for HS256 the shared
                            // secret itself (the same as private_jwk)
};

// A new key: HS256, 32 bytes from RAND_bytes; EdDSA, an Ed25519 key pair
// (EVP_PKEY_keygen). Both JWKs carry "kid", "alg" and "use":"sig", as
// pretty-printed JSON texts. INVALID_ARGUMENT for a kid that is not 1 to
// 128 printable ASCII characters; INTERNAL when OpenSSL fails.
absl::StatusOr<GeneratedKey> generate_key(Algorithm algorithm, std::string_view kid);

// Adds a public JWK to a JWK Set text (empty or whitespace-only text: a
// new set). The result is the new set, pretty-printed with sorted members
// (2-space indent, a final newline), and is checked with KeySet::parse, so
// what it returns loads. ALREADY_EXISTS if the kid is in the set;
// INVALID_ARGUMENT if either text is not what it should be, or the JWK
// carries "d".
absl::StatusOr<std::string> add_to_key_set(std::string_view jwks_json,
                                           std::string_view public_jwk);

// The compact JWS of `claims_json` (a JSON object text without duplicate
// members, signed as given, byte for byte) with the header
// {"alg":...,"kid":...,"typ":"JWT"}. INVALID_ARGUMENT if the claims are not
// such an object.
absl::StatusOr<std::string> sign_token(const SigningKey& key, std::string_view claims_json);

// The lower level: BASE64URL(header_json) '.' BASE64URL(payload) '.'
// BASE64URL(signature), both texts signed as given, unchecked (the RFC
// known-answer tests sign headers without "kid").
absl::StatusOr<std::string> sign_compact(const SigningKey& key, std::string_view header_json,
                                         std::string_view payload);

struct MintRequest {
  std::string issuer = "rotsync-cli";
  std::string audience = "rotsync";
  std::string subject;
  Role role = Role::kPlayer;
  std::vector<std::string> rooms;  // {"*"}: every room ("rooms":"*")
  std::vector<std::string> own;
  std::int64_t now_unix_s = 0;     // iat
  std::int64_t ttl_s = 3600;       // exp = now + ttl
  std::optional<std::int64_t> not_before;
};

// A token for `request`: claims iss, aud, sub, role, iat, exp, and nbf,
// rooms and own when given. INVALID_ARGUMENT naming the field when the
// request could not verify: an empty issuer or audience, a subject, room
// or label that breaks the id rule (verifier.h), more than 1000 rooms or
// labels, now < 0, ttl_s <= 0, or times at or beyond 2^53.
absl::StatusOr<std::string> mint(const SigningKey& key, const MintRequest& request);

}  // namespace rotsync::auth
