// The fixed keys of the token fuzz target and of the seeds that feed it:
// an HS256 secret (kid "hs") and an Ed25519 key (kid "ed"), fixed test
// values that are never in use anywhere. The target verifies with the
// public key set; it signs with the private keys to fix up signatures so
// that inputs reach the claims checks.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "server/auth/key_set.h"
#include "server/auth/signer.h"

namespace rotsync::fuzz {

inline constexpr std::string_view kHsKid = "hs";
inline constexpr std::string_view kEdKid = "ed";
// 32 bytes, the minimum HS256 secret: base64url of "rotsync-fuzz-hs256-test-secret!!".
inline constexpr std::string_view kHsSecretB64 = "cm90c3luYy1mdXp6LWhzMjU2LXRlc3Qtc2VjcmV0ISE";
// RFC 8037 appendix A.1, the JOSE examples' Ed25519 key.
inline constexpr std::string_view kEdD = "nWGxne_9WmC6hEr0kuwsxERJxWl7MmkZcDusAxyuf2A";
inline constexpr std::string_view kEdX = "11qYAYKxCrfVS_7TyWQHOg7hcvPapiMlrwIaaPcHURo";

// The verifier's time: every seed token is valid at it (iat = kNow - 60,
// exp = kNow + 3600).
inline constexpr std::int64_t kNow = 1'700'000'000;
// The issuer trusted when the target's options name one.
inline constexpr std::string_view kIssuer = "rotsync-fuzz";

inline std::string public_jwks() {
  return "{\"keys\":[{\"kty\":\"oct\",\"alg\":\"HS256\",\"kid\":\"hs\",\"k\":\"" +
         std::string(kHsSecretB64) +
         "\"},{\"kty\":\"OKP\",\"crv\":\"Ed25519\",\"alg\":\"EdDSA\",\"kid\":\"ed\",\"x\":\"" +
         std::string(kEdX) + "\"}]}";
}
inline std::string hs_private_jwk() {
  return "{\"kty\":\"oct\",\"alg\":\"HS256\",\"kid\":\"hs\",\"k\":\"" + std::string(kHsSecretB64) +
         "\"}";
}
inline std::string ed_private_jwk() {
  return "{\"kty\":\"OKP\",\"crv\":\"Ed25519\",\"alg\":\"EdDSA\",\"kid\":\"ed\",\"x\":\"" +
         std::string(kEdX) + "\",\"d\":\"" + std::string(kEdD) + "\"}";
}

// Made once: parsing and key schedules are not what is being fuzzed.
struct TokenKeys {
  std::shared_ptr<const auth::KeySet> keys;
  auth::SigningKey hs;
  auth::SigningKey ed;
};

inline const TokenKeys& token_keys() {
  static const TokenKeys* k = new TokenKeys{auth::KeySet::parse(public_jwks()).value(),
                                            auth::parse_signing_jwk(hs_private_jwk()).value(),
                                            auth::parse_signing_jwk(ed_private_jwk()).value()};
  return *k;
}

}  // namespace rotsync::fuzz
