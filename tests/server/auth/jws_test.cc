#include "server/auth/jws.h"

#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "server/auth/base64url.h"
#include "server/auth/key_set.h"
#include "server/auth/signer.h"
#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::bytes;
using testing::json;

// RFC 7515 appendix A.1: HS256. The header has a CR LF and a space, so a
// parser or signer that re-serialises it instead of using the bytes sent
// gets another signature.
constexpr std::string_view kA1Key =
    "AyM1SysPpbyDfgZld3umj1qzKObwVMkoqQ-EstJQLr_T-1qS0gZH75aKtMN3Yj0iPS4hcgUuTwjAzZr1Z9CAow";
constexpr std::string_view kA1Header = "{\"typ\":\"JWT\",\r\n \"alg\":\"HS256\"}";
constexpr std::string_view kA1Payload =
    "{\"iss\":\"joe\",\r\n \"exp\":1300819380,\r\n \"http://example.com/is_root\":true}";
constexpr std::string_view kA1Token =
    "eyJ0eXAiOiJKV1QiLA0KICJhbGciOiJIUzI1NiJ9"
    "."
    "eyJpc3MiOiJqb2UiLA0KICJleHAiOjEzMDA4MTkzODAsDQogImh0dHA6Ly9leGFtcGxlLmNvbS9pc19yb290Ijp0cnVlfQ"
    "."
    "dBjftJeZ4CVP-mB92K27uhbUJU1p1r_wW1gFWFOEjXk";

// RFC 8037 appendix A.4: Ed25519 with the key of A.1 (test_util.h).
constexpr std::string_view kA4Token =
    "eyJhbGciOiJFZERTQSJ9"
    "."
    "RXhhbXBsZSBvZiBFZDI1NTE5IHNpZ25pbmc"
    "."
    "hgyY0il_MGCjP0JzlnLWG1PPOt7-09PGcvMg3AIbQR6dWbhijcNR4ki4iylGjg5BhVsPt9g7sVvpAr_MuM0KAg";


const JwsParts& parts_of(const JwsResult& r) {
  if (const auto* e = std::get_if<TokenError>(&r)) {
    ADD_FAILURE() << "refused: " << e->message;
  }
  return std::get<JwsParts>(r);
}

// The refusal of `token`, which must be one.
TokenError error_of(std::string_view token) {
  const JwsResult r = parse_jws(token);
  if (std::holds_alternative<JwsParts>(r)) {
    ADD_FAILURE() << "accepted: " << token;
    return {};
  }
  return std::get<TokenError>(r);
}

#define EXPECT_MALFORMED(token, text)                  \
  do {                                                 \
    const TokenError e_ = error_of(token);             \
    EXPECT_EQ(e_.failure, Failure::kMalformed) << (token); \
    EXPECT_EQ(e_.message, (text)) << (token);          \
  } while (0)

TEST(JwsKnownAnswers, Rfc7515A1Hs256) {
  const JwsResult r = parse_jws(kA1Token);
  const JwsParts& p = parts_of(r);
  EXPECT_EQ(p.header_json, kA1Header);
  EXPECT_EQ(p.payload, kA1Payload);
  EXPECT_EQ(p.alg, "HS256");
  EXPECT_FALSE(p.has_kid);
  EXPECT_EQ(p.signing_input, kA1Token.substr(0, kA1Token.rfind('.')));
  EXPECT_EQ(p.signing_input.data(), kA1Token.data());  // a view, not a copy
  EXPECT_EQ(base64url_encode(p.signature), "dBjftJeZ4CVP-mB92K27uhbUJU1p1r_wW1gFWFOEjXk");

  const auto key = Key::hs256("a1", bytes(kA1Key)).value();
  EXPECT_TRUE(key->verify(p.signing_input, p.signature));

  const SigningKey signer = make_signing_key("a1", Algorithm::kHS256, bytes(kA1Key)).value();
  EXPECT_EQ(sign_compact(signer, kA1Header, kA1Payload).value(), kA1Token);
}

