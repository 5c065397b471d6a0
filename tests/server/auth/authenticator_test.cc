#include "server/auth/authenticator.h"

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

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

class AuthenticatorTest : public ::testing::Test {
 protected:
  std::shared_ptr<const KeySet> keys =
      testing::key_set({hs_jwk("hs-1"), ed_public_jwk("ed-1")});
  SigningKey hs = testing::signing_key(hs_jwk("hs-1"));
  SigningKey ed = testing::signing_key(ed_private_jwk("ed-1"));

  // A valid token for subject `sub`.
  std::string token_for(const std::string& sub, const SigningKey* key = nullptr) const {
    json c = good_claims();
    c["sub"] = sub;
    return testing::token(key ? *key : hs, c);
  }

  static AuthenticatorOptions with_capacity(std::size_t capacity, std::size_t shards = 16) {
    AuthenticatorOptions o;
    o.cache_capacity = capacity;
    o.cache_shards = shards;
    return o;
  }
};

TEST_F(AuthenticatorTest, NoKeysConfigured) {
  Authenticator auth({});
  EXPECT_EQ(auth.keys(), nullptr);
  const Verified v = auth.verify(token_for("alice"), kNow);
  EXPECT_FALSE(v.ok());
  EXPECT_EQ(v.failure, Failure::kUnknownKey);
  EXPECT_EQ(v.message, "no token keys are configured");
  auth.set_keys(keys);
  EXPECT_TRUE(auth.verify(token_for("alice"), kNow).ok());
  auth.set_keys(nullptr);
  EXPECT_EQ(auth.verify(token_for("alice"), kNow).message, "no token keys are configured");
}

TEST_F(AuthenticatorTest, AHitReturnsTheCachedPrincipal) {
  Authenticator auth({});
  auth.set_keys(keys);
  EXPECT_EQ(auth.keys(), keys);
  const std::string t = token_for("alice");
  const Verified first = auth.verify(t, kNow);
  ASSERT_TRUE(first.ok()) << first.message;
  EXPECT_EQ(auth.stats().hits, 0u);
  EXPECT_EQ(auth.stats().misses, 1u);
  EXPECT_EQ(auth.stats().size, 1u);

  const Verified second = auth.verify(t, kNow + 5);
  ASSERT_TRUE(second.ok());
  // The same object, not a new verification's.
  EXPECT_EQ(second.principal.get(), first.principal.get());
  EXPECT_EQ(second.window.expires_at, first.window.expires_at);
  const Authenticator::Stats s = auth.stats();
  EXPECT_EQ(s.hits, 1u);
  EXPECT_EQ(s.misses, 1u);
  EXPECT_EQ(s.size, 1u);
}

TEST_F(AuthenticatorTest, AHitExpires) {
  Authenticator auth({});
  auth.set_keys(keys);
  const std::string t = token_for("alice");
  const std::int64_t exp = kNow + 3600;
  const std::int64_t leeway = auth.options().verify.leeway_s;
  ASSERT_TRUE(auth.verify(t, kNow).ok());
  EXPECT_TRUE(auth.verify(t, exp + leeway - 1).ok());
  const Verified late = auth.verify(t, exp + leeway);
  EXPECT_FALSE(late.ok());
  EXPECT_EQ(late.failure, Failure::kExpired);
  EXPECT_EQ(late.message, verify_token(*keys, t, exp + leeway, {}).message);
  // Both later calls were answered from the cache, the refusal too.
  EXPECT_EQ(auth.stats().hits, 2u);
  EXPECT_EQ(auth.stats().misses, 1u);
  // A clock that steps back before iat - leeway refuses as verify_token does.
  const Verified early = auth.verify(t, kNow - 10 - leeway - 1);
  EXPECT_EQ(early.failure, Failure::kNotYetValid);
}

