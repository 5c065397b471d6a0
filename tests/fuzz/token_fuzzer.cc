// Fuzz target: bearer tokens (server/auth: jws.h, verifier.h,
// authenticator.h, base64url.h) against a fixed key set of an HS256 and an
// EdDSA key (token_keys.h).
//
// The first byte chooses how the rest becomes a token:
//   bits 0-1  0: the bytes are the token, as a client would send them;
//             1: the same, with its third segment replaced by the HS256
//                signature of "header.payload" (so a header naming kid "hs"
//                gets past the signature check);
//             2: "HEADER\0CLAIMS": two JSON texts, base64url-encoded and
//                signed with the HS256 key;
//             3: CLAIMS: one JSON text under the header of a real key,
//                signed by it (bit 2: the EdDSA key, else HS256).
//   bit 3     the verifier trusts only the issuer "rotsync-fuzz" (else any).
// Modes 1 to 3 reach the claims checks, which nothing reads before a
// signature verifies.
//
// Invariants beyond not crashing:
//   - base64url: decode(encode(x)) == x; what decodes re-encodes to itself;
//   - parse_jws: the decoded header re-encodes to the token's first segment,
//     and signing_input is the token up to its second '.';
//   - an accepted token's principal: a subject of 1..128 bytes, an issuer,
//     the key's kid, sorted unique rooms and owners (owners holding the
//     subject), a lifetime within max_ttl, valid now;
//   - a refusal: a message that is one line of valid UTF-8 without control
//     characters and never contains the token (one of base64url and dots);
//   - the Authenticator (with its cache) answers as verify_token does, and
//     a second call of an accepted token is a cache hit.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "server/auth/authenticator.h"
#include "server/auth/base64url.h"
#include "server/auth/jws.h"
#include "server/auth/text.h"
#include "server/auth/verifier.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_text.h"
#include "tests/fuzz/token_keys.h"

namespace {

using namespace rotsync;
using rotsync::fuzz::printable_utf8;
using rotsync::fuzz::token_keys;

void check_base64url(std::string_view bytes) {
  const std::string text = auth::base64url_encode(bytes);
  const auto back = auth::base64url_decode(text);
  FUZZ_CHECK(back && *back == bytes, "base64url decode(encode(x)) == x");
  if (const auto decoded = auth::base64url_decode(bytes)) {
    FUZZ_CHECK(auth::base64url_encode(*decoded) == bytes,
               "base64url: an accepted text is the canonical encoding of its bytes");
  }
}

void check_jws(std::string_view token) {
  const auth::JwsResult r = auth::parse_jws(token);
  const auto* parts = std::get_if<auth::JwsParts>(&r);
  if (parts == nullptr) {
    FUZZ_CHECK(!std::get<auth::TokenError>(r).message.empty(), "a refusal says why");
    return;
  }
  const std::size_t dot1 = token.find('.');
  const std::size_t dot2 = token.find('.', dot1 + 1);
  FUZZ_CHECK(parts->signing_input == token.substr(0, dot2), "signing_input is header.payload");
  FUZZ_CHECK(auth::base64url_encode(parts->header_json) == token.substr(0, dot1),
             "the header re-encodes to its segment");
  FUZZ_CHECK(!parts->signature.empty(), "a parsed token has a signature");
  FUZZ_CHECK(parts->alg != "none", "alg none is refused by the parser");
}

bool sorted_unique(const std::vector<std::string>& v) {
  return std::adjacent_find(v.begin(), v.end(), std::greater_equal<>()) == v.end();
}

void check_verified(const auth::Verified& v, std::string_view token,
                    const auth::VerifyOptions& options) {
  if (!v.ok()) {
    FUZZ_CHECK(!v.message.empty(), "a refusal says why");
    FUZZ_CHECK(printable_utf8(v.message), "a refusal is one printable line of UTF-8");
    // A token of base64url and dots cannot match the words of a message,
    // and what a message quotes from it (kid, alg, iss) is shorter than it.
    if (token.size() >= 16 &&
        token.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                "0123456789-_.") == std::string_view::npos) {
      FUZZ_CHECK(v.message.find(token) == std::string::npos, "a refusal never echoes the token");
    }
    return;
  }
  const auth::Principal& p = *v.principal;
  FUZZ_CHECK(p.source == auth::Principal::Source::kToken, "a token principal");
  FUZZ_CHECK(!p.subject.empty() && p.subject.size() <= auth::kMaxIdBytes,
             "the subject is 1..128 bytes");
  FUZZ_CHECK(auth::id_problem(p.subject).empty(), "the subject follows the id rule");
  FUZZ_CHECK(!p.issuer.empty(), "the issuer is not empty");
  if (!options.issuers.empty()) FUZZ_CHECK(p.issuer == fuzz::kIssuer, "a trusted issuer");
  FUZZ_CHECK(p.key_id == fuzz::kHsKid || p.key_id == fuzz::kEdKid, "the kid of a key");
  FUZZ_CHECK(sorted_unique(p.rooms) && sorted_unique(p.owners), "sorted unique scopes");
  FUZZ_CHECK(std::binary_search(p.owners.begin(), p.owners.end(), p.subject),
             "the subject is an owner label");
  FUZZ_CHECK(p.rooms.size() <= auth::kMaxScopeEntries &&
                 p.owners.size() <= auth::kMaxScopeEntries + 1,
             "bounded scopes");
  const auth::ValidityWindow& w = v.window;
  FUZZ_CHECK(w.expires_at > w.issued_at && w.expires_at - w.issued_at <= options.max_ttl_s,
             "a positive lifetime within max_ttl");
  FUZZ_CHECK(p.expires_at == w.expires_at, "the principal expires with its token");
  FUZZ_CHECK(!auth::check_window(w, fuzz::kNow, options.leeway_s), "valid now");
  FUZZ_CHECK(p.limit_key().rfind("token:", 0) == 0, "a token's limit key");
  FUZZ_CHECK(printable_utf8(p.describe()), "describe() is printable");
}