TEST(JwsKnownAnswers, Rfc8037A4Ed25519) {
  const JwsResult r = parse_jws(kA4Token);
  const JwsParts& p = parts_of(r);
  EXPECT_EQ(p.header_json, R"({"alg":"EdDSA"})");
  EXPECT_EQ(p.payload, "Example of Ed25519 signing");
  EXPECT_EQ(p.alg, "EdDSA");
  EXPECT_EQ(p.signature.size(), 64u);

  const auto key = Key::ed25519("a4", bytes(testing::kEdX)).value();
  EXPECT_TRUE(key->verify(p.signing_input, p.signature));

  // Ed25519 is deterministic (RFC 8032 section 5.1.6): the same key and
  // message give the RFC's signature.
  const SigningKey signer =
      make_signing_key("a4", Algorithm::kEdDSA, bytes(testing::kEdD)).value();
  EXPECT_EQ(sign_compact(signer, R"({"alg":"EdDSA"})", "Example of Ed25519 signing").value(),
            kA4Token);
}

TEST(Jws, ReadsKidAndTyp) {
  const std::string t = base64url_encode(R"({"alg":"EdDSA","kid":"k 1","typ":"jwt"})") +
                        ".e30." + base64url_encode("sig");
  const JwsResult r = parse_jws(t);
  const JwsParts& p = parts_of(r);
  EXPECT_TRUE(p.has_kid);
  EXPECT_EQ(p.kid, "k 1");
  EXPECT_EQ(p.payload, "{}");
  EXPECT_EQ(p.signature, "sig");
}

TEST(Jws, RefusesWrongSegmentCounts) {
  EXPECT_MALFORMED("", "token must be 3 base64url segments separated by '.' (a compact JWS), "
                       "got 1");
  EXPECT_MALFORMED("abc", "token must be 3 base64url segments separated by '.' (a compact "
                          "JWS), got 1");
  EXPECT_MALFORMED("eyJhbGciOiJFZERTQSJ9.e30",
                   "token must be 3 base64url segments separated by '.' (a compact JWS), got 2");
  EXPECT_MALFORMED(std::string(kA4Token) + ".e30",
                   "token must be 3 base64url segments separated by '.' (a compact JWS), got 4");
  EXPECT_MALFORMED("a.b.c.d.e", "token must be 3 base64url segments separated by '.' (a "
                                "compact JWS), got 5 (an encrypted JWE, which rotsync does "
                                "not read)");
}

TEST(Jws, RefusesEmptySegments) {
  const std::string_view a4 = kA4Token;
  const std::size_t dot1 = a4.find('.'), dot2 = a4.rfind('.');
  EXPECT_MALFORMED(a4.substr(dot1), "token header segment is empty");
  EXPECT_MALFORMED(a4.substr(0, dot2 + 1), "token signature segment is empty");
  EXPECT_MALFORMED("..", "token header segment is empty");
  // An empty payload is a valid JWS; the claims check refuses it later.
  const std::string empty_payload =
      std::string(a4.substr(0, dot1)) + ".." + std::string(a4.substr(dot2 + 1));
  EXPECT_EQ(parts_of(parse_jws(empty_payload)).payload, "");
}

TEST(Jws, RefusesLooseBase64url) {
  const std::string a4(kA4Token);
  const std::size_t dot1 = a4.find('.'), dot2 = a4.rfind('.');
  const std::string h = a4.substr(0, dot1), p = a4.substr(dot1 + 1, dot2 - dot1 - 1),
                    s = a4.substr(dot2 + 1);
  const std::string header_error = "token header is not base64url (RFC 4648 section 5, unpadded)";
  const std::string payload_error =
      "token payload is not base64url (RFC 4648 section 5, unpadded)";
  const std::string signature_error =
      "token signature is not base64url (RFC 4648 section 5, unpadded)";
  // Padding (the header "eyJhbGciOiJFZERTQSJ9" needs none; pad the others).
  EXPECT_MALFORMED(h + "=." + p + "." + s, header_error);
  EXPECT_MALFORMED(h + "." + p + "=." + s, payload_error);
  EXPECT_MALFORMED(h + "." + p + "." + s + "==", signature_error);
  // The standard alphabet's '+' and '/' for '-' and '_'.
  std::string plus = s;
  plus[s.find('-')] = '+';
  EXPECT_MALFORMED(h + "." + p + "." + plus, signature_error);
  std::string slash = s;
  slash[s.find('_')] = '/';
  EXPECT_MALFORMED(h + "." + p + "." + slash, signature_error);
  // Whitespace anywhere.
  EXPECT_MALFORMED(" " + a4, header_error);
  EXPECT_MALFORMED(h + "." + p.substr(0, 4) + " " + p.substr(4) + "." + s, payload_error);
  EXPECT_MALFORMED(a4 + "\n", signature_error);
  EXPECT_MALFORMED(h + "." + p + "." + s.substr(0, 10) + "\r\n" + s.substr(10), signature_error);
  // A non-canonical last character: the signature (64 bytes, 86
  // characters) ends in 4 unused bits; "...KAh" would be the same 64 bytes
  // as "...KAg" spelt another way.
  ASSERT_EQ(s.back(), 'g');
  EXPECT_MALFORMED(h + "." + p + "." + s.substr(0, s.size() - 1) + "h", signature_error);
  // A length of 4k+1 (86 + 3).
  EXPECT_MALFORMED(h + "." + p + "." + s + "AAA", signature_error);
}

