#include "server/auth/signer.h"

#include <string>

#include <gtest/gtest.h>

#include "file_util.h"
#include "server/auth/key_file.h"
#include "server/auth/jws.h"
#include "server/auth/verifier.h"
#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::ed_private_jwk;
using testing::ed_public_jwk;
using testing::hs_jwk;
using testing::json;
using testing::kNow;
using testing::message;
using testing::TempFile;

MintRequest request(std::string subject, std::int64_t now, std::int64_t ttl) {
  MintRequest r;
  r.subject = std::move(subject);
  r.now_unix_s = now;
  r.ttl_s = ttl;
  return r;
}

json payload_of(const std::string& token) {
  return json::parse(base64url_decode(testing::segments(token)[1]).value());
}
json header_of(const std::string& token) {
  return json::parse(base64url_decode(testing::segments(token)[0]).value());
}

TEST(ParseSigningJwk, ReadsBothKinds) {
  const SigningKey ed = parse_signing_jwk(ed_private_jwk("e").dump()).value();
  EXPECT_EQ(ed.kid(), "e");
  EXPECT_EQ(ed.algorithm(), Algorithm::kEdDSA);
  EXPECT_EQ(ed.ed25519_public_key(), base64url_decode(testing::kEdX));
  const SigningKey hs = parse_signing_jwk(hs_jwk("h").dump()).value();
  EXPECT_EQ(hs.algorithm(), Algorithm::kHS256);
  EXPECT_EQ(hs.ed25519_public_key(), std::nullopt);
}

TEST(ParseSigningJwk, Refusals) {
  EXPECT_INVALID(parse_signing_jwk(ed_public_jwk("e").dump()),
                 "signing key (kid 'e'): is a public key (no \"d\"); minting needs the "
                 "private JWK");
  json mismatch = ed_private_jwk("e");
  mismatch["x"] = std::string(testing::kEdX2);
  EXPECT_INVALID(parse_signing_jwk(mismatch.dump()),
                 "signing key (kid 'e'): \"x\" does not match \"d\"");
  EXPECT_INVALID(parse_signing_jwk(hs_jwk("h", base64url_encode("short")).dump()),
                 "signing key (kid 'h'): \"k\" is 5 bytes; HS256 needs at least 32");
  json verify_only = ed_private_jwk("e");
  verify_only["key_ops"] = {"verify"};
  EXPECT_INVALID(parse_signing_jwk(verify_only.dump()),
                 "signing key (kid 'e'): \"key_ops\" must contain \"sign\"");
  EXPECT_INVALID(parse_signing_jwk("[]"), "signing key must be a JSON object");
  EXPECT_INVALID(parse_signing_jwk(R"({"kid":"a","kid":"b"})"),
                 "signing key has a duplicate member 'kid'");
  EXPECT_INVALID(parse_signing_jwk(R"({"alg":"EdDSA"})"),
                 "signing key: \"kid\" is required (a token names its key by kid)");
  // Never the secret in a message.
  json bad = ed_private_jwk("e");
  bad["crv"] = "X25519";
  EXPECT_EQ(message(parse_signing_jwk(bad.dump()).status()).find(testing::kEdD),
            std::string::npos);
}

TEST(LoadSigningKey, OnlyFromAPrivateFile) {
  const TempFile ok(ed_private_jwk("e").dump(), 0600);
  EXPECT_EQ(load_signing_key(ok.path()).value().kid(), "e");
  for (const mode_t mode : {0644, 0640}) {
    const TempFile open(hs_jwk("h").dump(), mode);
    EXPECT_STATUS(load_signing_key(open.path()), absl::StatusCode::kFailedPrecondition,
                  "signing key file '" + open.path() +
                      "': is readable by other users (mode " + octal_mode(mode) +
                      "): chmod 600 it");
  }
  EXPECT_STATUS(load_signing_key("/nonexistent/key.json"), absl::StatusCode::kNotFound,
                "signing key file '/nonexistent/key.json': does not exist");
  const TempFile pub(ed_public_jwk("e").dump(), 0600);
  EXPECT_INVALID(load_signing_key(pub.path()),
                 "signing key file '" + pub.path() +
                     "': signing key (kid 'e'): is a public key (no \"d\"); minting needs "
                     "the private JWK");
}