std::string with_signature(std::string_view signing_input, const auth::SigningKey& key) {
  std::string token(signing_input);
  token += '.';
  token += auth::base64url_encode(key.sign(signing_input).value());
  return token;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned control = data[0];
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  const fuzz::TokenKeys& k = token_keys();

  check_base64url(rest);

  std::string token;
  switch (control & 3u) {
    case 0:
      token = rest;
      break;
    case 1: {
      const std::size_t dot1 = rest.find('.');
      const std::size_t dot2 = dot1 == std::string_view::npos ? dot1 : rest.find('.', dot1 + 1);
      token = dot2 == std::string_view::npos ? std::string(rest)
                                             : with_signature(rest.substr(0, dot2), k.hs);
      break;
    }
    case 2: {
      const std::size_t nul = rest.find('\0');
      const std::string_view header = rest.substr(0, nul);
      const std::string_view claims =
          nul == std::string_view::npos ? std::string_view() : rest.substr(nul + 1);
      token = with_signature(
          auth::base64url_encode(header) + "." + auth::base64url_encode(claims), k.hs);
      break;
    }
    case 3: {
      const bool ed = (control & 4u) != 0;
      const std::string header = ed ? R"({"alg":"EdDSA","kid":"ed","typ":"JWT"})"
                                    : R"({"alg":"HS256","kid":"hs","typ":"JWT"})";
      token = with_signature(auth::base64url_encode(header) + "." + auth::base64url_encode(rest),
                             ed ? k.ed : k.hs);
      break;
    }
  }

  auth::VerifyOptions options;
  if ((control & 8u) != 0) options.issuers = {std::string(fuzz::kIssuer)};

  check_jws(token);
  const auth::Verified v = auth::verify_token(*k.keys, token, fuzz::kNow, options);
  check_verified(v, token, options);

  // The same through the Authenticator, whose cache must not change answers.
  auth::AuthenticatorOptions ao;
  ao.verify = options;
  ao.cache_capacity = 4;
  ao.cache_shards = 1;
  auth::Authenticator authenticator(ao);
  authenticator.set_keys(k.keys);
  const auth::Verified a = authenticator.verify(token, fuzz::kNow);
  FUZZ_CHECK(a.ok() == v.ok(), "the Authenticator agrees with verify_token");
  if (v.ok()) {
    FUZZ_CHECK(a.principal->subject == v.principal->subject &&
                   a.principal->rooms == v.principal->rooms &&
                   a.principal->owners == v.principal->owners &&
                   a.principal->role == v.principal->role,
               "the same principal");
    const auth::Verified again = authenticator.verify(token, fuzz::kNow);
    FUZZ_CHECK(again.ok() && authenticator.stats().hits == 1, "a second call is a cache hit");
  } else {
    FUZZ_CHECK(a.failure == v.failure && a.message == v.message, "the same refusal");
  }
  return 0;
}
