// verify_token: one bearer token, checked against a key set, to a
// Principal or the reason it is refused.
//
// The token is a JWT (RFC 7519) in compact JWS form, signed with HS256 or
// EdDSA (Ed25519) by a key of the set. The checks, in this order, the
// first that fails deciding the Failure:
//  1. empty: kMissing; longer than max_token_bytes: kTooLarge (before any
//     parsing or hashing);
//  2. the JWS rules of jws.h: kMalformed (and "alg":"none": kAlgorithm);
//  3. an alg other than HS256 or EdDSA: kAlgorithm;
//  4. no kid, or a kid the set does not hold: kUnknownKey;
//  5. the header's alg not the key's pinned alg: kAlgorithm (an HS256 token
//     "signed" with an Ed25519 public key stops here);
//  6. the signature: kBadSignature;
//  7. only then the claims, which nothing reads before the signature
//     verifies. The payload must be a JSON object without duplicate
//     members (else kBadClaims), and:
//     iss   required non-empty string (kBadClaims); when `issuers` is set,
//           one of them (kWrongIssuer);
//     sub   required, 1..128 bytes of UTF-8 without control characters;
//     aud   a string or an array of strings (kBadClaims otherwise); missing
//           or without `audience`: kWrongAudience;
//     exp, iat  required NumericDates: JSON numbers, >= 0 and below 2^53,
//           fractions floored; nbf optional, the same;
//     role  optional: "backend", "player" or "spectator"; absent is
//           spectator, the least privilege;
//     rooms optional: "*" (every room), or an array of at most 1000 room
//           ids (each 1..128 bytes of UTF-8 without control characters;
//           "*" among them means every room); absent is no room;
//     own   optional: an array of at most 1000 owner labels (the same
//           rule); the principal's owners are sub and these.
//     Other claims are ignored. A wrong JSON type is kBadClaims naming the
//     claim ("claim 'exp' must be a number"). Then, in this order:
//     exp <= iat or exp - iat > max_ttl_s: kLifetime;
//     now > exp + leeway_s: kExpired;
//     now + leeway_s < nbf, or now + leeway_s < iat: kNotYetValid.
//
// Time is unix seconds, passed in: nothing here reads a clock. Messages
// say what is wrong for the client and never contain the token, a segment
// of it, or key material; strings from the token are quoted with quote().
//
// Thread-safety: verify_token is a pure function of its arguments; any
// number of threads may call it with the same KeySet.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/auth/failure.h"
#include "server/auth/key_set.h"
#include "server/auth/principal.h"

namespace rotsync::auth {

inline constexpr std::size_t kMaxScopeEntries = 1000;  // rooms, own

struct VerifyOptions {
  std::string audience = "rotsync";
  std::vector<std::string> issuers;   // empty: any non-empty iss
  std::int64_t leeway_s = 30;         // on exp, nbf and iat; negative is 0
  std::int64_t max_ttl_s = 86400;     // exp - iat at most this
  std::size_t max_token_bytes = 4096;
};

// When a verified token may be used: its claims, unix seconds.
struct ValidityWindow {
  std::int64_t issued_at = 0;               // iat
  std::optional<std::int64_t> not_before;   // nbf
  std::int64_t expires_at = 0;              // exp
};

// The time checks of verify_token on their own (kExpired, then
// kNotYetValid), for a result verified earlier: the Authenticator's cache
// re-checks its entries with it.
std::optional<TokenError> check_window(const ValidityWindow& window,
                                       std::int64_t now_unix_s, std::int64_t leeway_s);

// Step 1 of verify_token alone (kMissing, kTooLarge): the Authenticator
// runs it before hashing the token.
std::optional<TokenError> check_size(std::string_view token, const VerifyOptions& options);

struct Verified {
  std::shared_ptr<const Principal> principal;   // set on success
  Failure failure = Failure::kMalformed;        // on failure
  std::string message;                          // on failure, for the client
  ValidityWindow window;                        // on success
  bool ok() const { return principal != nullptr; }
};

Verified verify_token(const KeySet& keys, std::string_view token,
                      std::int64_t now_unix_s, const VerifyOptions& options);

}  // namespace rotsync::auth
