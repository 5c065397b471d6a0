#include "server/auth/verifier.h"

#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/auth/base64url.h"
#include "server/auth/signer.h"
#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::ed_private_jwk;
using testing::ed_public_jwk;
using testing::good_claims;
using testing::hs_jwk;
using testing::json;
using testing::kNow;

class VerifyTest : public ::testing::Test {
 protected:
  std::shared_ptr<const KeySet> keys = testing::key_set(
      {hs_jwk("hs-1"), ed_public_jwk("ed-1"), ed_public_jwk("ed-2", testing::kEdX2)});
  SigningKey hs = testing::signing_key(hs_jwk("hs-1"));
  SigningKey ed = testing::signing_key(ed_private_jwk("ed-1"));
  VerifyOptions options;

  Verified verify(std::string_view token, std::int64_t now = kNow) const {
    return verify_token(*keys, token, now, options);
  }
  Verified with_claims(const json& claims, std::int64_t now = kNow) const {
    return verify(testing::token(ed, claims), now);
  }
  // A good token of exactly `size` bytes, signed by ed-1: its header and
  // claims padded (base64url lengths skip every 4k+1, hence both).
  std::string token_of_size(std::size_t size) const {
    const auto b64_len = [](std::size_t n) { return (n * 4 + 2) / 3; };
    for (std::size_t hpad = 0; hpad < 4; ++hpad) {
      const std::string header =
          json{{"alg", "EdDSA"}, {"kid", "ed-1"}, {"x", std::string(hpad, 'h')}}.dump();
      json c = good_claims();
      c["pad"] = "";
      const std::size_t base = c.dump().size();
      for (std::size_t k = 0; k < size; ++k) {
        const std::size_t len = b64_len(header.size()) + 1 + b64_len(base + k) + 1 + 86;
        if (len > size) break;
        if (len == size) {
          c["pad"] = std::string(k, 'p');
          return signed_raw(ed, header, c.dump());
        }
      }
    }
    ADD_FAILURE() << "no token of " << size << " bytes";
    return {};
  }
  // The principal of a token with these claims, which must be accepted
  // (a refusal fails the test and gives an empty principal).
  Principal accepted(const json& claims, std::int64_t now = kNow) const {
    const Verified v = with_claims(claims, now);
    if (!v.ok()) {
      ADD_FAILURE() << "refused: " << v.message;
      return {};
    }
    return *v.principal;
  }
  // A token signed over exact header and payload texts.
  std::string signed_raw(const SigningKey& key, std::string_view header,
                         std::string_view payload) const {
    return testing::compact(key, header, payload);
  }
};

// The refusal: its Failure and whole message, and that the message holds
// neither the token nor a segment of it.
#define EXPECT_REFUSED(token_expr, want_failure, want_message)                   \
  do {                                                                          \
    const std::string token_ = (token_expr);                                    \
    const Verified v_ = verify(token_);                                         \
    EXPECT_FALSE(v_.ok());                                                      \
    EXPECT_EQ(failure_label(v_.failure), failure_label(want_failure));          \
    EXPECT_EQ(v_.message, (want_message));                                      \
    EXPECT_TRUE(testing::leaks_nothing(v_.message, token_));                    \
  } while (0)

#define EXPECT_CLAIMS_REFUSED(claims_expr, want_failure, want_message)           \
  EXPECT_REFUSED(testing::token(ed, (claims_expr)), want_failure, want_message)

TEST_F(VerifyTest, AcceptsAGoodTokenOfEitherAlgorithm) {
  for (const SigningKey* key : {&hs, &ed}) {
    const Verified v = verify(testing::token(*key, good_claims()));
    ASSERT_TRUE(v.ok()) << v.message;
    const Principal& p = *v.principal;
    EXPECT_EQ(p.source, Principal::Source::kToken);
    EXPECT_EQ(p.role, Role::kPlayer);
    EXPECT_EQ(p.subject, "alice");
    EXPECT_EQ(p.issuer, "game");
    EXPECT_EQ(p.key_id, key->kid());
    EXPECT_FALSE(p.all_rooms);
    EXPECT_EQ(p.rooms, (std::vector<std::string>{"r1", "r2"}));
    EXPECT_EQ(p.owners, (std::vector<std::string>{"alice", "team-a"}));
    EXPECT_EQ(p.expires_at, kNow + 3600);
    EXPECT_EQ(v.window.issued_at, kNow - 10);
    EXPECT_EQ(v.window.expires_at, kNow + 3600);
    EXPECT_FALSE(v.window.not_before.has_value());
    EXPECT_TRUE(v.message.empty());
  }
}

