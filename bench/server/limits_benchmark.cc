// The per-call cost of the fair-share limits on the gRPC hot path: finding
// the caller's Client (ClientRegistry::get of a known key: a hash lookup
// under the shared lock and a reference count) and taking one RPC token
// (the Client's mutex and integer bucket arithmetic). Single-threaded and
// from 2 threads, for distinct principals (only the registry's lock and
// cache lines are shared) and for one principal (its Client's mutex and
// reference count too). Baselines in the same program: an empty loop, a
// plain absl::flat_hash_map lookup of the same keys, and the bucket alone.
#include <absl/container/flat_hash_map.h>
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/limits/client_limits.h"
#include "server/limits/token_bucket.h"

namespace {

using rotsync::core::Nanos;
using rotsync::limits::ClientRegistry;
using rotsync::limits::LimitConfig;

constexpr std::size_t kPrincipals = 1000;

const std::vector<std::string>& keys() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < kPrincipals; ++i) out.push_back("sub:user-" + std::to_string(i));
    return out;
  }();
  return k;
}

// High enough that (nearly) every take succeeds: the granted path is
// measured, and a run that refuses most reports an error.
LimitConfig bench_config() {
  LimitConfig config;
  config.rpcs_per_s = 1e12;
  config.rpc_burst = 1e6;
  return config;
}

// One registry for all runs and threads, with every principal known (the
// hot path is a hit). A function-local static: made once, thread-safely.
ClientRegistry& registry() {
  static ClientRegistry* reg = [] {
    auto* r = new ClientRegistry(bench_config());
    for (const auto& key : keys()) r->get(key, Nanos(0));
    return r;
  }();
  return *reg;
}

void BM_EmptyLoop(benchmark::State& state) {
  std::uint64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(++i);
  state.SetItemsProcessed(state.iterations());
}

void BM_FlatHashMapLookup(benchmark::State& state) {
  absl::flat_hash_map<std::string, std::uint64_t> map;
  for (std::size_t i = 0; i < kPrincipals; ++i) map.emplace(keys()[i], i);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::string& key = keys()[i];
    const auto it = map.find(absl::string_view(key.data(), key.size()));
    benchmark::DoNotOptimize(it->second);
    if (++i == kPrincipals) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_TokenBucketTryTake(benchmark::State& state) {
  rotsync::limits::TokenBucket bucket(1e12, 1e6, Nanos(0));
  Nanos now(0);
  std::uint64_t granted = 0;
  for (auto _ : state) {
    now += Nanos(1000);
    granted += bucket.try_take(1, now) ? 1 : 0;
  }
  if (granted == 0) state.SkipWithError("no take succeeded");
  state.SetItemsProcessed(state.iterations());
}

// Simulated time, shared by every run: each run starts where the latest one
// ended, so the registry's Clients never see it go backwards by a whole run
// (which would count as no time passed and starve the buckets).
std::atomic<std::int64_t> latest_ns{0};

void note_latest(Nanos now) {
  std::int64_t seen = latest_ns.load();
  while (now.count() > seen && !latest_ns.compare_exchange_weak(seen, now.count())) {
  }
}

// get() + take_rpc(): what every call pays. With `same_key`, every thread
// is the same principal; otherwise each thread walks its own share of them.
void get_and_take(benchmark::State& state, bool same_key) {
  ClientRegistry& reg = registry();
  const auto& k = keys();
  const std::size_t share = kPrincipals / static_cast<std::size_t>(state.threads());
  const std::size_t first = share * static_cast<std::size_t>(state.thread_index());
  std::size_t i = 0;
  Nanos now(latest_ns.load());
  std::uint64_t granted = 0;
  for (auto _ : state) {
    now += Nanos(1000);
    const auto client = reg.get(same_key ? k[0] : k[first + i], now);
    granted += client->take_rpc(now) ? 1 : 0;
    if (++i == share) i = 0;
  }
  note_latest(now);
  if (granted < static_cast<std::uint64_t>(state.iterations()) / 2)
    state.SkipWithError("most takes were refused");
  if (reg.size() != kPrincipals) state.SkipWithError("the registry created or forgot Clients");
  state.SetItemsProcessed(state.iterations());
}

void BM_RegistryGetTakeRpc(benchmark::State& state) { get_and_take(state, false); }
void BM_RegistryGetTakeRpcOnePrincipal(benchmark::State& state) { get_and_take(state, true); }

BENCHMARK(BM_EmptyLoop);
BENCHMARK(BM_FlatHashMapLookup);
BENCHMARK(BM_TokenBucketTryTake);
BENCHMARK(BM_RegistryGetTakeRpc)->Threads(1)->Threads(2);
BENCHMARK(BM_RegistryGetTakeRpcOnePrincipal)->Threads(1)->Threads(2);

}  // namespace

BENCHMARK_MAIN();
