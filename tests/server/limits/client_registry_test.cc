#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/limits/client_limits.h"

namespace rotsync::limits {
namespace {

using core::Nanos;
using std::chrono::milliseconds;
using std::chrono::seconds;

LimitConfig small_config() {
  LimitConfig c;
  c.rpcs_per_s = 10;
  c.rpc_burst = 20;
  c.targets_per_s = 100;
  c.target_burst = 100;
  c.max_streams = 3;
  c.max_rooms = 2;
  c.updates_per_s = 1000;
  c.update_burst = 100;
  return c;
}

TEST(ClientRegistry, SameKeySameClientDifferentKeysDifferentIds) {
  ClientRegistry reg(small_config());
  const auto a = reg.get("sub:alice", Nanos(0));
  const auto a2 = reg.get("sub:alice", seconds(1));
  const auto b = reg.get("sub:bob", Nanos(0));
  EXPECT_EQ(a, a2);
  EXPECT_EQ(a->key(), "sub:alice");
  EXPECT_EQ(b->key(), "sub:bob");
  EXPECT_NE(a->id(), b->id());
  EXPECT_EQ(reg.size(), 2u);
  EXPECT_EQ(reg.config().max_streams, 3u);
  // One principal's calls share its limits.
  ASSERT_TRUE(a->open_stream());
  EXPECT_EQ(a2->open_streams(), 1u);
  EXPECT_EQ(b->open_streams(), 0u);
  a->close_stream();
}

// A principal whose frames took updates is kept until that bucket is full
// again: forgetting it sooner would refill it early.
TEST(ClientRegistry, SweepKeepsAClientUntilItsUpdatesAreRefilled) {
  ClientRegistry reg(small_config());
  reg.get("k", Nanos(0))->take_updates(50, Nanos(0));
  EXPECT_EQ(reg.sweep(milliseconds(50) - Nanos(1)), 0u);
  EXPECT_EQ(reg.size(), 1u);
  EXPECT_EQ(reg.sweep(milliseconds(50)), 1u);
}

TEST(ClientRegistry, ANewClientStartsFullAtItsFirstUse) {
  ClientRegistry reg(small_config());
  const auto c = reg.get("k", seconds(100));
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(c->take_rpc(seconds(100))) << i;
  EXPECT_FALSE(c->take_rpc(seconds(100)));  // not 100 s of refill
}

// Only Clients that nobody holds, with nothing open and full buckets, are
// forgotten; each of the others is kept for its own reason.
TEST(ClientRegistry, SweepForgetsOnlyIdleFullClients) {
  ClientRegistry reg(small_config());
  const Nanos t0(0);
  const auto held = reg.get("held", t0);
  reg.get("stream", t0)->open_stream();
  reg.get("room", t0)->add_room();
  reg.get("rpcs", t0)->take_rpc(t0);
  reg.get("targets", t0)->take_targets(1, t0);
  const std::uint64_t idle_id = reg.get("idle", t0)->id();
  ASSERT_EQ(reg.size(), 6u);

  EXPECT_EQ(reg.sweep(t0), 1u);
  EXPECT_EQ(reg.size(), 5u);
  EXPECT_NE(reg.get("idle", t0)->id(), idle_id);  // forgotten: a new Client

  // 99 ms: the rpc bucket (10/s) still lacks 0.01 token, the target bucket
  // (100/s) is full again.
  EXPECT_EQ(reg.sweep(milliseconds(99)), 2u);  // "idle" again, "targets"
  EXPECT_EQ(reg.size(), 4u);
  EXPECT_EQ(reg.sweep(milliseconds(100)), 1u);  // "rpcs"
  EXPECT_EQ(reg.size(), 3u);

  // Held, or with a stream or a room open, they stay whatever the time.
  EXPECT_EQ(reg.sweep(seconds(3600)), 0u);
  EXPECT_EQ(reg.get("held", seconds(3600)), held);
  auto stream = reg.get("stream", seconds(3600));
  auto room = reg.get("room", seconds(3600));
  EXPECT_EQ(stream->open_streams(), 1u);
  EXPECT_EQ(room->rooms(), 1u);
  stream->close_stream();
  room->remove_room();
  EXPECT_EQ(reg.sweep(seconds(3600)), 0u);  // still held, by this test
  const std::uint64_t stream_id = stream->id();
  std::weak_ptr<Client> weak = stream;
  room.reset();
  stream.reset();
  // The registry let go of the forgotten ones: nothing else keeps them.
  EXPECT_EQ(reg.sweep(seconds(3600)), 2u);
  EXPECT_TRUE(weak.expired());
  EXPECT_EQ(reg.size(), 1u);  // "held"
  EXPECT_NE(reg.get("stream", seconds(3600))->id(), stream_id);
}

TEST(ClientRegistry, IdsAreNeverReused) {
  ClientRegistry reg(small_config());
  ClientRegistry other(small_config());
  std::set<std::uint64_t> ids;
  for (int round = 0; round < 100; ++round) {
    const Nanos now = seconds(round);
    for (const char* key : {"a", "b", "c"}) {
      EXPECT_TRUE(ids.insert(reg.get(key, now)->id()).second);
      EXPECT_TRUE(ids.insert(other.get(key, now)->id()).second);
    }
    EXPECT_EQ(reg.sweep(now), 3u);
    EXPECT_EQ(other.sweep(now), 3u);
  }
  EXPECT_EQ(ids.size(), 600u);
}

// Forgotten while full, then seen again with a time older than the sweep (a
// call whose clock reading was taken before it, as happens across threads):
// the new Client must not refill over time the old one already had.
TEST(ClientRegistry, ForgettingNeverGrantsMoreThanTheRate) {
  LimitConfig config = small_config();
  config.rpcs_per_s = 1;
  config.rpc_burst = 5;
  ClientRegistry reg(config);
  int granted = 0;
  {
    const auto c = reg.get("k", Nanos(0));
    for (int i = 0; i < 10; ++i) granted += c->take_rpc(Nanos(0));
  }
  ASSERT_EQ(reg.sweep(seconds(5)), 1u);  // full again at 5 s
  {
    const auto c = reg.get("k", seconds(1));  // stale
    for (int i = 0; i < 10; ++i) granted += c->take_rpc(seconds(1));
    for (int i = 0; i < 10; ++i) granted += c->take_rpc(seconds(5));
  }
  // By 5 s: a burst of 5 and 5 seconds at 1 per second.
  EXPECT_EQ(granted, 10);
}

// get() sweeps by itself every max(4096, Clients kept) creations, so that
// principals seen once and gone do not pile up: the registry stays within
// twice the principals in use plus 4096. Held ones are kept.
TEST(ClientRegistry, GetSweepsSoThatMemoryStaysBounded) {
  for (const int in_use : {100, 5000}) {
    SCOPED_TRACE(in_use);
    ClientRegistry reg(small_config());
    std::vector<std::shared_ptr<Client>> held;
    for (int i = 0; i < in_use; ++i) held.push_back(reg.get("held-" + std::to_string(i), Nanos(0)));
    std::size_t most = 0;
    for (int i = 0; i < 50'000; ++i) {
      reg.get("once-" + std::to_string(i), Nanos(i));
      most = std::max(most, reg.size());
    }
    EXPECT_LE(most, 2u * static_cast<std::size_t>(in_use) + 4096u);
    for (int i = 0; i < in_use; ++i) {
      ASSERT_EQ(reg.get("held-" + std::to_string(i), Nanos(50'000)), held[i]);
    }
  }
}

// Tracks, per key, which Client the test's threads hold: while any holds
// one, every get() for that key must return the same one. A thread
// registers after get() and unregisters before letting go.
class Holders {
 public:
  void acquire(const Client& c) {
    std::lock_guard lock(mu_);
    if (holders_ > 0 && id_ != c.id()) ++violations_;
    if (holders_ == 0) id_ = c.id();
    ++holders_;
  }
  void release() {
    std::lock_guard lock(mu_);
    --holders_;
  }
  int violations() const {
    std::lock_guard lock(mu_);
    return violations_;
  }

 private:
  mutable std::mutex mu_;
  std::uint64_t id_ = 0;
  int holders_ = 0;
  int violations_ = 0;
};

// 3 threads get, use and drop the Clients of 4 principals (one at a time,
// picked at random) as fast as they can while a 4th thread sweeps without
// pause; the buckets refill within a nanosecond, so a Client is forgettable
// whenever nobody holds it, and with more principals than threads one always
// is. The registry must never hand out a second Client for a principal while
// one is held. The workers go on until the sweeper has forgotten Clients
// while they run 100 times, so that the race is really run.
TEST(ClientRegistry, SweepRacingGetNeverSplitsAPrincipal) {
  LimitConfig config;
  config.rpcs_per_s = 1e12;
  config.rpc_burst = 10;
  config.targets_per_s = 1e12;
  config.target_burst = 10;
  ClientRegistry reg(config);
  constexpr int kKeys = 4, kWorkers = 3;
  const std::string keys[kKeys] = {"a", "b", "c", "d"};
  Holders holders[kKeys];
  std::atomic<std::int64_t> clock{0};
  std::atomic<std::uint64_t> forgotten{0};
  std::atomic<int> running{kWorkers};

  std::thread sweeper([&] {
    while (running.load() > 0) forgotten += reg.sweep(Nanos(clock.load() + 1));
  });
  std::vector<std::thread> workers;
  for (int t = 0; t < kWorkers; ++t) {
    workers.emplace_back([&, t] {
      std::mt19937 rng(static_cast<unsigned>(t));
      std::uniform_int_distribution<int> pick(0, kKeys - 1);
      for (int i = 0; i < 10'000'000 && (i < 200'000 || forgotten.load() < 100); ++i) {
        const int k = pick(rng);
        const Nanos now(clock.fetch_add(1));
        auto c = reg.get(keys[k], now);
        holders[k].acquire(*c);
        EXPECT_TRUE(c->take_rpc(now));
        if (c->open_stream()) c->close_stream();
        holders[k].release();
        c.reset();
      }
      --running;
    });
  }
  for (auto& w : workers) w.join();
  sweeper.join();

  for (int k = 0; k < kKeys; ++k) EXPECT_EQ(holders[k].violations(), 0) << keys[k];
  EXPECT_GE(forgotten.load(), 100u);
}

// 4 threads, two principals, every call shape at once, with a sweep now and
// then, on a shared simulated clock (each call takes the next microsecond,
// so calls reach a Client slightly out of order). Demand is five times the
// RPC rate. At the end, per principal: RPCs and targets granted never
// exceed burst + rate * elapsed, streams and rooms open at once never
// exceeded their maximum, and everything closed is counted back to 0.
TEST(ClientRegistry, ConcurrentUseKeepsEveryLimit) {
  LimitConfig config;
  config.rpcs_per_s = 100'000;  // 0.1 per simulated microsecond
  config.rpc_burst = 50;
  config.targets_per_s = 1'000'000;
  config.target_burst = 100;
  config.max_streams = 3;
  config.max_rooms = 2;
  ClientRegistry reg(config);
  constexpr int kThreads = 4, kCalls = 50'000;
  const std::string keys[2] = {"sub:a", "sub:b"};
  struct PerKey {
    std::atomic<std::uint64_t> rpcs{0}, targets{0}, refused_targets{0};
    std::atomic<int> streams{0}, rooms{0}, most_streams{0}, most_rooms{0};
    Holders holders;
  };
  PerKey per_key[2];
  std::atomic<std::int64_t> clock{0};
  auto note_most = [](std::atomic<int>& most, int n) {
    int m = most.load();
    while (n > m && !most.compare_exchange_weak(m, n)) {
    }
  };

  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      // Streams and rooms this thread holds, per key, closed a few calls
      // later so that the threads compete for the maximum.
      std::vector<std::shared_ptr<Client>> streams, rooms;
      for (int i = 0; i < kCalls; ++i) {
        const int k = (i + t) % 2;
        PerKey& pk = per_key[k];
        const Nanos now(clock.fetch_add(1000));
        auto c = reg.get(keys[k], now);
        pk.holders.acquire(*c);
        if (c->take_rpc(now)) ++pk.rpcs;
        const std::size_t n = static_cast<std::size_t>(i % 7) + 1;
        const auto grant = c->take_targets(n, now);
        if (grant.granted) {
          pk.targets += n;
        } else {
          ++pk.refused_targets;
          EXPECT_GT(grant.retry_at.value_or(Nanos(0)), now);
        }
        if (c->open_stream()) {
          note_most(pk.most_streams, ++pk.streams);
          streams.push_back(c);
        }
        if (i % 3 == 0 && c->add_room()) {
          note_most(pk.most_rooms, ++pk.rooms);
          rooms.push_back(c);
        }
        if (streams.size() > 2 || (i % 5 == 0 && !streams.empty())) {
          const auto s = streams.front();
          streams.erase(streams.begin());
          --per_key[s->key() == keys[0] ? 0 : 1].streams;
          s->close_stream();
        }
        if (rooms.size() > 1 || (i % 11 == 0 && !rooms.empty())) {
          const auto r = rooms.back();
          rooms.pop_back();
          --per_key[r->key() == keys[0] ? 0 : 1].rooms;
          r->remove_room();
        }
        if (t == 0 && i % 256 == 0) reg.sweep(now);
        pk.holders.release();
      }
      for (const auto& s : streams) {
        --per_key[s->key() == keys[0] ? 0 : 1].streams;
        s->close_stream();
      }
      for (const auto& r : rooms) {
        --per_key[r->key() == keys[0] ? 0 : 1].rooms;
        r->remove_room();
      }
    });
  }
  for (auto& th : threads) th.join();

  const double elapsed_s = static_cast<double>(clock.load()) * 1e-9;
  for (int k = 0; k < 2; ++k) {
    const PerKey& pk = per_key[k];
    const double rpc_supply = config.rpc_burst + config.rpcs_per_s * elapsed_s;
    const double target_supply = config.target_burst + config.targets_per_s * elapsed_s;
    SCOPED_TRACE(keys[k]);
    EXPECT_LE(static_cast<double>(pk.rpcs.load()), rpc_supply);
    EXPECT_LE(static_cast<double>(pk.targets.load()), target_supply);
    // Not vacuous: demand exceeded supply, and most of the supply was used.
    EXPECT_GT(static_cast<double>(pk.rpcs.load()), 0.5 * rpc_supply);
    EXPECT_GT(pk.refused_targets.load(), 0u);
    EXPECT_LE(pk.most_streams.load(), 3);
    EXPECT_LE(pk.most_rooms.load(), 2);
    EXPECT_EQ(pk.most_streams.load(), 3);  // the maximum was reached
    EXPECT_EQ(pk.holders.violations(), 0);
    const auto c = reg.get(keys[k], Nanos(clock.load()));
    EXPECT_EQ(c->open_streams(), 0u);
    EXPECT_EQ(c->rooms(), 0u);
  }
}

}  // namespace
}  // namespace rotsync::limits
