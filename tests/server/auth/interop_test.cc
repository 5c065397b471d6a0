// Interoperability with another JWT implementation: PyJWT (Debian's
// python3-jwt, with python3-cryptography for Ed25519), run as
// /usr/bin/python3 on scripts in testdata/. Tokens PyJWT signs verify here;
// tokens mint() signs verify there. The keys are fixed; the claims fixed
// too, with an exp far ahead of the real clock (PyJWT reads it), so every
// run does the same.
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "file_util.h"
#include "server/auth/signer.h"
#include "server/auth/verifier.h"
#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::ed_private_jwk;
using testing::ed_public_jwk;
using testing::hs_jwk;
using testing::json;
using testing::kNow;
using testing::TempFile;

constexpr std::int64_t kFarAhead = 5'000'000'000;  // seconds from kNow: year 2180

struct PyRun {
  int status = -1;
  std::string out;
};

// Runs /usr/bin/python3 with a script of testdata/ and its arguments
// (paths and plain words, single-quoted for the shell).
PyRun python(const std::string& script, const std::vector<std::string>& args) {
  std::string cmd = std::string(ROTSYNC_PYTHON3) + " '" + ROTSYNC_AUTH_TESTDATA + "/" +
                    script + "'";
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  PyRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  while (!r.out.empty() && (r.out.back() == '\n' || r.out.back() == '\r')) r.out.pop_back();
  return r;
}

json claims() {
  return {{"iss", "game"},  {"aud", "rotsync"},   {"sub", "alice"},
          {"role", "player"}, {"rooms", {"r1"}},  {"own", {"team-a"}},
          {"iat", kNow},    {"exp", kNow + kFarAhead}};
}

VerifyOptions long_lived() {
  VerifyOptions o;
  o.max_ttl_s = kFarAhead;
  return o;
}

void expect_accepted_here(const json& private_jwk) {
  const TempFile key(private_jwk.dump(), 0600);
  const TempFile claims_file(claims().dump(), 0600);
  const PyRun r = python("pyjwt_encode.py", {key.path(), claims_file.path()});
  ASSERT_EQ(r.status, 0) << r.out;
  json pub = private_jwk;
  pub.erase("d");
  const auto set = testing::key_set({pub});
  const Verified v = verify_token(*set, r.out, kNow + 1, long_lived());
  ASSERT_TRUE(v.ok()) << v.message << " for " << r.out;
  EXPECT_EQ(v.principal->subject, "alice");
  EXPECT_EQ(v.principal->issuer, "game");
  EXPECT_EQ(v.principal->role, Role::kPlayer);
  EXPECT_EQ(v.principal->key_id, private_jwk["kid"]);
  EXPECT_EQ(v.principal->rooms, std::vector<std::string>{"r1"});
  EXPECT_EQ(v.principal->expires_at, kNow + kFarAhead);
  // And a bit of PyJWT's signature changed is refused.
  std::string tampered = r.out;
  tampered[tampered.size() - 3] = tampered[tampered.size() - 3] == 'A' ? 'B' : 'A';
  EXPECT_EQ(verify_token(*set, tampered, kNow + 1, long_lived()).failure,
            Failure::kBadSignature);
}

TEST(Interop, PyJwtEd25519TokenVerifiesHere) { expect_accepted_here(ed_private_jwk("ed-1")); }

TEST(Interop, PyJwtHs256TokenVerifiesHere) { expect_accepted_here(hs_jwk("hs-1")); }

void expect_accepted_there(const json& private_jwk) {
  const SigningKey key = testing::signing_key(private_jwk);
  MintRequest r;
  r.issuer = "game";
  r.subject = "alice";
  r.rooms = {"r1"};
  r.own = {"team-a"};
  r.now_unix_s = kNow;
  r.ttl_s = kFarAhead;
  const std::string token = mint(key, r).value();
  json pub = private_jwk;
  pub.erase("d");
  const TempFile key_file(pub.dump(), 0600);
  const TempFile token_file(token, 0600);
  const PyRun ok = python("pyjwt_decode.py", {key_file.path(), token_file.path(), "rotsync", "game"});
  ASSERT_EQ(ok.status, 0) << ok.out;
  EXPECT_EQ(json::parse(ok.out), json::parse(base64url_decode(testing::segments(token)[1]).value()));
  // The harness can fail: PyJWT refuses the wrong audience and a changed
  // signature.
  const PyRun aud = python("pyjwt_decode.py", {key_file.path(), token_file.path(), "other", "game"});
  EXPECT_EQ(aud.status, 1) << aud.out;
  EXPECT_NE(aud.out.find("InvalidAudienceError"), std::string::npos) << aud.out;
  std::string tampered = token;
  tampered[tampered.size() - 3] = tampered[tampered.size() - 3] == 'A' ? 'B' : 'A';
  const TempFile bad_file(tampered, 0600);
  const PyRun bad = python("pyjwt_decode.py", {key_file.path(), bad_file.path(), "rotsync", "game"});
  EXPECT_EQ(bad.status, 1) << bad.out;
  EXPECT_NE(bad.out.find("InvalidSignatureError"), std::string::npos) << bad.out;
}

TEST(Interop, MintedEd25519TokenVerifiesInPyJwt) { expect_accepted_there(ed_private_jwk("ed-1")); }

TEST(Interop, MintedHs256TokenVerifiesInPyJwt) { expect_accepted_there(hs_jwk("hs-1")); }

// A key made by generate_key() is read by PyJWT's JWK reader, both halves.
TEST(Interop, GeneratedKeysAreReadByPyJwt) {
  const GeneratedKey g = generate_key(Algorithm::kEdDSA, "gen-1").value();
  const TempFile priv(g.private_jwk, 0600);
  const TempFile claims_file(claims().dump(), 0600);
  const PyRun signed_there = python("pyjwt_encode.py", {priv.path(), claims_file.path()});
  ASSERT_EQ(signed_there.status, 0) << signed_there.out;
  const auto set = KeySet::parse(add_to_key_set("", g.public_jwk).value()).value();
  EXPECT_TRUE(verify_token(*set, signed_there.out, kNow + 1, long_lived()).ok());
}

}  // namespace
}  // namespace rotsync::auth