TEST_F(AuthenticatorTest, SetKeysForgetsAtOnce) {
  Authenticator auth({});
  auth.set_keys(keys);
  const std::string old_token = token_for("alice", &ed);  // kid ed-1
  ASSERT_TRUE(auth.verify(old_token, kNow).ok());
  ASSERT_TRUE(auth.verify(old_token, kNow).ok());
  ASSERT_EQ(auth.stats().hits, 1u);

  // The reload drops ed-1 and brings ed-2.
  auth.set_keys(testing::key_set({hs_jwk("hs-1"), ed_public_jwk("ed-2")}));
  EXPECT_EQ(auth.stats().size, 0u);
  const Verified refused = auth.verify(old_token, kNow);
  EXPECT_FALSE(refused.ok());
  EXPECT_EQ(refused.failure, Failure::kUnknownKey);
  EXPECT_EQ(refused.message, "no token key has kid 'ed-1'");
  const SigningKey ed2 = testing::signing_key(ed_private_jwk("ed-2"));
  EXPECT_TRUE(auth.verify(token_for("alice", &ed2), kNow).ok());
  EXPECT_EQ(auth.stats().hits, 1u);  // nothing since the reload was a hit
}

TEST_F(AuthenticatorTest, SetKeysWithTheSameKeysStillForgets) {
  Authenticator auth({});
  auth.set_keys(keys);
  const std::string t = token_for("alice");
  ASSERT_TRUE(auth.verify(t, kNow).ok());
  auth.set_keys(keys);
  ASSERT_TRUE(auth.verify(t, kNow).ok());
  EXPECT_EQ(auth.stats().hits, 0u);
  EXPECT_EQ(auth.stats().misses, 2u);
}

TEST_F(AuthenticatorTest, FailuresAreNotCached) {
  Authenticator auth({});
  auth.set_keys(keys);
  std::string bad = token_for("alice");
  bad[bad.size() - 3] = bad[bad.size() - 3] == 'A' ? 'B' : 'A';
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(auth.verify(bad, kNow).failure, Failure::kBadSignature);
  }
  EXPECT_EQ(auth.stats().size, 0u);
  EXPECT_EQ(auth.stats().misses, 3u);
  EXPECT_EQ(auth.stats().hits, 0u);
}

TEST_F(AuthenticatorTest, ATamperedCopyOfACachedTokenIsNotAHit) {
  Authenticator auth({});
  auth.set_keys(keys);
  const std::string t = token_for("alice");
  ASSERT_TRUE(auth.verify(t, kNow).ok());
  std::string tampered = t;
  tampered[tampered.size() - 2] = tampered[tampered.size() - 2] == 'A' ? 'B' : 'A';
  EXPECT_EQ(auth.verify(tampered, kNow).failure, Failure::kBadSignature);
  EXPECT_EQ(auth.stats().hits, 0u);
}

TEST_F(AuthenticatorTest, SizeIsCheckedBeforeTheCache) {
  Authenticator auth({});
  auth.set_keys(keys);
  EXPECT_EQ(auth.verify("", kNow).failure, Failure::kMissing);
  EXPECT_EQ(auth.verify(std::string(4097, 'a'), kNow).failure, Failure::kTooLarge);
  EXPECT_EQ(auth.stats().misses, 2u);
  EXPECT_EQ(auth.stats().size, 0u);
}

TEST_F(AuthenticatorTest, CapacityBoundHolds) {
  for (const std::size_t capacity : {std::size_t{1}, std::size_t{10}, std::size_t{50}}) {
    Authenticator auth(with_capacity(capacity));
    auth.set_keys(keys);
    for (int i = 0; i < 200; ++i) {
      ASSERT_TRUE(auth.verify(token_for("p" + std::to_string(i)), kNow).ok());
      ASSERT_LE(auth.stats().size, capacity);
    }
    EXPECT_GT(auth.stats().size, 0u);
    EXPECT_EQ(auth.stats().misses, 200u);
  }
  // With one shard the bound is reached exactly.
  Authenticator one(with_capacity(7, 1));
  one.set_keys(keys);
  for (int i = 0; i < 20; ++i) one.verify(token_for("p" + std::to_string(i)), kNow);
  EXPECT_EQ(one.stats().size, 7u);
}

TEST_F(AuthenticatorTest, NoCache) {
  Authenticator auth(with_capacity(0));
  auth.set_keys(keys);
  const std::string t = token_for("alice");
  EXPECT_TRUE(auth.verify(t, kNow).ok());
  EXPECT_TRUE(auth.verify(t, kNow).ok());
  EXPECT_EQ(auth.stats().hits, 0u);
  EXPECT_EQ(auth.stats().misses, 2u);
  EXPECT_EQ(auth.stats().size, 0u);
}

