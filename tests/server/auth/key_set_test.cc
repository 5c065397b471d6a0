#include "server/auth/key_set.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "file_util.h"
#include "server/auth/key_file.h"
#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::ed_private_jwk;
using testing::ed_public_jwk;
using testing::hs_jwk;
using testing::json;
using testing::jwks;
using testing::message;
using testing::TempFile;

std::string b64(std::string_view bytes) { return base64url_encode(bytes); }

// A set with one key changed by `edit`, parsed.
absl::StatusOr<std::shared_ptr<const KeySet>> parse_with(json key) {
  return KeySet::parse(jwks({hs_jwk("ok"), std::move(key)}));
}

TEST(KeySet, ParsesBothKinds) {
  const absl::StatusOr<std::shared_ptr<const KeySet>> set =
      KeySet::parse(jwks({hs_jwk("hs-1"), ed_public_jwk("ed-1"), ed_public_jwk("a")}));
  ASSERT_TRUE(set.ok()) << set.status();
  EXPECT_EQ((*set)->size(), 3u);
  EXPECT_EQ((*set)->kids(), (std::vector<std::string>{"a", "ed-1", "hs-1"}));
  ASSERT_NE((*set)->find("hs-1"), nullptr);
  EXPECT_EQ((*set)->find("hs-1")->algorithm(), Algorithm::kHS256);
  EXPECT_EQ((*set)->find("hs-1")->kid(), "hs-1");
  EXPECT_EQ((*set)->find("ed-1")->algorithm(), Algorithm::kEdDSA);
  EXPECT_EQ((*set)->find("HS-1"), nullptr);
  EXPECT_EQ((*set)->find(""), nullptr);
  EXPECT_TRUE((*set)->has_shared_secrets());
  EXPECT_FALSE(KeySet::parse(jwks({ed_public_jwk("e")})).value()->has_shared_secrets());
}

TEST(KeySet, AcceptsOptionalMembersAndIgnoresOthers) {
  json k = ed_public_jwk("e");
  k["use"] = "sig";
  k["key_ops"] = {"verify"};
  k["x5t"] = "ignored";
  k["ext"] = true;
  json h = hs_jwk("h");
  h["key_ops"] = {"sign", "verify"};
  json set = {{"keys", {k, h}}, {"comment", "other members of the set are ignored"}};
  EXPECT_TRUE(KeySet::parse(set.dump()).ok()) << KeySet::parse(set.dump()).status();
}

TEST(KeySet, AcceptsAThousandKeys) {
  std::vector<json> keys;
  for (int i = 0; i < 1000; ++i) keys.push_back(ed_public_jwk("k" + std::to_string(i)));
  EXPECT_EQ(KeySet::parse(jwks(keys)).value()->size(), 1000u);
  keys.push_back(ed_public_jwk("k1000"));
  EXPECT_INVALID(KeySet::parse(jwks(keys)), "JWK Set has 1001 keys; the maximum is 1000");
}

TEST(KeySet, RefusesBadSets) {
  EXPECT_INVALID(KeySet::parse("{"), "JWK Set is not valid JSON (syntax error at byte 2)");
  EXPECT_INVALID(KeySet::parse("[]"),
                 "JWK Set must be a JSON object {\"keys\": [...]} (RFC 7517 section 5)");
  EXPECT_INVALID(KeySet::parse(ed_public_jwk("e").dump()), "JWK Set has no \"keys\" array");
  EXPECT_INVALID(KeySet::parse(R"({"keys":{}})"), "JWK Set has no \"keys\" array");
  EXPECT_INVALID(KeySet::parse(R"({"keys":[]})"),
                 "JWK Set: \"keys\" is empty; give at least one key");
  EXPECT_INVALID(KeySet::parse(R"({"keys":[1]})"), "keys[0]: must be a JSON object");
  EXPECT_INVALID(KeySet::parse(std::string(kMaxKeySetBytes + 1, ' ')),
                 "JWK Set is 1048577 bytes; the maximum is 1048576");
}