TEST(GenerateKey, Ed25519PairThatVerifies) {
  const GeneratedKey g = generate_key(Algorithm::kEdDSA, "new-ed").value();
  const json priv = json::parse(g.private_jwk);
  const json pub = json::parse(g.public_jwk);
  EXPECT_TRUE(priv.contains("d"));
  EXPECT_FALSE(pub.contains("d"));
  EXPECT_EQ(pub["kty"], "OKP");
  EXPECT_EQ(pub["crv"], "Ed25519");
  EXPECT_EQ(pub["alg"], "EdDSA");
  EXPECT_EQ(pub["kid"], "new-ed");
  EXPECT_EQ(pub["use"], "sig");
  EXPECT_EQ(pub["x"], priv["x"]);

  const SigningKey key = parse_signing_jwk(g.private_jwk).value();
  const auto set = KeySet::parse(add_to_key_set("", g.public_jwk).value()).value();
  const std::string t = mint(key, request("alice", kNow, 60)).value();
  EXPECT_TRUE(verify_token(*set, t, kNow, {}).ok());
  // A second key is another key.
  const GeneratedKey h = generate_key(Algorithm::kEdDSA, "new-ed").value();
  EXPECT_NE(json::parse(h.public_jwk)["x"], pub["x"]);
}

TEST(GenerateKey, Hs256SecretThatVerifies) {
  const GeneratedKey g = generate_key(Algorithm::kHS256, "new-hs").value();
  EXPECT_EQ(g.private_jwk, g.public_jwk);  // a shared secret
  const json jwk = json::parse(g.public_jwk);
  EXPECT_EQ(jwk["kty"], "oct");
  EXPECT_EQ(jwk["alg"], "HS256");
  EXPECT_EQ(base64url_decode(jwk["k"].get<std::string>()).value().size(), 32u);
  const SigningKey key = parse_signing_jwk(g.private_jwk).value();
  const auto set = KeySet::parse(add_to_key_set("", g.public_jwk).value()).value();
  const std::string t = mint(key, request("alice", kNow, 60)).value();
  EXPECT_TRUE(verify_token(*set, t, kNow, {}).ok());
  EXPECT_NE(json::parse(generate_key(Algorithm::kHS256, "x").value().public_jwk)["k"], jwk["k"]);
}

TEST(GenerateKey, ChecksTheKid) {
  EXPECT_INVALID(generate_key(Algorithm::kEdDSA, ""),
                 "\"kid\" must be 1 to 128 printable ASCII characters, got ''");
  EXPECT_INVALID(generate_key(Algorithm::kHS256, "a\nb"),
                 "\"kid\" must be 1 to 128 printable ASCII characters, got 'a\\x0ab'");
}

TEST(AddToKeySet, BuildsASetKeyByKey) {
  const std::string one = add_to_key_set("  \n", ed_public_jwk("a").dump()).value();
  EXPECT_EQ(KeySet::parse(one).value()->kids(), std::vector<std::string>{"a"});
  EXPECT_EQ(one.back(), '\n');
  EXPECT_NE(one.find("\n  \"keys\": ["), std::string::npos);  // pretty
  const std::string two = add_to_key_set(one, hs_jwk("b").dump()).value();
  EXPECT_EQ(KeySet::parse(two).value()->kids(), (std::vector<std::string>{"a", "b"}));
  // Stable: the same inputs give the same text, with sorted members.
  EXPECT_EQ(add_to_key_set(one, hs_jwk("b").dump()).value(), two);
  EXPECT_LT(two.find("\"alg\""), two.find("\"kid\""));
}

TEST(AddToKeySet, Refusals) {
  const std::string one = add_to_key_set("", ed_public_jwk("a").dump()).value();
  EXPECT_STATUS(add_to_key_set(one, hs_jwk("a").dump()), absl::StatusCode::kAlreadyExists,
                "kid 'a' is already in the key set");
  EXPECT_INVALID(add_to_key_set(one, ed_private_jwk("b").dump()),
                 "JWK is a private key; add the public JWK (without \"d\")");
  EXPECT_INVALID(add_to_key_set("[]", ed_public_jwk("b").dump()),
                 "JWK Set must be a JSON object");
  EXPECT_INVALID(add_to_key_set("{}", ed_public_jwk("b").dump()),
                 "JWK Set has no \"keys\" array");
  EXPECT_INVALID(add_to_key_set("", "{"), "JWK is not valid JSON (syntax error at byte 2)");
  json no_alg = ed_public_jwk("b");
  no_alg.erase("alg");
  EXPECT_INVALID(add_to_key_set(one, no_alg.dump()),
                 "keys[1] (kid 'b'): \"alg\" is required (\"HS256\" or \"EdDSA\"): rotsync "
                 "pins each key to one algorithm");
}