// Steps 1 to 6: the token itself.

TEST_F(VerifyTest, Missing) {
  EXPECT_REFUSED("", Failure::kMissing, "no token was given");
}

TEST_F(VerifyTest, SizeCapComesFirst) {
  const std::string at_cap = token_of_size(4096);
  ASSERT_EQ(at_cap.size(), 4096u);
  EXPECT_TRUE(verify(at_cap).ok()) << verify(at_cap).message;
  // At the cap, a bad signature is found: the token got that far.
  std::string flipped = at_cap;
  flipped[flipped.size() - 5] = flipped[flipped.size() - 5] == 'A' ? 'B' : 'A';
  EXPECT_REFUSED(flipped, Failure::kBadSignature,
                 "token signature does not verify with key 'ed-1'");
  // One byte more, validly signed, is refused for its size alone.
  const std::string over = token_of_size(4097);
  ASSERT_EQ(over.size(), 4097u);
  EXPECT_REFUSED(over, Failure::kTooLarge, "token is 4097 bytes; the maximum is 4096");
  // Before any parsing: garbage of that size is too large, not malformed.
  EXPECT_REFUSED(std::string(5000, '.'), Failure::kTooLarge,
                 "token is 5000 bytes; the maximum is 4096");
  options.max_token_bytes = 100;
  const std::string normal = testing::token(ed, good_claims());
  EXPECT_REFUSED(normal, Failure::kTooLarge,
                 "token is " + std::to_string(normal.size()) + " bytes; the maximum is 100");
}

TEST_F(VerifyTest, AlgNone) {
  const std::string payload = base64url_encode(good_claims().dump());
  const std::string none = base64url_encode(R"({"alg":"none","kid":"hs-1"})");
  EXPECT_REFUSED(none + "." + payload + ".", Failure::kAlgorithm,
                 "token alg 'none' (an unsigned token) is never accepted");
  // With the signature of the same input by the kid's key.
  const std::string signed_none = signed_raw(hs, R"({"alg":"none","kid":"hs-1"})",
                                             good_claims().dump());
  EXPECT_REFUSED(signed_none, Failure::kAlgorithm,
                 "token alg 'none' (an unsigned token) is never accepted");
}

TEST_F(VerifyTest, UnsupportedAlgorithms) {
  for (const char* alg : {"HS512", "RS256", "ES256", "PS256", "hs256", "EDDSA", ""}) {
    const std::string t = signed_raw(
        hs, json{{"alg", alg}, {"kid", "hs-1"}}.dump(), good_claims().dump());
    EXPECT_REFUSED(t, Failure::kAlgorithm,
                   "token alg '" + std::string(alg) +
                       "' is not supported; rotsync accepts HS256 and EdDSA");
  }
  EXPECT_REFUSED(signed_raw(hs, R"({"kid":"hs-1"})", good_claims().dump()),
                 Failure::kMalformed, "token header has no \"alg\"");
}

