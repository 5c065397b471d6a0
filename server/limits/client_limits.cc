#include "server/limits/client_limits.h"

#include <algorithm>
#include <cassert>
#include <utility>
#include <vector>

namespace rotsync::limits {
namespace {

// Process-wide, so that ids stay unique across registries and are never
// reused after a sweep: the rooms' per-principal command shares are keyed by
// id, and a reused id would hand a new Client an old one's share.
std::atomic<std::uint64_t> next_client_id{1};

absl::string_view absl_view(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// Increments `count` unless it is at `max`; the compare-exchange makes the
// check and the increment one step, so concurrent opens never pass max.
bool increment_below(std::atomic<std::uint32_t>& count, std::uint32_t max) {
  std::uint32_t n = count.load(std::memory_order_relaxed);
  do {
    if (n >= max) return false;
  } while (!count.compare_exchange_weak(n, n + 1, std::memory_order_relaxed));
  return true;
}

// Decrements `count`, never below 0: a close without an open is a bug in
// the caller (asserted), but must not wrap to 2^32 - 1 and lock the
// principal out in a release build.
void decrement_above_zero(std::atomic<std::uint32_t>& count) {
  std::uint32_t n = count.load(std::memory_order_relaxed);
  do {
    assert(n > 0 && "close or remove without a matching open or add");
    if (n == 0) return;
  } while (!count.compare_exchange_weak(n, n - 1, std::memory_order_relaxed));
}

}  // namespace

std::string_view limit_label(Limit limit) {
  switch (limit) {
    case Limit::kRpcs:
      return "rpcs";
    case Limit::kTargets:
      return "targets";
    case Limit::kStreams:
      return "streams";
    case Limit::kRooms:
      return "rooms";
    case Limit::kUpdates:
      return "updates";
  }
  return "unknown";
}

Client::Client(std::string key, const LimitConfig& config, core::Nanos now)
    : id_(next_client_id.fetch_add(1, std::memory_order_relaxed)),
      key_(std::move(key)),
      max_streams_(config.max_streams),
      max_rooms_(config.max_rooms),
      rpcs_(config.rpcs_per_s, config.rpc_burst, now),
      targets_(config.targets_per_s, config.target_burst, now),
      updates_(config.updates_per_s, config.update_burst, now),
      update_burst_(config.update_burst) {}

bool Client::take_rpc(core::Nanos now) {
  std::lock_guard lock(mu_);
  return rpcs_.try_take(1, now);
}

Client::TargetGrant Client::take_targets(std::size_t n, core::Nanos now) {
  const auto tokens = static_cast<double>(n);
  std::lock_guard lock(mu_);
  if (targets_.try_take(tokens, now)) return {true, std::nullopt};
  // Under the same lock as the failed take, so retry_at is exact for the
  // level that refused it.
  return {false, targets_.available_at(tokens, now)};
}

bool Client::take_updates(std::size_t n, core::Nanos now) {
  if (n == 0) return true;
  const double tokens = std::min(static_cast<double>(n), update_burst_);
  std::lock_guard lock(mu_);
  return updates_.try_take(tokens, now);
}

bool Client::open_stream() { return increment_below(streams_, max_streams_); }
void Client::close_stream() { decrement_above_zero(streams_); }
bool Client::add_room() { return increment_below(rooms_, max_rooms_); }
void Client::remove_room() { decrement_above_zero(rooms_); }

std::uint32_t Client::open_streams() const noexcept {
  return streams_.load(std::memory_order_relaxed);
}
std::uint32_t Client::rooms() const noexcept { return rooms_.load(std::memory_order_relaxed); }

bool Client::idle(core::Nanos now) const {
  if (streams_.load(std::memory_order_relaxed) != 0) return false;
  if (rooms_.load(std::memory_order_relaxed) != 0) return false;
  std::lock_guard lock(mu_);
  return rpcs_.full(now) && targets_.full(now) && updates_.full(now);
}

core::Nanos Client::latest() const {
  std::lock_guard lock(mu_);
  return std::max({rpcs_.latest(), targets_.latest(), updates_.latest()});
}

ClientRegistry::ClientRegistry(LimitConfig config) : config_(config) {}

std::shared_ptr<Client> ClientRegistry::get(std::string_view key, core::Nanos now) {
  {
    std::shared_lock lock(mu_);
    const auto it = clients_.find(absl_view(key));
    if (it != clients_.end()) return it->second;
  }
  std::shared_ptr<Client> client;
  bool sweep_due = false;
  {
    std::unique_lock lock(mu_);
    // Another thread may have created it between the two locks.
    auto [it, inserted] = clients_.try_emplace(absl_view(key));
    if (inserted) {
      // Full, but not before the time of any Client forgotten: had this key's
      // old Client been forgotten full at horizon_, a new one starting earlier
      // would refill over time in which the old one had already been full.
      it->second = std::make_shared<Client>(std::string(key), config_, std::max(now, horizon_));
      sweep_due = ++created_since_sweep_ >= sweep_interval_;
      if (sweep_due) created_since_sweep_ = 0;
    }
    client = it->second;
  }
  // After the writer lock is released, and with `client` held (so this sweep
  // cannot forget the Client it is about to return).
  if (sweep_due) sweep(now);
  return client;
}

std::size_t ClientRegistry::sweep(core::Nanos now) {
  // Phase 1, shared lock: find candidates without stopping get(). Each is
  // held by a copy, so that a concurrent sweep cannot free it under us; the
  // map's reference and this one make a use_count of 2.
  std::vector<std::shared_ptr<Client>> candidates;
  {
    std::shared_lock lock(mu_);
    for (const auto& [key, client] : clients_) {
      if (client.use_count() == 1 && client->idle(now)) candidates.push_back(client);
    }
  }
  // Phase 2, writer lock: check again and erase. With the writer lock held
  // nobody can copy a Client out of the map (get() needs the lock), so a
  // use_count of 2 (the map's and ours) cannot grow: nobody else holds it,
  // nobody can start to, and whoever held it last has let go. The idle check
  // is repeated because someone may have used it between the phases.
  std::size_t forgotten = 0;
  {
    std::unique_lock lock(mu_);
    for (const auto& candidate : candidates) {
      if (candidate.use_count() != 2) continue;
      // use_count is a relaxed load; the acquire fence pairs with the
      // release of the last other holder's reference, so its last changes
      // to the counts are visible to idle() below.
      std::atomic_thread_fence(std::memory_order_acquire);
      if (!candidate->idle(now)) continue;
      const auto it = clients_.find(absl_view(candidate->key()));
      // A concurrent sweep may have erased it first (then its copy and ours
      // also make 2), and get() may have made a new Client for the key.
      if (it == clients_.end() || it->second != candidate) continue;
      clients_.erase(it);
      horizon_ = std::max({horizon_, now, candidate->latest()});
      ++forgotten;
    }
    // Even when nothing was forgotten: the next sweep get() runs is one more
    // scan of everything kept, which the creations until then pay for.
    created_since_sweep_ = 0;
    sweep_interval_ = std::max(kMinSweepInterval, clients_.size());
  }
  // `candidates` goes out of scope here, outside the lock: the forgotten
  // Clients are freed without blocking get().
  return forgotten;
}

std::size_t ClientRegistry::size() const {
  std::shared_lock lock(mu_);
  return clients_.size();
}

}  // namespace rotsync::limits
