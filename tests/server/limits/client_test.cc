#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <latch>
#include <limits>
#include <thread>
#include <vector>

#include "server/limits/client_limits.h"

namespace rotsync::limits {
namespace {

using core::Nanos;
using std::chrono::milliseconds;
using std::chrono::seconds;

LimitConfig client_config() {
  LimitConfig c;
  c.rpcs_per_s = 10;
  c.rpc_burst = 20;
  c.targets_per_s = 3;  // a token every 333,333,333.3 ns
  c.target_burst = 10;
  c.max_streams = 3;
  c.max_rooms = 2;
  c.updates_per_s = 1000;  // one a millisecond
  c.update_burst = 100;
  return c;
}

TEST(Limits, LabelsAreMetricLabels) {
  EXPECT_EQ(limit_label(Limit::kRpcs), "rpcs");
  EXPECT_EQ(limit_label(Limit::kTargets), "targets");
  EXPECT_EQ(limit_label(Limit::kStreams), "streams");
  EXPECT_EQ(limit_label(Limit::kRooms), "rooms");
  EXPECT_EQ(limit_label(Limit::kUpdates), "updates");
}

TEST(Client, KeyAndDistinctIncreasingIds) {
  const Client a("sub:alice", {}, Nanos(0));
  const Client b("sub:alice", {}, Nanos(0));
  EXPECT_EQ(a.key(), "sub:alice");
  EXPECT_NE(a.id(), 0u);
  EXPECT_GT(b.id(), a.id());
}

TEST(Client, RpcsAtTheirBurstThenTheirRate) {
  Client c("k", client_config(), Nanos(0));
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(c.take_rpc(Nanos(0))) << i;
  EXPECT_FALSE(c.take_rpc(Nanos(0)));
  EXPECT_FALSE(c.take_rpc(milliseconds(100) - Nanos(1)));
  EXPECT_TRUE(c.take_rpc(milliseconds(100)));
  EXPECT_FALSE(c.take_rpc(milliseconds(100)));
}

TEST(Client, TargetsAllOrNothing) {
  Client c("k", client_config(), Nanos(0));
  EXPECT_TRUE(c.take_targets(7, Nanos(0)).granted);
  const auto refused = c.take_targets(4, Nanos(0));
  EXPECT_FALSE(refused.granted);
  EXPECT_TRUE(c.take_targets(3, Nanos(0)).granted);  // the refused 4 took nothing
  const auto zero = c.take_targets(0, Nanos(0));
  EXPECT_TRUE(zero.granted);
  EXPECT_EQ(zero.retry_at, std::nullopt);
}

// retry_at is the first nanosecond at which the same take succeeds.
TEST(Client, RetryAtIsWhenTheTargetsAreThere) {
  Client c("k", client_config(), seconds(5));
  ASSERT_TRUE(c.take_targets(10, seconds(5)).granted);
  const auto one = c.take_targets(1, seconds(5));
  ASSERT_FALSE(one.granted);
  ASSERT_TRUE(one.retry_at.has_value());
  EXPECT_EQ(*one.retry_at, seconds(5) + Nanos(333'333'334));  // ceil(1e9 / 3)
  const auto two = c.take_targets(2, seconds(5));
  ASSERT_TRUE(two.retry_at.has_value());
  EXPECT_EQ(*two.retry_at, seconds(5) + Nanos(666'666'667));

  const auto early = c.take_targets(2, *two.retry_at - Nanos(1));
  EXPECT_FALSE(early.granted);
  EXPECT_EQ(early.retry_at, two.retry_at);  // asking again does not move it
  EXPECT_TRUE(c.take_targets(2, *two.retry_at).granted);
}

TEST(Client, MoreTargetsThanTheBurstAreNeverGranted) {
  Client c("k", client_config(), Nanos(0));
  const auto grant = c.take_targets(11, seconds(1000));  // full, and still not enough
  EXPECT_FALSE(grant.granted);
  EXPECT_EQ(grant.retry_at, std::nullopt);
  EXPECT_TRUE(c.take_targets(10, seconds(1000)).granted);  // it took nothing
  const auto huge = c.take_targets(std::numeric_limits<std::size_t>::max(), seconds(2000));
  EXPECT_FALSE(huge.granted);
  EXPECT_EQ(huge.retry_at, std::nullopt);
}

TEST(Client, UpdatesAllOrNothingAtTheirRate) {
  Client c("k", client_config(), Nanos(0));
  EXPECT_TRUE(c.take_updates(60, Nanos(0)));
  EXPECT_FALSE(c.take_updates(41, Nanos(0)));  // 40 left: takes nothing
  EXPECT_TRUE(c.take_updates(40, Nanos(0)));
  EXPECT_TRUE(c.take_updates(0, Nanos(0)));    // an empty frame is free
  EXPECT_FALSE(c.take_updates(1, Nanos(0)));
  EXPECT_FALSE(c.take_updates(25, milliseconds(25) - Nanos(1)));
  EXPECT_TRUE(c.take_updates(25, milliseconds(25)));
  EXPECT_FALSE(c.take_updates(1, milliseconds(25)));
}

// A frame larger than the burst could never be paid whole: it passes once
// the bucket is full, and empties it.
TEST(Client, AFrameLargerThanTheUpdateBurstPassesOnAFullBucket) {
  Client c("k", client_config(), Nanos(0));
  ASSERT_TRUE(c.take_updates(1, Nanos(0)));
  EXPECT_FALSE(c.take_updates(500, milliseconds(1) - Nanos(1)));  // 99.99...
  EXPECT_TRUE(c.take_updates(500, milliseconds(1)));              // full: 100
  EXPECT_FALSE(c.take_updates(1, milliseconds(1)));
  EXPECT_TRUE(c.take_updates(std::numeric_limits<std::size_t>::max(), milliseconds(101)));
}

TEST(Client, StreamsUpToTheirMaximumAndAfterRelease) {
  Client c("k", client_config(), Nanos(0));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(c.open_stream()) << i;
  EXPECT_FALSE(c.open_stream());
  EXPECT_EQ(c.open_streams(), 3u);  // the refused one is not counted
  c.close_stream();
  EXPECT_EQ(c.open_streams(), 2u);
  EXPECT_TRUE(c.open_stream());
  EXPECT_FALSE(c.open_stream());
  for (int i = 0; i < 3; ++i) c.close_stream();
  EXPECT_EQ(c.open_streams(), 0u);
  EXPECT_EQ(c.rooms(), 0u);  // independent counts
}

TEST(Client, RoomsUpToTheirMaximumAndAfterRelease) {
  Client c("k", client_config(), Nanos(0));
  EXPECT_TRUE(c.add_room());
  EXPECT_TRUE(c.add_room());
  EXPECT_FALSE(c.add_room());
  EXPECT_EQ(c.rooms(), 2u);
  EXPECT_EQ(c.open_streams(), 0u);
  c.remove_room();
  EXPECT_EQ(c.rooms(), 1u);
  EXPECT_TRUE(c.add_room());
  EXPECT_FALSE(c.add_room());
  c.remove_room();
  c.remove_room();
  EXPECT_EQ(c.rooms(), 0u);
}

TEST(Client, AMaximumOfZeroAllowsNone) {
  LimitConfig config;
  config.max_streams = 0;
  config.max_rooms = 0;
  Client c("k", config, Nanos(0));
  EXPECT_FALSE(c.open_stream());
  EXPECT_FALSE(c.add_room());
  EXPECT_EQ(c.open_streams(), 0u);
  EXPECT_EQ(c.rooms(), 0u);
}

// 4 threads, started together, open and close streams and rooms as fast as
// they can against maximums of 2: what the test itself counts as open at
// once never exceeds the maximum (an open that checked and incremented in
// two steps would let two threads past at 1), and at the end the counts are
// back to exactly 0 (a lost update would leave them off).
TEST(Client, ConcurrentOpensNeverPassTheMaximum) {
  LimitConfig config;
  config.max_streams = 2;
  config.max_rooms = 2;
  Client c("k", config, Nanos(0));
  std::atomic<int> streams{0}, rooms{0}, most_streams{0}, most_rooms{0};
  std::atomic<std::uint64_t> opened{0};
  auto note_most = [](std::atomic<int>& most, int n) {
    int m = most.load();
    while (n > m && !most.compare_exchange_weak(m, n)) {
    }
  };
  std::latch start(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      start.arrive_and_wait();
      for (int i = 0; i < 200'000; ++i) {
        if (c.open_stream()) {
          ++opened;
          note_most(most_streams, ++streams);
          --streams;
          c.close_stream();
        }
        if (c.add_room()) {
          note_most(most_rooms, ++rooms);
          --rooms;
          c.remove_room();
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_LE(most_streams.load(), 2);
  EXPECT_LE(most_rooms.load(), 2);
  EXPECT_EQ(c.open_streams(), 0u);
  EXPECT_EQ(c.rooms(), 0u);
  EXPECT_GT(opened.load(), 0u);
  // Whether the threads ever met at the maximum is the scheduler's choice
  // (on a busy machine they may not); that it holds there is not.
  ASSERT_TRUE(c.open_stream());
  ASSERT_TRUE(c.open_stream());
  EXPECT_FALSE(c.open_stream());
  c.close_stream();
  c.close_stream();
}

}  // namespace
}  // namespace rotsync::limits