TEST_F(VerifyTest, KidRequiredAndKnown) {
  EXPECT_REFUSED(signed_raw(hs, R"({"alg":"HS256","typ":"JWT"})", good_claims().dump()),
                 Failure::kUnknownKey,
                 "token header has no \"kid\"; rotsync needs it to choose the key");
  EXPECT_REFUSED(signed_raw(hs, R"({"alg":"HS256","kid":"hs-9"})", good_claims().dump()),
                 Failure::kUnknownKey, "no token key has kid 'hs-9'");
  // An attacker's kid is shown safely: escaped, and cut at 64 bytes.
  const std::string long_kid = std::string(100, 'K') + "\n\x1B[2J";
  const Verified v = verify(signed_raw(hs, json{{"alg", "HS256"}, {"kid", long_kid}}.dump(),
                                       good_claims().dump()));
  EXPECT_EQ(v.failure, Failure::kUnknownKey);
  EXPECT_EQ(v.message, "no token key has kid '" + std::string(64, 'K') + "'...");
  const Verified ctl = verify(signed_raw(hs, json{{"alg", "HS256"}, {"kid", "a\nb"}}.dump(),
                                         good_claims().dump()));
  EXPECT_EQ(ctl.message, "no token key has kid 'a\\x0ab'");
}

// The classic confusion: the verifier is told "HS256" and uses the
// Ed25519 key's public bytes as the HMAC secret, which the attacker knows.
// Each form an HMAC implementation might take the "key" in is tried.
TEST_F(VerifyTest, HmacWithAnEd25519PublicKeyIsRefused) {
  const std::string raw = base64url_decode(testing::kEdX).value();
  const std::vector<std::string> secrets = {
      raw, std::string(testing::kEdX), ed_public_jwk("ed-1").dump(),
      json{{"keys", {ed_public_jwk("ed-1")}}}.dump()};
  for (const std::string& secret : secrets) {
    const SigningKey forged = make_signing_key("ed-1", Algorithm::kHS256, secret).value();
    EXPECT_REFUSED(testing::token(forged, good_claims()), Failure::kAlgorithm,
                   "token alg 'HS256' is not the algorithm of key 'ed-1' (EdDSA)");
  }
}

TEST_F(VerifyTest, EdDsaTokenForAnHs256KeyIsRefused) {
  const SigningKey ed_as_hs =
      make_signing_key("hs-1", Algorithm::kEdDSA, base64url_decode(testing::kEdD).value())
          .value();
  EXPECT_REFUSED(testing::token(ed_as_hs, good_claims()), Failure::kAlgorithm,
                 "token alg 'EdDSA' is not the algorithm of key 'hs-1' (HS256)");
}

TEST_F(VerifyTest, SignedByAnotherKeyOfTheSameKind) {
  // ed-2 is a different Ed25519 key; the token is signed with ed-1's.
  const SigningKey wrong =
      make_signing_key("ed-2", Algorithm::kEdDSA, base64url_decode(testing::kEdD).value())
          .value();
  EXPECT_REFUSED(testing::token(wrong, good_claims()), Failure::kBadSignature,
                 "token signature does not verify with key 'ed-2'");
  const SigningKey other_secret =
      make_signing_key("hs-1", Algorithm::kHS256, std::string(32, 'z')).value();
  EXPECT_REFUSED(testing::token(other_secret, good_claims()), Failure::kBadSignature,
                 "token signature does not verify with key 'hs-1'");
}

TEST_F(VerifyTest, TamperedPayload) {
  for (const SigningKey* key : {&hs, &ed}) {
    const std::string good = testing::token(*key, good_claims());
    json promoted = good_claims();
    promoted["role"] = "backend";
    const std::vector<std::string> s = testing::segments(good);
    const std::string forged = s[0] + "." + base64url_encode(promoted.dump()) + "." + s[2];
    EXPECT_REFUSED(forged, Failure::kBadSignature,
                   "token signature does not verify with key '" + key->kid() + "'");
  }
}

TEST_F(VerifyTest, EveryBitOfTheSignatureCounts) {
  for (const SigningKey* key : {&hs, &ed}) {
    const std::vector<std::string> s = testing::segments(testing::token(*key, good_claims()));
    const std::string sig = base64url_decode(s[2]).value();
    for (std::size_t bit = 0; bit < sig.size() * 8; ++bit) {
      std::string flipped = sig;
      flipped[bit / 8] = static_cast<char>(flipped[bit / 8] ^ (1 << (bit % 8)));
      const Verified v = verify(s[0] + "." + s[1] + "." + base64url_encode(flipped));
      ASSERT_EQ(v.failure, Failure::kBadSignature) << key->kid() << " bit " << bit;
      ASSERT_FALSE(v.ok());
    }
    // Truncated by a byte, extended by a byte, cut to nothing but one byte.
    for (const std::string& other : {sig.substr(0, sig.size() - 1), sig + '\0', sig.substr(0, 1)}) {
      EXPECT_REFUSED(s[0] + "." + s[1] + "." + base64url_encode(other), Failure::kBadSignature,
                     "token signature does not verify with key '" + key->kid() + "'");
    }
  }
}