TEST(KeySet, RefusesDuplicateMembers) {
  const std::string x(testing::kEdX);
  EXPECT_INVALID(
      KeySet::parse(R"({"keys":[{"kty":"OKP","crv":"Ed25519","x":")" + x +
                    R"(","kid":"a","alg":"EdDSA","alg":"HS256"}]})"),
      "JWK Set has a duplicate member 'alg'");
  EXPECT_INVALID(KeySet::parse(R"({"keys":[],"keys":[]})"),
                 "JWK Set has a duplicate member 'keys'");
}

TEST(KeySet, RefusesBadKids) {
  json k = ed_public_jwk("x");
  k.erase("kid");
  EXPECT_INVALID(parse_with(k), "keys[1]: \"kid\" is required (a token names its key by kid)");
  k["kid"] = 7;
  EXPECT_INVALID(parse_with(k), "keys[1]: \"kid\" must be a string");
  k["kid"] = "";
  EXPECT_INVALID(parse_with(k),
                 "keys[1]: \"kid\" must be 1 to 128 printable ASCII characters, got ''");
  k["kid"] = std::string(129, 'k');
  EXPECT_INVALID(parse_with(k), "keys[1]: \"kid\" must be 1 to 128 printable ASCII "
                                "characters, got '" + std::string(64, 'k') + "'...");
  k["kid"] = "a\tb";
  EXPECT_INVALID(parse_with(k),
                 "keys[1]: \"kid\" must be 1 to 128 printable ASCII characters, got 'a\\x09b'");
  k["kid"] = "caf\xC3\xA9";
  EXPECT_INVALID(parse_with(k), "keys[1]: \"kid\" must be 1 to 128 printable ASCII "
                                "characters, got 'caf\xC3\xA9'");
  k["kid"] = std::string(128, 'k');
  EXPECT_TRUE(parse_with(k).ok());
  k["kid"] = "with space ~";
  EXPECT_TRUE(parse_with(k).ok());
}

TEST(KeySet, RefusesDuplicateKids) {
  EXPECT_INVALID(KeySet::parse(jwks({hs_jwk("a"), ed_public_jwk("b"), ed_public_jwk("a")})),
                 "keys[2] (kid 'a'): the kid is already used by keys[0]");
}

TEST(KeySet, RefusesPrivateKeys) {
  EXPECT_INVALID(KeySet::parse(jwks({ed_private_jwk("a")})),
                 "keys[0] (kid 'a'): is a private key; give rotsync the public JWK "
                 "(without \"d\")");
  const absl::Status s = KeySet::parse(jwks({ed_private_jwk("a")})).status();
  EXPECT_EQ(message(s).find(std::string(testing::kEdD)), std::string::npos);
}

TEST(KeySet, RefusesBadUseAndKeyOps) {
  json k = ed_public_jwk("e");
  k["use"] = "enc";
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"use\" must be \"sig\", got 'enc'");
  k["use"] = 1;
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"use\" must be a string");
  k.erase("use");
  k["key_ops"] = {"sign"};
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"key_ops\" must contain \"verify\"");
  k["key_ops"] = "verify";
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"key_ops\" must be an array of strings");
  k["key_ops"] = {"verify", 1};
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"key_ops\" must be an array of strings");
}

TEST(KeySet, RefusesBadAlgorithms) {
  json k = ed_public_jwk("e");
  k.erase("alg");
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"alg\" is required (\"HS256\" or "
                                "\"EdDSA\"): rotsync pins each key to one algorithm");
  for (const char* alg : {"RS256", "none", "HS512", "ES256", "hs256", "EDDSA"}) {
    k["alg"] = alg;
    EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"alg\" must be \"HS256\" or "
                                  "\"EdDSA\", got '" + std::string(alg) + "'");
  }
  k["alg"] = "HS256";  // an OKP key claiming HS256
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): alg HS256 needs \"kty\" \"oct\", got 'OKP'");
  json h = hs_jwk("h");
  h["alg"] = "EdDSA";
  EXPECT_INVALID(parse_with(h), "keys[1] (kid 'h'): alg EdDSA needs \"kty\" \"OKP\", got 'oct'");
  h.erase("kty");
  EXPECT_INVALID(parse_with(h), "keys[1] (kid 'h'): \"kty\" is required");
}

