// Reading one JWK (RFC 7517 section 4) of the two kinds rotsync knows:
// "oct" for HS256 (RFC 7518 section 6.4) and "OKP" Ed25519 for EdDSA
// (RFC 8037 section 2). Shared by the key set (public keys) and the signer
// (private keys), so both apply the same rules.
//
// Internal to rotsync::auth. Thread-safety: pure functions.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <nlohmann/json.hpp>

#include "server/auth/key_set.h"

namespace rotsync::auth {

// The JWK's "kid", or INVALID_ARGUMENT: "\"kid\" is required (...)",
// "\"kid\" must be a string", "\"kid\" must be 1 to 128 printable ASCII
// characters, got '...'". `jwk` must be an object.
absl::StatusOr<std::string> read_kid(const nlohmann::json& jwk);

// The key material of a JWK. Its destructor overwrites the secrets.
struct JwkMaterial {
  JwkMaterial() = default;
  JwkMaterial(JwkMaterial&&) = default;
  JwkMaterial& operator=(JwkMaterial&&) = default;
  ~JwkMaterial();

  Algorithm algorithm = Algorithm::kHS256;
  std::string secret;              // HS256: "k", decoded
  std::string public_key;          // EdDSA: "x", decoded
  std::optional<std::string> d;    // EdDSA: "d", decoded, when present
};

// Checks the JWK's "use" (if present, "sig"), "key_ops" (if present, an
// array of strings containing `op`), "alg" (required, "HS256" or "EdDSA"),
// "kty" (the alg's: "oct" or "OKP"), and the key members: "k" (at least
// 32 bytes) or "crv" ("Ed25519"), "x" and, when present, "d" (32 bytes
// each), all strict base64url. INVALID_ARGUMENT with a message that names
// the member and never quotes "k" or "d", e.g. "\"k\" is 16 bytes; HS256
// needs at least 32".
absl::StatusOr<JwkMaterial> read_jwk_material(const nlohmann::json& jwk,
                                              std::string_view op);

}  // namespace rotsync::auth