TEST_F(VerifyTest, StrictBase64url) {
  const std::vector<std::string> s = testing::segments(testing::token(ed, good_claims()));
  const std::string sig_error = "token signature is not base64url (RFC 4648 section 5, unpadded)";
  EXPECT_REFUSED(s[0] + "." + s[1] + "." + s[2] + "==", Failure::kMalformed, sig_error);
  EXPECT_REFUSED(s[0] + "=." + s[1] + "." + s[2], Failure::kMalformed,
                 "token header is not base64url (RFC 4648 section 5, unpadded)");
  EXPECT_REFUSED(s[0] + "." + s[1] + " ." + s[2], Failure::kMalformed,
                 "token payload is not base64url (RFC 4648 section 5, unpadded)");
  EXPECT_REFUSED(s[0] + "." + s[1] + "." + s[2] + "\n", Failure::kMalformed, sig_error);
  std::string plus = s[2];
  for (char& c : plus) {
    if (c == '-') c = '+';
    if (c == '_') c = '/';
  }
  if (plus != s[2]) {
    EXPECT_REFUSED(s[0] + "." + s[1] + "." + plus, Failure::kMalformed, sig_error);
  }
  // The same signature bytes with a non-canonical last character.
  std::string loose = s[2];
  loose.back() = static_cast<char>(loose.back() + 1);
  EXPECT_REFUSED(s[0] + "." + s[1] + "." + loose, Failure::kMalformed, sig_error);
  EXPECT_REFUSED(s[0] + ".." + s[2], Failure::kBadSignature,
                 "token signature does not verify with key 'ed-1'");
  EXPECT_REFUSED("." + s[1] + "." + s[2], Failure::kMalformed, "token header segment is empty");
  EXPECT_REFUSED(s[0] + "." + s[1] + ".", Failure::kMalformed,
                 "token signature segment is empty");
  EXPECT_REFUSED(s[0] + "." + s[1], Failure::kMalformed,
                 "token must be 3 base64url segments separated by '.' (a compact JWS), got 2");
  EXPECT_REFUSED(s[0] + "." + s[1] + "." + s[2] + "." + s[2], Failure::kMalformed,
                 "token must be 3 base64url segments separated by '.' (a compact JWS), got 4");
}

TEST_F(VerifyTest, HeaderRules) {
  const std::string claims = good_claims().dump();
  EXPECT_REFUSED(signed_raw(ed, R"({"alg":"EdDSA","kid":"ed-1","alg":"EdDSA"})", claims),
                 Failure::kMalformed, "token header has a duplicate member 'alg'");
  EXPECT_REFUSED(signed_raw(ed, R"(["EdDSA","ed-1"])", claims), Failure::kMalformed,
                 "token header must be a JSON object");
  EXPECT_REFUSED(signed_raw(ed, R"({"alg":"EdDSA","kid":"ed-1","typ":"JWS"})", claims),
                 Failure::kMalformed, "token header \"typ\" must be \"JWT\", got 'JWS'");
  EXPECT_REFUSED(signed_raw(ed, R"({"alg":"EdDSA","kid":"ed-1","crit":["x"],"x":1})", claims),
                 Failure::kMalformed,
                 "token header has \"crit\": rotsync understands no JWS extension (RFC 7515 "
                 "section 4.1.11)");
  EXPECT_TRUE(verify(signed_raw(ed, R"({"alg":"EdDSA","kid":"ed-1"})", claims)).ok());
  EXPECT_TRUE(verify(signed_raw(ed, R"({"kid":"ed-1","typ":"jwt","alg":"EdDSA"})", claims)).ok());
}