std::string with_header(std::string_view header_json) {
  return base64url_encode(header_json) + ".e30." + base64url_encode(std::string(64, 's'));
}

TEST(Jws, RefusesBadHeaders) {
  EXPECT_MALFORMED(with_header("[\"alg\"]"), "token header must be a JSON object");
  EXPECT_MALFORMED(with_header("\"HS256\""), "token header must be a JSON object");
  EXPECT_MALFORMED(with_header("{\"alg\":"),
                   "token header is not valid JSON (syntax error at byte 8)");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","alg":"HS256"})"),
                   "token header has a duplicate member 'alg'");
  EXPECT_MALFORMED(with_header(R"({"kid":"k"})"), "token header has no \"alg\"");
  EXPECT_MALFORMED(with_header(R"({"alg":5})"), "token header \"alg\" must be a string");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","kid":5})"),
                   "token header \"kid\" must be a string");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","typ":"at+jwt"})"),
                   "token header \"typ\" must be \"JWT\", got 'at+jwt'");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","typ":1})"),
                   "token header \"typ\" must be \"JWT\", got a number");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","crit":["exp"],"exp":1})"),
                   "token header has \"crit\": rotsync understands no JWS extension (RFC "
                   "7515 section 4.1.11)");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","b64":false,"crit":[]})"),
                   "token header has \"crit\": rotsync understands no JWS extension (RFC "
                   "7515 section 4.1.11)");
  EXPECT_MALFORMED(with_header(R"({"alg":"EdDSA","b64":true})"),
                   "token header has \"b64\": unencoded payloads (RFC 7797) are not supported");
  // Accepted: typ in any case, key-pointing members ignored.
  for (const char* ok : {R"({"alg":"EdDSA","typ":"JWT"})", R"({"alg":"EdDSA","typ":"jWt"})",
                         R"({"alg":"EdDSA","jku":"https://evil.example/keys"})",
                         R"({"alg":"EdDSA","jwk":{"kty":"oct","k":"AAAA"}})"}) {
    const std::string t = with_header(ok);
    EXPECT_TRUE(std::holds_alternative<JwsParts>(parse_jws(t))) << ok;
  }
}

TEST(Jws, RefusesAlgNoneWithOrWithoutSignature) {
  const std::string h = base64url_encode(R"({"alg":"none"})");
  for (const std::string& t : {h + ".e30.", h + ".e30." + base64url_encode("sig")}) {
    const TokenError e = error_of(t);
    EXPECT_EQ(e.failure, Failure::kAlgorithm) << t;
    EXPECT_EQ(e.message, "token alg 'none' (an unsigned token) is never accepted");
  }
}

// signing_input views into the token, so a temporary string cannot be
// parsed: that call does not compile.
template <typename T>
concept Parsable = requires(T&& t) { parse_jws(std::forward<T>(t)); };
static_assert(Parsable<std::string_view>);
static_assert(Parsable<std::string&>);
static_assert(Parsable<const std::string&>);
static_assert(Parsable<const char*>);
static_assert(!Parsable<std::string>);
static_assert(!Parsable<std::string&&>);

}  // namespace
}  // namespace rotsync::auth