TEST(SignToken, HeaderAndPayload) {
  const SigningKey key = testing::signing_key(hs_jwk("hs-1"));
  const std::string claims = R"({"sub":"alice",  "x":1})";
  const std::string t = sign_token(key, claims).value();
  EXPECT_EQ(base64url_decode(testing::segments(t)[0]).value(),
            R"({"alg":"HS256","kid":"hs-1","typ":"JWT"})");
  EXPECT_EQ(base64url_decode(testing::segments(t)[1]).value(), claims);  // byte for byte
  const JwsResult parsed = parse_jws(t);
  const JwsParts& p = std::get<JwsParts>(parsed);
  EXPECT_TRUE(testing::key_set({hs_jwk("hs-1")})->find("hs-1")->verify(p.signing_input,
                                                                        p.signature));
  EXPECT_INVALID(sign_token(key, "[1]"), "claims must be a JSON object");
  EXPECT_INVALID(sign_token(key, R"({"a":1,"a":2})"), "claims has a duplicate member 'a'");
}

TEST(Mint, WritesTheClaims) {
  const SigningKey key = testing::signing_key(ed_private_jwk("ed-1"));
  MintRequest r;
  r.subject = "alice";
  r.rooms = {"r1", "r2"};
  r.own = {"team-a"};
  r.now_unix_s = kNow;
  r.ttl_s = 600;
  r.not_before = kNow - 5;
  const std::string t = mint(key, r).value();
  EXPECT_EQ(header_of(t), (json{{"alg", "EdDSA"}, {"kid", "ed-1"}, {"typ", "JWT"}}));
  EXPECT_EQ(payload_of(t), (json{{"iss", "rotsync-cli"},
                                 {"aud", "rotsync"},
                                 {"sub", "alice"},
                                 {"role", "player"},
                                 {"iat", kNow},
                                 {"exp", kNow + 600},
                                 {"nbf", kNow - 5},
                                 {"rooms", {"r1", "r2"}},
                                 {"own", {"team-a"}}}));
  const auto set = testing::key_set({ed_public_jwk("ed-1")});
  const Verified v = verify_token(*set, t, kNow, {});
  ASSERT_TRUE(v.ok()) << v.message;
  EXPECT_EQ(v.principal->owners, (std::vector<std::string>{"alice", "team-a"}));

  r.rooms = {"r1", "*"};
  r.own.clear();
  r.not_before.reset();
  r.role = Role::kSpectator;
  const json p = payload_of(mint(key, r).value());
  EXPECT_EQ(p["rooms"], "*");
  EXPECT_EQ(p["role"], "spectator");
  EXPECT_FALSE(p.contains("own"));
  EXPECT_FALSE(p.contains("nbf"));
  r.rooms.clear();
  EXPECT_FALSE(payload_of(mint(key, r).value()).contains("rooms"));
}

TEST(Mint, RefusesWhatCouldNotVerify) {
  const SigningKey key = testing::signing_key(hs_jwk("hs-1"));
  const MintRequest good = request("alice", kNow, 60);
  ASSERT_TRUE(mint(key, good).ok());
  MintRequest r = good;
  r.subject = "";
  EXPECT_INVALID(mint(key, r), "subject: must not be empty");
  r = good;
  r.subject = std::string(129, 's');
  EXPECT_INVALID(mint(key, r), "subject: is 129 bytes; the maximum is 128");
  r = good;
  r.issuer = "";
  EXPECT_INVALID(mint(key, r), "issuer: must not be empty");
  r = good;
  r.audience = "a\nb";
  EXPECT_INVALID(mint(key, r), "audience: must not contain control characters");
  r = good;
  r.rooms = {"ok", ""};
  EXPECT_INVALID(mint(key, r), "rooms[1]: must not be empty");
  r = good;
  r.own = {"*x\x01"};
  EXPECT_INVALID(mint(key, r), "own[0]: must not contain control characters");
  r = good;
  r.rooms = std::vector<std::string>(1001, "r");
  EXPECT_INVALID(mint(key, r), "rooms: 1001 entries; the maximum is 1000");
  r = good;
  r.ttl_s = 0;
  EXPECT_INVALID(mint(key, r), "ttl_s: must be positive, with now + ttl below 2^53");
  r.ttl_s = std::int64_t{1} << 53;
  EXPECT_INVALID(mint(key, r), "ttl_s: must be positive, with now + ttl below 2^53");
  r = good;
  r.now_unix_s = -1;
  EXPECT_INVALID(mint(key, r), "now_unix_s: must be from 0 to 2^53 - 1");
  r = good;
  r.not_before = -1;
  EXPECT_INVALID(mint(key, r), "not_before: must be from 0 to 2^53 - 1");
}

}  // namespace
}  // namespace rotsync::auth
