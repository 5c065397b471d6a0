#include "server/auth/authenticator.h"

#include <algorithm>
#include <cstring>
#include <exception>
#include <optional>
#include <utility>

#include <absl/container/flat_hash_map.h>

namespace rotsync::auth {
namespace {

constexpr std::size_t kMaxShards = 16;

using Digest = crypto::Sha256Digest;

Verified refused(TokenError e) {
  Verified v;
  v.failure = e.failure;
  v.message = std::move(e.message);
  return v;
}

Verified no_keys() {
  return refused({Failure::kUnknownKey, "no token keys are configured"});
}

}  // namespace

// Not in the anonymous namespace: Authenticator::Shard (external linkage)
// holds them, and GCC refuses that in a unity build (-Wsubobject-linkage).
namespace authenticator_cache {

// The digest is already uniformly distributed; byte 0 picks the shard, so
// the table hashes bytes 8..15.
struct DigestHash {
  std::size_t operator()(const Digest& d) const {
    std::uint64_t v;
    std::memcpy(&v, d.data() + 8, sizeof v);
    return static_cast<std::size_t>(v);
  }
};

struct Entry {
  std::shared_ptr<const Principal> principal;
  ValidityWindow window;
  std::uint64_t generation = 0;
  bool referenced = false;  // hit since the CLOCK hand last passed it
};

}  // namespace authenticator_cache

// alignas: shards are locked by different threads; keep each mutex on its
// own cache line.
struct alignas(64) Authenticator::Shard {
  using Entry = authenticator_cache::Entry;
  explicit Shard(std::size_t cap) : capacity(cap) { ring.reserve(cap); }

  // Puts the entry in, evicting by CLOCK when full. Caller holds mu.
  void insert(const Digest& digest, Entry entry, std::uint64_t generation) {
    if (const auto it = map.find(digest); it != map.end()) {
      it->second = std::move(entry);  // a stale generation, or a racing miss
      return;
    }
    if (ring.size() < capacity) {
      ring.push_back(digest);
      map.emplace(digest, std::move(entry));
      return;
    }
    // Every slot of the ring is in the map; one pass clears every
    // referenced bit, so this ends within two.
    while (true) {
      Digest& slot = ring[hand];
      const auto victim = map.find(slot);
      const std::size_t here = hand;
      hand = (hand + 1) % capacity;
      if (victim->second.referenced && victim->second.generation == generation) {
        victim->second.referenced = false;
        continue;
      }
      map.erase(victim);
      ring[here] = digest;
      map.emplace(digest, std::move(entry));
      return;
    }
  }

  void clear() {
    map.clear();
    ring.clear();
    hand = 0;
  }

  std::mutex mu;
  const std::size_t capacity;
  absl::flat_hash_map<Digest, Entry, authenticator_cache::DigestHash> map;  // guarded by mu
  std::vector<Digest> ring;                            // guarded by mu
  std::size_t hand = 0;                                // guarded by mu
  std::uint64_t hits = 0;                              // guarded by mu
  std::uint64_t misses = 0;                            // guarded by mu
};

Authenticator::Authenticator(AuthenticatorOptions options) : options_(std::move(options)) {
  const std::size_t capacity = options_.cache_capacity;
  const std::size_t n =
      std::min({std::max<std::size_t>(options_.cache_shards, 1), kMaxShards, capacity});
  for (std::size_t i = 0; i < n; ++i) {
    shards_.push_back(std::make_unique<Shard>(capacity / n + (i < capacity % n ? 1 : 0)));
  }
}

Authenticator::~Authenticator() = default;

void Authenticator::set_keys(std::shared_ptr<const KeySet> keys) {
  {
    const std::lock_guard<std::mutex> lock(keys_mu_);
    keys_ = std::move(keys);
    generation_.fetch_add(1);
  }
  // The generation alone already makes every entry a miss; clearing frees
  // the memory of the principals now.
  for (const auto& shard : shards_) {
    const std::lock_guard<std::mutex> lock(shard->mu);
    shard->clear();
  }
}

std::shared_ptr<const KeySet> Authenticator::keys() const {
  const std::lock_guard<std::mutex> lock(keys_mu_);
  return keys_;
}

Authenticator::Shard& Authenticator::shard_for(const Digest& digest) {
  return *shards_[digest[0] % shards_.size()];
}

Verified Authenticator::verify(std::string_view token, std::int64_t now_unix_s) try {
  if (auto e = check_size(token, options_.verify)) {
    unsharded_misses_.fetch_add(1, std::memory_order_relaxed);
    return refused(*std::move(e));
  }
  const std::optional<Digest> digest =
      shards_.empty() ? std::nullopt : crypto::sha256(token);

  Shard* shard = digest ? &shard_for(*digest) : nullptr;
  if (shard != nullptr) {
    const std::lock_guard<std::mutex> lock(shard->mu);
    const auto it = shard->map.find(*digest);
    if (it != shard->map.end() &&
        it->second.generation == generation_.load(std::memory_order_acquire)) {
      ++shard->hits;
      Shard::Entry& e = it->second;
      if (auto refusal = check_window(e.window, now_unix_s, options_.verify.leeway_s)) {
        e.referenced = false;  // of no more use: the next eviction may take it
        return refused(*std::move(refusal));
      }
      e.referenced = true;
      Verified v;
      v.principal = e.principal;
      v.window = e.window;
      return v;
    }
    ++shard->misses;
  } else {
    unsharded_misses_.fetch_add(1, std::memory_order_relaxed);
  }

  std::shared_ptr<const KeySet> keys;
  std::uint64_t generation;
  {
    const std::lock_guard<std::mutex> lock(keys_mu_);
    keys = keys_;
    generation = generation_.load(std::memory_order_relaxed);
  }
  if (!keys) return no_keys();
  Verified v = verify_token(*keys, token, now_unix_s, options_.verify);
  if (v.ok() && shard != nullptr) {
    const std::lock_guard<std::mutex> lock(shard->mu);
    // Keys replaced while this call verified: its result must not outlive
    // the call.
    if (generation == generation_.load(std::memory_order_acquire)) {
      shard->insert(*digest, Shard::Entry{v.principal, v.window, generation, false}, generation);
    }
  }
  return v;
} catch (const std::exception&) {
  // Only an allocation can throw here (the cache's table growing); the
  // boundary keeps it from leaving the library. Not cached, not accepted.
  return refused({Failure::kMalformed, "token could not be verified (out of memory)"});
}

Authenticator::Stats Authenticator::stats() const {
  Stats s;
  s.misses = unsharded_misses_.load(std::memory_order_relaxed);
  for (const auto& shard : shards_) {
    const std::lock_guard<std::mutex> lock(shard->mu);
    s.hits += shard->hits;
    s.misses += shard->misses;
    s.size += shard->map.size();
  }
  return s;
}

}  // namespace rotsync::auth