TEST(KeySet, RefusesBadSecrets) {
  json h = hs_jwk("h");
  h.erase("k");
  EXPECT_INVALID(parse_with(h), "keys[1] (kid 'h'): \"k\" is required");
  h["k"] = 5;
  EXPECT_INVALID(parse_with(h), "keys[1] (kid 'h'): \"k\" must be a string");
  const std::string secret = testing::hs_secret_b64();
  for (const std::string& bad : {secret + "=", secret.substr(0, 42) + "+", secret + " ",
                                 secret.substr(0, 42) + "B"}) {  // last: non-canonical
    SCOPED_TRACE(bad);
    h["k"] = bad;
    EXPECT_INVALID(parse_with(h), "keys[1] (kid 'h'): \"k\" is not valid base64url "
                                  "(RFC 4648 section 5, unpadded)");
    EXPECT_EQ(message(parse_with(h).status()).find(secret.substr(0, 20)), std::string::npos);
  }
  h["k"] = b64(std::string(31, 's'));
  EXPECT_INVALID(parse_with(h), "keys[1] (kid 'h'): \"k\" is 31 bytes; HS256 needs at least 32");
  h["k"] = b64(std::string(32, 's'));
  EXPECT_TRUE(parse_with(h).ok());
  h["k"] = b64(std::string(64, 's'));
  EXPECT_TRUE(parse_with(h).ok());
}

TEST(KeySet, RefusesBadEd25519Keys) {
  json k = ed_public_jwk("e");
  k["crv"] = "X25519";
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"crv\" must be \"Ed25519\", got 'X25519'");
  k.erase("crv");
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"crv\" is required (\"Ed25519\")");
  k = ed_public_jwk("e");
  k.erase("x");
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"x\" is required");
  k["x"] = b64(std::string(31, 'x'));
  EXPECT_INVALID(parse_with(k),
                 "keys[1] (kid 'e'): \"x\" is 31 bytes; an Ed25519 key must be 32 bytes");
  k["x"] = b64(std::string(33, 'x'));
  EXPECT_INVALID(parse_with(k),
                 "keys[1] (kid 'e'): \"x\" is 33 bytes; an Ed25519 key must be 32 bytes");
  k["x"] = std::string(testing::kEdX) + "=";
  EXPECT_INVALID(parse_with(k), "keys[1] (kid 'e'): \"x\" is not valid base64url "
                                "(RFC 4648 section 5, unpadded)");
}

TEST(Key, VerifiesWithItsAlgorithm) {
  const auto set = testing::key_set({hs_jwk("h"), ed_public_jwk("e")});
  const SigningKey hs = testing::signing_key(hs_jwk("h"));
  const SigningKey ed = testing::signing_key(ed_private_jwk("e"));
  const std::string hs_sig = hs.sign("input").value();
  const std::string ed_sig = ed.sign("input").value();
  EXPECT_TRUE(set->find("h")->verify("input", hs_sig));
  EXPECT_FALSE(set->find("h")->verify("inpuT", hs_sig));
  EXPECT_FALSE(set->find("h")->verify("input", hs_sig.substr(0, 31)));
  EXPECT_FALSE(set->find("h")->verify("input", hs_sig + '\0'));
  EXPECT_FALSE(set->find("h")->verify("input", ""));
  EXPECT_TRUE(set->find("e")->verify("input", ed_sig));
  EXPECT_FALSE(set->find("e")->verify("inpuT", ed_sig));
  EXPECT_FALSE(set->find("e")->verify("input", ed_sig.substr(0, 63)));
  // Each key checks only its own kind of signature.
  EXPECT_FALSE(set->find("e")->verify("input", hs_sig));
  EXPECT_FALSE(set->find("h")->verify("input", ed_sig));
}

TEST(Key, Factories) {
  EXPECT_INVALID(Key::hs256("k", std::string(31, 's')),
                 "an HS256 secret needs at least 32 bytes");
  EXPECT_INVALID(Key::ed25519("k", "short"), "an Ed25519 public key is 32 bytes");
  EXPECT_EQ(Key::hs256("k", std::string(32, 's')).value()->algorithm(), Algorithm::kHS256);
}