// Claims are read only once the signature verifies: a token whose
// signature fails is bad_signature whatever its claims say.
TEST_F(VerifyTest, ClaimsAreNotReadBeforeTheSignature) {
  json expired = good_claims();
  expired["exp"] = kNow - 10000;
  for (const std::string& payload :
       {expired.dump(), std::string("not json"), std::string(R"({"exp":1,"exp":2})")}) {
    const std::string good = signed_raw(ed, testing::header_for(ed), payload);
    std::vector<std::string> s = testing::segments(good);
    s[2][3] = s[2][3] == 'A' ? 'B' : 'A';
    EXPECT_REFUSED(s[0] + "." + s[1] + "." + s[2], Failure::kBadSignature,
                   "token signature does not verify with key 'ed-1'");
  }
}

// Step 7: the claims.

TEST_F(VerifyTest, PayloadMustBeAJsonObject) {
  const std::string h = testing::header_for(ed);
  EXPECT_REFUSED(signed_raw(ed, h, "[1]"), Failure::kBadClaims,
                 "token payload must be a JSON object (a JWT claims set)");
  EXPECT_REFUSED(signed_raw(ed, h, ""), Failure::kBadClaims,
                 "token payload is not valid JSON (syntax error at byte 1)");
  EXPECT_REFUSED(signed_raw(ed, h, "Example of Ed25519 signing"), Failure::kBadClaims,
                 "token payload is not valid JSON (syntax error at byte 1)");
  std::string dup = good_claims().dump();
  dup.insert(1, "\"exp\":1,");
  EXPECT_REFUSED(signed_raw(ed, h, dup), Failure::kBadClaims,
                 "token payload has a duplicate member 'exp'");
}

TEST_F(VerifyTest, Expiry) {
  json c = good_claims();
  // Accepted while now < exp + leeway (RFC 7519 4.1.4: before exp).
  c["exp"] = kNow - options.leeway_s + 1;
  c["iat"] = kNow - 3600;
  EXPECT_TRUE(with_claims(c).ok()) << with_claims(c).message;
  c["exp"] = kNow - options.leeway_s;
  EXPECT_CLAIMS_REFUSED(c, Failure::kExpired,
                        "token expired at 1699999970; the server's time is 1700000000 "
                        "(leeway 30 s)");
  options.leeway_s = 0;
  c["exp"] = kNow + 1;
  EXPECT_TRUE(with_claims(c).ok());
  c["exp"] = kNow;
  EXPECT_CLAIMS_REFUSED(c, Failure::kExpired,
                        "token expired at 1700000000; the server's time is 1700000000 "
                        "(leeway 0 s)");
  options.leeway_s = -5;  // taken as 0
  EXPECT_CLAIMS_REFUSED(c, Failure::kExpired,
                        "token expired at 1700000000; the server's time is 1700000000 "
                        "(leeway 0 s)");
}

TEST_F(VerifyTest, NotBefore) {
  json c = good_claims();
  c["nbf"] = kNow + options.leeway_s;
  EXPECT_TRUE(with_claims(c).ok()) << with_claims(c).message;
  EXPECT_EQ(with_claims(c).window.not_before, kNow + options.leeway_s);
  c["nbf"] = kNow + options.leeway_s + 1;
  EXPECT_CLAIMS_REFUSED(c, Failure::kNotYetValid,
                        "token is not valid before 1700000031 (nbf); the server's time is "
                        "1700000000 (leeway 30 s)");
  c["nbf"] = "soon";
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'nbf' must be a number");
}

TEST_F(VerifyTest, IssuedInTheFuture) {
  json c = good_claims();
  c["iat"] = kNow + options.leeway_s;
  c["exp"] = kNow + options.leeway_s + 3600;
  EXPECT_TRUE(with_claims(c).ok()) << with_claims(c).message;
  c["iat"] = kNow + options.leeway_s + 1;
  EXPECT_CLAIMS_REFUSED(c, Failure::kNotYetValid,
                        "token was issued in the future (iat 1700000031); the server's time "
                        "is 1700000000 (leeway 30 s): check the clocks");
}