// CLOCK: a full shard evicts the first entry, going round, that was not
// hit since the hand last passed it.
TEST_F(AuthenticatorTest, EvictionGivesATokenInUseASecondChance) {
  Authenticator auth(with_capacity(2, 1));
  auth.set_keys(keys);
  const std::string a = token_for("a"), b = token_for("b"), c = token_for("c");
  auth.verify(a, kNow);
  auth.verify(b, kNow);
  auth.verify(a, kNow);  // a is in use
  ASSERT_EQ(auth.stats().hits, 1u);
  auth.verify(c, kNow);  // full: b goes, not a, though a is older
  EXPECT_EQ(auth.stats().size, 2u);

  auth.verify(a, kNow);
  EXPECT_EQ(auth.stats().hits, 2u);  // a stayed
  auth.verify(c, kNow);
  EXPECT_EQ(auth.stats().hits, 3u);  // c is there
  const std::uint64_t misses = auth.stats().misses;
  auth.verify(b, kNow);
  EXPECT_EQ(auth.stats().misses, misses + 1);  // b was evicted
}

TEST_F(AuthenticatorTest, ConcurrentVerificationIsCorrect) {
  AuthenticatorOptions options = with_capacity(64);
  Authenticator auth(options);
  auth.set_keys(keys);
  // 32 good tokens of both algorithms and 8 bad ones.
  std::vector<std::string> tokens;
  std::vector<std::string> subjects;
  for (int i = 0; i < 32; ++i) {
    subjects.push_back("p" + std::to_string(i));
    tokens.push_back(token_for(subjects.back(), i % 2 ? &ed : &hs));
  }
  for (int i = 0; i < 8; ++i) {
    std::string bad = token_for("x" + std::to_string(i));
    bad[bad.size() - 4] = bad[bad.size() - 4] == 'A' ? 'B' : 'A';
    subjects.push_back("");
    tokens.push_back(bad);
  }
  constexpr int kThreads = 4;
  constexpr int kCalls = 2000;
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      std::uint32_t x = 12345u + static_cast<std::uint32_t>(t);  // fixed seeds
      for (int i = 0; i < kCalls; ++i) {
        x = x * 1664525u + 1013904223u;
        const std::size_t k = (x >> 8) % tokens.size();
        const Verified v = auth.verify(tokens[k], kNow);
        const bool good = !subjects[k].empty();
        if (v.ok() != good || (good && v.principal->subject != subjects[k]) ||
            (!good && v.failure != Failure::kBadSignature)) {
          wrong.fetch_add(1);
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
  const Authenticator::Stats s = auth.stats();
  EXPECT_EQ(s.hits + s.misses, std::uint64_t{kThreads} * kCalls);
  EXPECT_GE(s.misses, 32u);  // each good token verified at least once
  EXPECT_GT(s.hits, 0u);
  EXPECT_LE(s.size, 32u);
}

TEST_F(AuthenticatorTest, ReloadsDuringConcurrentVerification) {
  Authenticator auth(with_capacity(16));
  auth.set_keys(keys);
  const auto without_hs = testing::key_set({ed_public_jwk("ed-1")});
  const std::string hs_token = token_for("alice", &hs);
  const std::string ed_token = token_for("bob", &ed);
  std::atomic<bool> stop{false};
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&] {
      while (!stop.load()) {
        // ed-1 is in every key set: always accepted.
        const Verified v = auth.verify(ed_token, kNow);
        if (!v.ok() || v.principal->subject != "bob") wrong.fetch_add(1);
        // hs-1 comes and goes: accepted or unknown, nothing else.
        const Verified h = auth.verify(hs_token, kNow);
        if (!h.ok() && h.failure != Failure::kUnknownKey) wrong.fetch_add(1);
      }
    });
  }
  for (int i = 0; i < 200; ++i) auth.set_keys(i % 2 ? keys : without_hs);
  auth.set_keys(without_hs);
  stop.store(true);
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
  // After the last reload, hs-1 is refused from the next call.
  EXPECT_EQ(auth.verify(hs_token, kNow).failure, Failure::kUnknownKey);
}

}  // namespace
}  // namespace rotsync::auth