TEST(Algorithm, Names) {
  EXPECT_EQ(algorithm_name(Algorithm::kHS256), "HS256");
  EXPECT_EQ(algorithm_name(Algorithm::kEdDSA), "EdDSA");
  EXPECT_EQ(parse_algorithm("HS256"), Algorithm::kHS256);
  EXPECT_EQ(parse_algorithm("EdDSA"), Algorithm::kEdDSA);
  EXPECT_EQ(parse_algorithm("none"), std::nullopt);
  EXPECT_EQ(parse_algorithm("eddsa"), std::nullopt);
}

// load(): the file rules.

TEST(KeySetLoad, AcceptsAPrivateSecretFile) {
  const TempFile f(jwks({hs_jwk("h")}), 0600);
  const auto set = KeySet::load(f.path());
  ASSERT_TRUE(set.ok()) << set.status();
  EXPECT_EQ((*set)->kids(), std::vector<std::string>{"h"});
  const TempFile g(jwks({hs_jwk("h")}), 0400);
  EXPECT_TRUE(KeySet::load(g.path()).ok());
}

TEST(KeySetLoad, RefusesSecretsOthersCanRead) {
  for (const mode_t mode : {0644, 0640, 0604}) {
    const TempFile f(jwks({ed_public_jwk("e"), hs_jwk("h")}), mode);
    EXPECT_STATUS(KeySet::load(f.path()), absl::StatusCode::kFailedPrecondition,
                  "token key file '" + f.path() +
                      "': holds HS256 secrets and is readable by other users (mode " +
                      octal_mode(mode) + "): chmod 600 it");
  }
}

TEST(KeySetLoad, PublicKeysMayBeWorldReadable) {
  const TempFile f(jwks({ed_public_jwk("e")}), 0644);
  EXPECT_TRUE(KeySet::load(f.path()).ok()) << KeySet::load(f.path()).status();
}

TEST(KeySetLoad, RefusesWorldWritableFiles) {
  const TempFile f(jwks({ed_public_jwk("e")}), 0666);
  EXPECT_STATUS(KeySet::load(f.path()), absl::StatusCode::kFailedPrecondition,
                "token key file '" + f.path() +
                    "': is writable by its group or other users (mode 0666): they could put "
                    "a key in it; chmod go-w it");
}

TEST(KeySetLoad, NamesThePathInErrors) {
  EXPECT_STATUS(KeySet::load("/nonexistent/keys.json"), absl::StatusCode::kNotFound,
                "token key file '/nonexistent/keys.json': does not exist");
  const TempFile bad(R"({"keys":[{"kid":"a"}]})", 0600);
  EXPECT_INVALID(KeySet::load(bad.path()),
                 "token key file '" + bad.path() +
                     "': keys[0] (kid 'a'): \"alg\" is required (\"HS256\" or \"EdDSA\"): "
                     "rotsync pins each key to one algorithm");
  const TempFile short_secret(jwks({hs_jwk("h", b64("short"))}), 0644);
  // A bad file is reported as bad before its mode is.
  EXPECT_INVALID(KeySet::load(short_secret.path()),
                 "token key file '" + short_secret.path() +
                     "': keys[0] (kid 'h'): \"k\" is 5 bytes; HS256 needs at least 32");
}

TEST(KeySetLoad, PermissionDenied) {
  const TempFile f(jwks({hs_jwk("h")}), 0600);
  const auto code = [&] { return static_cast<int>(KeySet::load(f.path()).status().code()); };
  if (::geteuid() == 0) {
    EXPECT_EQ(testing::exit_status_as_nobody(code),
              static_cast<int>(absl::StatusCode::kPermissionDenied));
  } else {
    ::chmod(f.path().c_str(), 0000);
    EXPECT_EQ(code(), static_cast<int>(absl::StatusCode::kPermissionDenied));
  }
}

}  // namespace
}  // namespace rotsync::auth