TEST_F(VerifyTest, Lifetime) {
  json c = good_claims();
  c["iat"] = kNow - 100;
  c["exp"] = kNow - 100 + options.max_ttl_s;
  EXPECT_TRUE(with_claims(c).ok()) << with_claims(c).message;
  c["exp"] = kNow - 100 + options.max_ttl_s + 1;
  EXPECT_CLAIMS_REFUSED(c, Failure::kLifetime,
                        "token lifetime (exp - iat) is 86401 s; the maximum is 86400 s");
  c["exp"] = kNow - 100;
  EXPECT_CLAIMS_REFUSED(c, Failure::kLifetime,
                        "token lifetime is not positive: exp 1699999900 is not after iat "
                        "1699999900");
  c["exp"] = kNow - 200;
  EXPECT_CLAIMS_REFUSED(c, Failure::kLifetime,
                        "token lifetime is not positive: exp 1699999800 is not after iat "
                        "1699999900");
  options.max_ttl_s = 60;
  c["exp"] = kNow - 100 + 61;
  EXPECT_CLAIMS_REFUSED(c, Failure::kLifetime,
                        "token lifetime (exp - iat) is 61 s; the maximum is 60 s");
}

TEST_F(VerifyTest, NumericDates) {
  json c = good_claims();
  for (const char* name : {"exp", "iat"}) {
    json missing = c;
    missing.erase(name);
    EXPECT_CLAIMS_REFUSED(missing, Failure::kBadClaims,
                          "claim '" + std::string(name) + "' is required");
    for (const json& bad : {json("1700000000"), json(true), json(nullptr), json::array()}) {
      json wrong = c;
      wrong[name] = bad;
      EXPECT_CLAIMS_REFUSED(wrong, Failure::kBadClaims,
                            "claim '" + std::string(name) + "' must be a number");
    }
    for (const json& out : {json(-1), json(-0.5), json(std::int64_t{1} << 53),
                            json(9007199254740992.0), json(1e300)}) {
      json wrong = c;
      wrong[name] = out;
      EXPECT_CLAIMS_REFUSED(wrong, Failure::kBadClaims,
                            "claim '" + std::string(name) +
                                "' must be a NumericDate: unix seconds from 0 to 2^53 - 1");
    }
  }
  // Fractions are floored: exp = now - leeway + 1.9 is now - leeway + 1.
  c["iat"] = kNow - 3600;
  c["exp"] = static_cast<double>(kNow - 29) + 0.9;
  EXPECT_TRUE(with_claims(c).ok());
  EXPECT_EQ(accepted(c).expires_at, kNow - 29);
  c["exp"] = static_cast<double>(kNow - 29) - 0.1;
  EXPECT_EQ(with_claims(c).failure, Failure::kExpired);
  // The largest NumericDate is read (and then fails the lifetime cap).
  c["exp"] = (std::int64_t{1} << 53) - 1;
  EXPECT_EQ(with_claims(c).failure, Failure::kLifetime);
  // A number beyond double is not JSON rotsync reads.
  const std::string h = testing::header_for(ed);
  std::string huge = good_claims().dump();
  huge.replace(huge.find("\"exp\":") + 6, std::to_string(kNow + 3600).size(), "1e400");
  EXPECT_REFUSED(signed_raw(ed, h, huge), Failure::kBadClaims,
                 "token payload is not valid JSON (a number out of range)");
}

