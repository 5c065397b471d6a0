// Authenticator: the key set in use, and a cache of verified tokens that
// keeps signature checks off the hot path (a client sends the same token
// with every call for as long as it lives).
//
// The cache:
//  - is keyed by the SHA-256 of the token: it never holds a token, and a
//    different token (one bit flipped) is a different key;
//  - holds only successes, each with the principal, the token's validity
//    window and the generation of the key set that verified it. A hit is
//    re-checked against the window (so it is refused as expired when
//    now > exp + leeway, exactly as verify_token would) and against the
//    current generation: set_keys forgets every entry at once;
//  - is split in up to 16 shards by digest, each with its own mutex and
//    capacity / shards entries (the first capacity % shards shards one
//    more), so the total never exceeds cache_capacity;
//  - evicts by CLOCK (second chance) within a shard: a full shard replaces
//    the first entry, going round, that has not been hit since the hand
//    last passed it. A token in use survives a burst of new ones.
// Failures are not cached: a bad token costs a signature check each time
// (bounded by max_token_bytes); rate-limit failures in front of this.
//
// Thread-safety: every member function may be called from any thread at
// once. verify() on a hit takes one SHA-256 of the token and one shard
// lock; on a miss also the key-set lock, briefly, to copy the pointer.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string_view>
#include <vector>

#include "server/auth/key_set.h"
#include "server/auth/verifier.h"

namespace rotsync::auth {

struct AuthenticatorOptions {
  VerifyOptions verify;
  std::size_t cache_capacity = 10000;  // entries; 0: no cache
  // Shards of the cache, 1..16 (more is taken as 16; fewer than the
  // capacity is never used, so every shard holds at least one entry).
  // Tests use 1 to see the eviction order.
  std::size_t cache_shards = 16;
};

class Authenticator {
 public:
  explicit Authenticator(AuthenticatorOptions options);
  ~Authenticator();
  Authenticator(const Authenticator&) = delete;
  Authenticator& operator=(const Authenticator&) = delete;

  // Replaces the key set (a reload; null removes all keys): every cached
  // verification is forgotten at once, so a removed kid is refused from
  // the next call. A verify() running meanwhile finishes with the keys it
  // started with, and what it caches is never used.
  void set_keys(std::shared_ptr<const KeySet> keys);
  // The current key set; null before the first set_keys.
  std::shared_ptr<const KeySet> keys() const;

  // verify_token() with the current keys and options.verify, through the
  // cache. With no keys: Failure::kUnknownKey, "no token keys are
  // configured". Empty and oversized tokens are refused before hashing.
  // Should memory run out, Failure::kMalformed, "token could not be
  // verified (out of memory)": never an exception, never an acceptance.
  Verified verify(std::string_view token, std::int64_t now_unix_s);

  struct Stats {
    std::uint64_t hits = 0;    // calls answered from the cache
    std::uint64_t misses = 0;  // every other call; hits + misses = calls
    std::size_t size = 0;      // entries held now (some may be stale)
  };
  Stats stats() const;

  const AuthenticatorOptions& options() const { return options_; }

 private:
  struct Shard;

  Shard& shard_for(const crypto::Sha256Digest& digest);

  const AuthenticatorOptions options_;
  std::vector<std::unique_ptr<Shard>> shards_;

  mutable std::mutex keys_mu_;
  std::shared_ptr<const KeySet> keys_;  // guarded by keys_mu_
  // Bumped by set_keys; an entry of another generation is never a hit.
  std::atomic<std::uint64_t> generation_{0};
  // Calls counted outside any shard (no digest was computed).
  std::atomic<std::uint64_t> unsharded_misses_{0};
};

}  // namespace rotsync::auth
