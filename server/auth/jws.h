// Compact JWS (RFC 7515 section 7.1) parsing: the token's three segments,
// decoded and checked, before any key is looked at.
//
//   BASE64URL(header) '.' BASE64URL(payload) '.' BASE64URL(signature)
//
// The rules (each refusal is Failure::kMalformed unless said otherwise):
//  - exactly three segments; the header and the signature non-empty; each
//    strict base64url (base64url.h: no padding, no '+' '/', no whitespace,
//    canonical last character);
//  - the header a JSON object without duplicate members (strict_json.h),
//    with a string "alg"; "kid" optional, a string when present; "typ", if
//    present, "JWT" in any case; "crit" refused (no extension is
//    understood, RFC 7515 section 4.1.11), "b64" refused (RFC 7797
//    unencoded payloads are not supported);
//  - "alg":"none" is refused here as Failure::kAlgorithm, whether or not a
//    signature follows, so that every unsigned-token attempt is counted as
//    an algorithm refusal;
//  - header members that point at keys ("jwk", "jku", "x5u", "x5c") are
//    ignored: the key is only ever the key set's key for "kid".
// The payload is not looked at here: claims are read only after the
// signature verifies (verifier.h).
//
// Thread-safety: pure functions.
#pragma once

#include <concepts>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

#include "server/auth/failure.h"

namespace rotsync::auth {

struct JwsParts {
  std::string header_json;         // decoded header
  std::string payload;             // decoded payload bytes
  std::string signature;           // decoded signature bytes
  std::string_view signing_input;  // "header.payload" as sent: a view into
                                   // the token given to parse_jws
  std::string alg;                 // header "alg"
  bool has_kid = false;
  std::string kid;                 // header "kid", when has_kid
};

using JwsResult = std::variant<JwsParts, TokenError>;

// The parts of `token`, or why it is refused. The result's signing_input
// views into `token`, which must outlive it.
JwsResult parse_jws(std::string_view token);

// A temporary std::string would leave signing_input dangling.
template <typename T>
  requires std::same_as<std::remove_cvref_t<T>, std::string> &&
           (!std::is_lvalue_reference_v<T>)
JwsResult parse_jws(T&& token) = delete;

}  // namespace rotsync::auth