TEST_F(VerifyTest, Audience) {
  json c = good_claims();
  c["aud"] = {"other", "rotsync"};
  EXPECT_TRUE(with_claims(c).ok());
  c["aud"] = "other";
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongAudience, "token 'aud' does not include 'rotsync'");
  c["aud"] = {"a", "b"};
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongAudience, "token 'aud' does not include 'rotsync'");
  c["aud"] = json::array();
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongAudience, "token 'aud' does not include 'rotsync'");
  c["aud"] = "Rotsync";
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongAudience, "token 'aud' does not include 'rotsync'");
  c.erase("aud");
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongAudience,
                        "token has no 'aud' claim; rotsync expects audience 'rotsync'");
  c["aud"] = 5;
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'aud' must be a string or an array of strings");
  c["aud"] = {"rotsync", 5};
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'aud' must be a string or an array of strings");
  options.audience = "eu-west";
  c["aud"] = "eu-west";
  EXPECT_TRUE(with_claims(c).ok());
  c["aud"] = "rotsync";
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongAudience, "token 'aud' does not include 'eu-west'");
}

TEST_F(VerifyTest, Issuer) {
  json c = good_claims();
  c.erase("iss");
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'iss' is required");
  c["iss"] = "";
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'iss' must not be empty");
  c["iss"] = 7;
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'iss' must be a string");
  c["iss"] = "anyone";  // no issuers configured: any non-empty iss
  EXPECT_TRUE(with_claims(c).ok());
  options.issuers = {"game", "ops"};
  EXPECT_CLAIMS_REFUSED(c, Failure::kWrongIssuer, "token issuer 'anyone' is not trusted");
  c["iss"] = "ops";
  EXPECT_TRUE(with_claims(c).ok());
  EXPECT_EQ(accepted(c).issuer, "ops");
}

TEST_F(VerifyTest, Subject) {
  json c = good_claims();
  c.erase("sub");
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'sub' is required");
  c["sub"] = 42;
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'sub' must be a string");
  c["sub"] = "";
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'sub' must not be empty");
  c["sub"] = std::string(128, 's');
  EXPECT_TRUE(with_claims(c).ok());
  c["sub"] = std::string(129, 's');
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'sub' is 129 bytes; the maximum is 128");
  for (const char* ctl : {"a\nb", "a\x7F", "a\xC2\x85", "\x1B[31m"}) {
    c["sub"] = ctl;
    EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                          "claim 'sub' must not contain control characters");
  }
  c["sub"] = std::string("a\0b", 3);
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'sub' must not contain control characters");
  c["sub"] = "J\xC3\xBCrgen";
  EXPECT_TRUE(with_claims(c).ok());
  // Invalid UTF-8 cannot get through JSON: the payload is refused whole.
  const std::string h = testing::header_for(ed);
  std::string raw = good_claims().dump();
  raw.replace(raw.find("\"alice\""), 7, "\"al\xFF\"");
  EXPECT_REFUSED(signed_raw(ed, h, raw), Failure::kBadClaims,
                 "token payload is not valid JSON (syntax error at byte " +
                     std::to_string(raw.find('\xFF') + 1) + ")");
}

TEST_F(VerifyTest, Role) {
  json c = good_claims();
  c.erase("role");
  EXPECT_EQ(accepted(c).role, Role::kSpectator);  // least privilege
  c["role"] = "backend";
  EXPECT_EQ(accepted(c).role, Role::kBackend);
  c["role"] = "spectator";
  EXPECT_EQ(accepted(c).role, Role::kSpectator);
  for (const char* bad : {"admin", "Player", "", "backend "}) {
    c["role"] = bad;
    EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                          "claim 'role' must be 'backend', 'player' or 'spectator', got '" +
                              std::string(bad) + "'");
  }
  c["role"] = json::array({"backend"});
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'role' must be a string");
}

