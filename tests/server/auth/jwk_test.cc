#include "server/auth/jwk.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::auth {
namespace {

using testing::bytes;
using testing::json;


TEST(ReadKid, ReadsAndChecksTheKid) {
  EXPECT_EQ(read_kid(json{{"kid", "k-1"}}).value(), "k-1");
  EXPECT_INVALID(read_kid(json::object()),
                 "\"kid\" is required (a token names its key by kid)");
  EXPECT_INVALID(read_kid(json{{"kid", "\x7F"}}),
                 "\"kid\" must be 1 to 128 printable ASCII characters, got '\\x7f'");
}

TEST(ReadJwkMaterial, DecodesTheKeyMembers) {
  const JwkMaterial hs = read_jwk_material(testing::hs_jwk("h"), "verify").value();
  EXPECT_EQ(hs.algorithm, Algorithm::kHS256);
  EXPECT_EQ(hs.secret, testing::hs_secret());

  const JwkMaterial pub = read_jwk_material(testing::ed_public_jwk("e"), "verify").value();
  EXPECT_EQ(pub.algorithm, Algorithm::kEdDSA);
  EXPECT_EQ(pub.public_key, bytes(testing::kEdX));
  EXPECT_FALSE(pub.d.has_value());

  const JwkMaterial priv = read_jwk_material(testing::ed_private_jwk("e"), "sign").value();
  EXPECT_EQ(priv.d, bytes(testing::kEdD));
}

TEST(ReadJwkMaterial, KeyOpsMustAllowTheOperation) {
  json k = testing::ed_private_jwk("e");
  k["key_ops"] = {"sign"};
  EXPECT_TRUE(read_jwk_material(k, "sign").ok());
  EXPECT_INVALID(read_jwk_material(k, "verify"), "\"key_ops\" must contain \"verify\"");
}

TEST(ReadJwkMaterial, RefusesABadPrivatePart) {
  json k = testing::ed_private_jwk("e");
  k["d"] = base64url_encode("short");
  EXPECT_INVALID(read_jwk_material(k, "sign"),
                 "\"d\" is 5 bytes; an Ed25519 key must be 32 bytes");
  k["d"] = std::string(testing::kEdD) + "=";
  EXPECT_INVALID(read_jwk_material(k, "sign"),
                 "\"d\" is not valid base64url (RFC 4648 section 5, unpadded)");
}

}  // namespace
}  // namespace rotsync::auth
