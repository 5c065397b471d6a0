// The keys that verify tokens: a JWK Set (RFC 7517 section 5), the format
// every JWT library reads and writes, of HS256 shared secrets and Ed25519
// public keys.
//
// Each key is pinned to one algorithm by its required "alg" member: a
// token is checked with the algorithm of the key its kid names, and refused
// when its header asks for another. That is what stops the classic
// confusion where an Ed25519 public key, which is public, is used as an
// HMAC secret to sign a token with "alg":"HS256".
//
// A KeySet is immutable once parsed and shared as
// std::shared_ptr<const KeySet>: any number of threads may call find() and
// Key::verify() at once. A reload is a new KeySet (Authenticator::set_keys).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <absl/container/flat_hash_map.h>
#include <absl/status/statusor.h>

#include "server/auth/crypto.h"

namespace rotsync::auth {

enum class Algorithm { kHS256, kEdDSA };

// "HS256", "EdDSA" (RFC 7518 section 3.1, RFC 8037 section 3.1).
std::string_view algorithm_name(Algorithm algorithm);
// The inverse of algorithm_name (exact, case-sensitive as JOSE is); nullopt
// for "none", "HS512", "RS256" and anything else.
std::optional<Algorithm> parse_algorithm(std::string_view name);

// Limits of a key set.
inline constexpr std::size_t kMaxKeys = 1000;
inline constexpr std::size_t kMaxKidBytes = 128;
inline constexpr std::size_t kMinHmacSecretBytes = 32;  // RFC 7518 section 3.2
inline constexpr std::size_t kMaxKeySetBytes = 1 << 20;  // JWK Set text or file

// One verification key. Immutable; holds the HMAC key schedule or the
// Ed25519 public key (never anything that can sign with an Ed25519 key).
class Key {
 public:
  // INVALID_ARGUMENT when the secret is shorter than kMinHmacSecretBytes or
  // the Ed25519 key is not 32 bytes; INTERNAL when OpenSSL fails. The kid is
  // not checked here (KeySet::parse does).
  static absl::StatusOr<std::unique_ptr<const Key>> hs256(std::string kid,
                                                          std::string_view secret);
  static absl::StatusOr<std::unique_ptr<const Key>> ed25519(std::string kid,
                                                            std::string_view public_key);

  Key(const Key&) = delete;
  Key& operator=(const Key&) = delete;

  const std::string& kid() const { return kid_; }
  Algorithm algorithm() const { return algorithm_; }

  // Whether `signature` (raw bytes, not base64url) signs `signing_input`
  // with this key's algorithm. HS256: HMAC-SHA256, compared in constant
  // time after a length check (32 bytes). EdDSA: Ed25519 (RFC 8032 PureEdDSA);
  // a signature that is not 64 bytes is false. False also when OpenSSL
  // fails. Thread-safe.
  bool verify(std::string_view signing_input, std::string_view signature) const;

 private:
  Key(std::string kid, Algorithm algorithm) : kid_(std::move(kid)), algorithm_(algorithm) {}

  std::string kid_;
  Algorithm algorithm_;
  std::unique_ptr<const crypto::Hmac256> hmac_;  // HS256
  crypto::PkeyPtr public_key_;                   // EdDSA
};

class KeySet {
 public:
  // The keys of a JWK Set text, or INVALID_ARGUMENT saying what is wrong
  // and where, e.g. "keys[2] (kid 'k3'): \"x\" is 31 bytes; an Ed25519 key
  // must be 32 bytes". The rules:
  //  - at most kMaxKeySetBytes of text; strict JSON: no duplicate member
  //    names at any depth;
  //  - the top level an object with a non-empty "keys" array of at most
  //    kMaxKeys keys, each an object with:
  //  - "kid": 1 to 128 printable ASCII characters (0x20..0x7E), unique in
  //    the set (a token names its key by it);
  //  - no "d": a JWK carrying "d" is a private key, refused ("keys[0] (kid
  //    'a'): is a private key; give rotsync the public JWK (without
  //    \"d\")"), as rotsync only verifies;
  //  - "use", if present, "sig"; "key_ops", if present, an array of strings
  //    containing "verify";
  //  - "alg" required, "HS256" or "EdDSA": the key's pinned algorithm;
  //  - HS256: "kty" "oct" and "k", base64url (strict, base64url.h) of at
  //    least 32 bytes;
  //  - EdDSA: "kty" "OKP", "crv" "Ed25519" and "x", base64url of 32 bytes.
  //  Other members are ignored. Messages never contain "k" or "d".
  // INTERNAL when OpenSSL fails; RESOURCE_EXHAUSTED when memory does.
  static absl::StatusOr<std::shared_ptr<const KeySet>> parse(std::string_view jwks_json);

  // Reads and parses the JWK Set file at `path` (symbolic links followed).
  // Errors name the path ("token key file '/etc/rotsync/keys.json': ..."):
  //  NOT_FOUND          it does not exist;
  //  PERMISSION_DENIED  it cannot be read;
  //  INVALID_ARGUMENT   not a regular file, larger than kMaxKeySetBytes, or
  //                     parse() refuses it;
  //  FAILED_PRECONDITION  it holds an HS256 secret and its mode lets group
  //                     or others read it ("... holds HS256 secrets and is
  //                     readable by other users (mode 0644): chmod 600 it"),
  //                     as ssh refuses an unprotected private key; or anyone
  //                     may write it (mode o+w), whatever it holds, since a
  //                     key added to it would be trusted. A file of Ed25519
  //                     public keys only may be world-readable (0644).
  //  other errno values through absl::ErrnoToStatus.
  static absl::StatusOr<std::shared_ptr<const KeySet>> load(const std::string& path);

  // The key with this kid (byte-exact), or nullptr.
  const Key* find(std::string_view kid) const;
  std::size_t size() const { return keys_.size(); }
  // Every kid, sorted.
  std::vector<std::string> kids() const;
  // Whether any key is an HS256 shared secret.
  bool has_shared_secrets() const { return has_shared_secrets_; }

 private:
  KeySet() = default;

  absl::flat_hash_map<std::string, std::unique_ptr<const Key>> keys_;
  bool has_shared_secrets_ = false;
};

}  // namespace rotsync::auth