TEST_F(VerifyTest, Rooms) {
  json c = good_claims();
  c["rooms"] = "*";
  EXPECT_TRUE(accepted(c).all_rooms);
  EXPECT_TRUE(accepted(c).in_scope("anything"));
  c["rooms"] = {"b", "a", "b", "c"};
  EXPECT_EQ(accepted(c).rooms, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_FALSE(accepted(c).all_rooms);
  c["rooms"] = {"a", "*"};
  EXPECT_TRUE(accepted(c).all_rooms);
  c["rooms"] = json::array();
  EXPECT_TRUE(accepted(c).rooms.empty());
  c.erase("rooms");
  EXPECT_TRUE(accepted(c).rooms.empty());
  EXPECT_FALSE(accepted(c).all_rooms);
  EXPECT_FALSE(accepted(c).in_scope("r1"));

  c["rooms"] = "r1";
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'rooms' must be \"*\" or an array of room ids");
  c["rooms"] = {{"r1", 1}};
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'rooms' must be \"*\" or an array of room ids");
  c["rooms"] = 3;
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'rooms' must be \"*\" or an array of room ids");
  c["rooms"] = json::array({"ok", 3});
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'rooms'[1] must be a string");
  c["rooms"] = json::array({"ok", ""});
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'rooms'[1] must not be empty");
  c["rooms"] = json::array({std::string(129, 'r')});
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'rooms'[0] is 129 bytes; the maximum is 128");
  c["rooms"] = json::array({"a\tb"});
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'rooms'[0] must not contain control characters");

  // 1000 rooms do not fit in the default 4096 bytes; a deployment that
  // raises the cap still meets the entry limit.
  options.max_token_bytes = 1 << 16;
  std::vector<std::string> many;
  for (int i = 0; i < 1000; ++i) many.push_back("r" + std::to_string(i));
  c["rooms"] = many;
  EXPECT_EQ(accepted(c).rooms.size(), 1000u);
  many.push_back("r1000");
  c["rooms"] = many;
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims,
                        "claim 'rooms' has 1001 entries; the maximum is 1000");
}

TEST_F(VerifyTest, Own) {
  json c = good_claims();
  c["own"] = {"team-b", "alice", "team-a", "team-b"};
  EXPECT_EQ(accepted(c).owners,
            (std::vector<std::string>{"alice", "team-a", "team-b"}));
  c.erase("own");
  EXPECT_EQ(accepted(c).owners, std::vector<std::string>{"alice"});
  c["own"] = "team-a";
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'own' must be an array of owner labels");
  c["own"] = json::array({""});
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'own'[0] must not be empty");
  c["own"] = json::array({"*"});  // no wildcard for owners
  EXPECT_EQ(accepted(c).owners, (std::vector<std::string>{"*", "alice"}));
  EXPECT_FALSE(accepted(c).owns("team-a"));
  options.max_token_bytes = 1 << 16;
  std::vector<std::string> many(1001, "x");
  c["own"] = many;
  EXPECT_CLAIMS_REFUSED(c, Failure::kBadClaims, "claim 'own' has 1001 entries; the maximum is 1000");
}

TEST_F(VerifyTest, OtherClaimsAreIgnored) {
  json c = good_claims();
  c["jti"] = "abc";
  c["http://example.com/is_root"] = true;
  c["scope"] = {{"nested", {1, 2, 3}}};
  EXPECT_TRUE(with_claims(c).ok());
}

TEST(CheckWindow, TheTimeRulesAlone) {
  const ValidityWindow w{kNow - 10, std::nullopt, kNow + 100};
  EXPECT_FALSE(check_window(w, kNow, 30).has_value());
  EXPECT_FALSE(check_window(w, kNow + 129, 30).has_value());
  EXPECT_EQ(check_window(w, kNow + 130, 30)->failure, Failure::kExpired);
  EXPECT_EQ(check_window(w, kNow - 41, 30)->failure, Failure::kNotYetValid);
  const ValidityWindow nbf{kNow - 10, kNow + 50, kNow + 100};
  EXPECT_EQ(check_window(nbf, kNow, 30)->failure, Failure::kNotYetValid);
  EXPECT_FALSE(check_window(nbf, kNow + 20, 30).has_value());
  // Extreme clocks do not overflow.
  EXPECT_EQ(check_window(w, INT64_MAX, 30)->failure, Failure::kExpired);
  EXPECT_EQ(check_window(w, INT64_MIN, 30)->failure, Failure::kNotYetValid);
  EXPECT_EQ(check_window(w, INT64_MIN, INT64_MAX)->failure, Failure::kNotYetValid);
}

}  // namespace
}  // namespace rotsync::auth
