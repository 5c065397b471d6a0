// Why a token was refused: one value per cause, each with a metric label.
// Declared apart from the verifier so that the JWS layer can use it.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <string_view>

namespace rotsync::auth {

enum class Failure {
  kMissing,       // no token was sent
  kMalformed,     // not a compact JWS rotsync reads (segments, base64url, header)
  kTooLarge,      // longer than VerifyOptions::max_token_bytes
  kUnknownKey,    // no kid, a kid not in the key set, or no keys at all
  kAlgorithm,     // alg "none", unsupported, or not the key's pinned alg
  kBadSignature,  // the signature does not verify with the kid's key
  kExpired,       // now > exp + leeway
  kNotYetValid,   // now + leeway < nbf, or < iat
  kWrongAudience, // aud missing or without the expected audience
  kWrongIssuer,   // iss not among the trusted issuers
  kLifetime,      // exp <= iat, or exp - iat > max_ttl_s
  kBadClaims,     // the payload is not a claims set rotsync reads
};

// The metric label: "missing" "malformed" "too_large" "unknown_kid"
// "algorithm" "bad_signature" "expired" "not_yet_valid" "wrong_audience"
// "wrong_issuer" "lifetime" "bad_claims".
std::string_view failure_label(Failure failure);

// A refusal: its cause and a message for the client that says what is
// wrong. Messages never contain the token or any of its segments; strings
// taken from the token (kid, alg, iss) are quoted with quote() (text.h).
struct TokenError {
  Failure failure = Failure::kMalformed;
  std::string message;
};

}  // namespace rotsync::auth
