#include "server/auth/crypto.h"

#include <openssl/err.h>

#include <string>

#include <gtest/gtest.h>

#include "server/auth/base64url.h"
#include "test_util.h"

namespace rotsync::auth::crypto {
namespace {

using testing::bytes;

std::string hex(const Sha256Digest& d) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (const unsigned char b : d) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}


TEST(Sha256, KnownAnswers) {
  // FIPS 180-2 appendix B.1, and the empty string.
  EXPECT_EQ(hex(sha256("abc").value()),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(hex(sha256("").value()),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Hmac256, KnownAnswers) {
  // RFC 4231 test case 2.
  const auto key = Hmac256::create("Jefe");
  ASSERT_NE(key, nullptr);
  EXPECT_EQ(hex(key->mac("what do ya want for nothing?").value()),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  // The key schedule is reused: a second MAC with the same key is the same.
  EXPECT_EQ(hex(key->mac("what do ya want for nothing?").value()),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  // RFC 4231 test case 1: key 0x0b x 20, "Hi There".
  const auto key1 = Hmac256::create(std::string(20, '\x0b'));
  EXPECT_EQ(hex(key1->mac("Hi There").value()),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  EXPECT_EQ(Hmac256::create(""), nullptr);
}

TEST(ConstantTimeEqual, ComparesLengthAndBytes) {
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_TRUE(constant_time_equal("", ""));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "ab"));
  EXPECT_FALSE(constant_time_equal("ab", "abc"));
}

TEST(Ed25519, SignsDeterministicallyAndVerifies) {
  const PkeyPtr priv = ed25519_private_key(bytes(testing::kEdD));
  const PkeyPtr pub = ed25519_public_key(bytes(testing::kEdX));
  ASSERT_TRUE(priv && pub);
  EXPECT_EQ(ed25519_raw_public(priv.get()), bytes(testing::kEdX));
  EXPECT_EQ(ed25519_raw_private(priv.get()), bytes(testing::kEdD));
  const std::string sig = ed25519_sign(priv.get(), "message").value();
  EXPECT_EQ(sig.size(), kEd25519SignatureBytes);
  EXPECT_EQ(ed25519_sign(priv.get(), "message").value(), sig);
  EXPECT_TRUE(ed25519_verify(pub.get(), "message", sig));
  EXPECT_FALSE(ed25519_verify(pub.get(), "messagf", sig));
  EXPECT_FALSE(ed25519_verify(pub.get(), "message", sig.substr(0, 63)));
  EXPECT_FALSE(ed25519_verify(pub.get(), "message", sig + "x"));
  EXPECT_EQ(ed25519_public_key("short"), nullptr);
  EXPECT_EQ(ed25519_private_key(std::string(33, 'a')), nullptr);
}

TEST(Ed25519, GeneratesDistinctKeys) {
  const PkeyPtr a = ed25519_generate();
  const PkeyPtr b = ed25519_generate();
  ASSERT_TRUE(a && b);
  EXPECT_NE(ed25519_raw_public(a.get()), ed25519_raw_public(b.get()));
}

// A failed check must not leave entries on the thread's OpenSSL error
// queue, where the next TLS call on the thread would find them.
TEST(Ed25519, FailuresLeaveNoOpenSslErrors) {
  ERR_clear_error();
  const PkeyPtr pub = ed25519_public_key(bytes(testing::kEdX));
  ASSERT_TRUE(pub);
  EXPECT_FALSE(ed25519_verify(pub.get(), "message", std::string(64, '\0')));
  EXPECT_FALSE(ed25519_verify(pub.get(), "message", std::string(64, '\xFF')));
  EXPECT_EQ(ERR_peek_error(), 0u);
}

TEST(RandomBytes, GivesTheLengthAskedFor) {
  EXPECT_EQ(random_bytes(32).value().size(), 32u);
  EXPECT_NE(random_bytes(32).value(), random_bytes(32).value());
  EXPECT_EQ(random_bytes(0).value(), "");
}

TEST(Cleanse, EmptiesTheString) {
  std::string s = "secret";
  cleanse(s);
  EXPECT_EQ(s, "");
}

}  // namespace
}  // namespace rotsync::auth::crypto
