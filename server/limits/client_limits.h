// Per-principal fair-share limits: what one client may use of the server.
//
// A principal is whoever the service bills a call to: a token's subject, a
// certificate's name, or all anonymous callers together; its key is that
// name (the service chooses the keys and keeps them apart, e.g. by prefix).
// Each principal has a Client, shared by all of its calls, with
//   - a bucket of RPCs: one token per unary call or stream start,
//     rpcs_per_s tokens per second, rpc_burst at most;
//   - a bucket of targets: one token per target set (however it is sent),
//     targets_per_s per second, target_burst at most;
//   - a bucket of updates: one token per object entry the server writes to
//     the principal's streams (frames, snapshots, catch-ups), updates_per_s
//     per second, update_burst at most. Fan-out is the costliest thing a
//     client can ask for (streams x objects x tick rate), so it is bounded
//     like the rest: a stream over it is sent fewer, coalesced frames;
//   - a count of open streams, at most max_streams;
//   - a count of rooms it created and has not deleted, at most max_rooms.
// The buckets refill on the monotonic time the caller passes in (core::Nanos,
// as everywhere in the server); nothing here reads a clock, logs or knows
// gRPC. A refused take or open changes nothing.
#pragma once

#include <absl/container/flat_hash_map.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>

#include "server/core/clock.h"
#include "server/limits/token_bucket.h"

namespace rotsync::limits {

// The same limits for every principal. Rates in tokens per second, bursts in
// tokens (each within TokenBucket's bounds: 0 to 1e15).
struct LimitConfig {
  double rpcs_per_s = 1000;
  double rpc_burst = 2000;
  double targets_per_s = 200000;
  double target_burst = 200000;
  double updates_per_s = 1000000;
  double update_burst = 1000000;
  std::uint32_t max_streams = 100;   // open streams at once
  std::uint32_t max_rooms = 100;     // rooms created and not yet deleted
};

// Which limit refused a call.
enum class Limit { kRpcs, kTargets, kStreams, kRooms, kUpdates };

// "rpcs", "targets", "streams", "rooms", "updates": a metric label.
std::string_view limit_label(Limit limit);

// The limits of one principal. Thread-safe: every member may be called from
// any thread at once. The buckets are guarded by one mutex held for a few
// integer operations; the stream and room counts are atomics.
class Client {
 public:
  // Normally made by ClientRegistry::get. Every bucket starts full at `now`.
  Client(std::string key, const LimitConfig& config, core::Nanos now);
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Unique per Client object in the process, never reused (a counter from
  // 1): a principal forgotten by ClientRegistry::sweep and seen again gets
  // a new id.
  std::uint64_t id() const noexcept { return id_; }
  const std::string& key() const noexcept { return key_; }

  // Takes one RPC token (a unary call or a stream's start); false if none.
  bool take_rpc(core::Nanos now);

  struct TargetGrant {
    bool granted;
    // When !granted: when n targets will be available if nothing else is
    // taken (taking them then succeeds); std::nullopt: never (n >
    // target_burst). Always nullopt when granted.
    std::optional<core::Nanos> retry_at;
  };
  // Takes n target tokens (n = 0 is always granted), all or none.
  TargetGrant take_targets(std::size_t n, core::Nanos now);

  // Takes the tokens of a frame of n object entries for one of the
  // principal's streams: min(n, update_burst), so that a frame larger than
  // the burst passes once the bucket is full (and empties it) rather than
  // never. All or none; n = 0 is always granted.
  bool take_updates(std::size_t n, core::Nanos now);

  // Counts a stream as open; false at max_streams (nothing counted).
  bool open_stream();
  // Precondition: a stream this principal opened (open_stream() returned
  // true) and has not closed. Never goes below 0.
  void close_stream();
  // Counts a room as created; false at max_rooms (nothing counted).
  bool add_room();
  // Precondition: a room counted by add_room() and not yet removed.
  void remove_room();

  std::uint32_t open_streams() const noexcept;
  std::uint32_t rooms() const noexcept;

 private:
  friend class ClientRegistry;

  // Nothing open, nothing counted, every bucket full at `now`.
  bool idle(core::Nanos now) const;
  // The latest time any bucket has seen.
  core::Nanos latest() const;

  const std::uint64_t id_;
  const std::string key_;
  const std::uint32_t max_streams_;
  const std::uint32_t max_rooms_;

  mutable std::mutex mu_;
  TokenBucket rpcs_;     // guarded by mu_
  TokenBucket targets_;  // guarded by mu_
  TokenBucket updates_;  // guarded by mu_
  const double update_burst_;

  std::atomic<std::uint32_t> streams_{0};
  std::atomic<std::uint32_t> rooms_{0};
};

// The Clients of the principals seen recently. Thread-safe.
//
// Locking: one std::shared_mutex over the map, never held while calling out;
// get() of a known key holds it shared for one hash lookup and a reference
// count increment. It is taken before a Client's mutex, never after.
class ClientRegistry {
 public:
  explicit ClientRegistry(LimitConfig config);

  // The principal's Client, created (buckets full at `now`) on first use.
  // Cost: a hash lookup under the shared (reader) lock on the hot path;
  // creation takes the writer lock. Every max(4096, clients kept by the
  // previous sweep) creations, the get() that creates one also runs
  // sweep(now), so that memory stays bounded by about twice the principals
  // in use plus 4096, at an amortised constant cost per creation.
  //
  // Two calls for one key return the same Client as long as anyone holds
  // it: the registry only forgets a Client nobody else holds. Hold it by
  // std::shared_ptr only, never by std::weak_ptr: a weak_ptr's lock() could
  // revive a Client while the registry forgets it.
  std::shared_ptr<Client> get(std::string_view key, core::Nanos now);

  // Forgets the Clients that nobody but the registry holds, with no open
  // streams, no rooms, and every bucket full at `now`: a later get() for
  // their key makes a new Client (new id) in the same state, so forgetting
  // changes nothing a client could observe. One subtlety, with times out of
  // order: the new Client starts full at the latest time the registry has
  // forgotten a Client at (or its own `now`, if later), never earlier, so a
  // principal can never get more than burst + rate x elapsed however often
  // it is forgotten; a call stamped before that time counts as no time
  // passed. Returns how many it forgot. Call it periodically (say once a
  // second); it holds the shared lock to find candidates and the writer
  // lock only to check and erase them.
  std::size_t sweep(core::Nanos now);

  // Clients currently known.
  std::size_t size() const;
  const LimitConfig& config() const noexcept { return config_; }

 private:
  static constexpr std::size_t kMinSweepInterval = 4096;  // creations

  const LimitConfig config_;
  mutable std::shared_mutex mu_;
  absl::flat_hash_map<std::string, std::shared_ptr<Client>> clients_;  // guarded by mu_
  std::size_t created_since_sweep_ = 0;                                // guarded by mu_
  std::size_t sweep_interval_ = kMinSweepInterval;                     // guarded by mu_
  // The latest time of a forgotten Client (sweep's `now` or later): new
  // Clients start no earlier.
  core::Nanos horizon_{std::numeric_limits<core::Nanos::rep>::min()};  // guarded by mu_
};

}  // namespace rotsync::limits
