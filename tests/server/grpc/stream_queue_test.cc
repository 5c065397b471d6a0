#include "server/grpc/stream_queue.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace rotsync::grpc_service {
namespace {

using Queue = StreamQueue<core::Tick>;  // the payload is the frame's tick

Queue::Frame delta(core::Tick prev, core::Tick tick) { return {prev, tick, tick}; }

TEST(StreamQueue, FastStreamWritesEveryFrameInOrder) {
  Queue q(2, 10);  // snapshot of tick 10 in flight
  EXPECT_FALSE(q.offer(delta(10, 11)).has_value());  // queued behind it
  EXPECT_EQ(q.write_done(), 11u);
  EXPECT_FALSE(q.write_done().has_value());
  EXPECT_TRUE(q.idle());
  EXPECT_EQ(q.offer(delta(11, 12)), 12u);  // idle: written at once
  EXPECT_EQ(q.covered_through(), 12u);
  EXPECT_FALSE(q.lagging());
}

TEST(StreamQueue, SlowStreamIsBoundedThenCaughtUpWithOneFrame) {
  Queue q(2, 0);
  EXPECT_FALSE(q.offer(delta(0, 1)).has_value());
  EXPECT_FALSE(q.offer(delta(1, 2)).has_value());
  EXPECT_EQ(q.queued(), 2u);
  // The queue is full: more frames are dropped, never queued.
  for (core::Tick t = 3; t < 100; ++t) EXPECT_FALSE(q.offer(delta(t - 1, t)).has_value());
  EXPECT_EQ(q.queued(), 2u);
  EXPECT_TRUE(q.lagging());
  EXPECT_EQ(q.dropped(), 97u);
  EXPECT_FALSE(q.needs_catch_up());  // still writing
  EXPECT_EQ(q.write_done(), 1u);
  EXPECT_EQ(q.write_done(), 2u);
  EXPECT_FALSE(q.write_done().has_value());
  ASSERT_TRUE(q.needs_catch_up());
  EXPECT_EQ(q.covered_through(), 2u);  // the catch-up must cover (2, now]
  EXPECT_EQ(q.offer_catch_up({2, 99, 99}), 99u);
  EXPECT_FALSE(q.lagging());
  EXPECT_EQ(q.coalesced(), 1u);
  // Contiguous again.
  EXPECT_FALSE(q.offer(delta(99, 100)).has_value());
  EXPECT_EQ(q.write_done(), 100u);
}

// A frame held back (by a budget) is one the queue would have taken: the
// stream lags, catches up with one frame, and the drop count is not touched.
TEST(StreamQueue, AHeldBackFrameMakesTheStreamLagUntilItsCatchUp) {
  Queue q(2, 10);
  ASSERT_EQ(q.write_done(), std::nullopt);  // the snapshot written: idle
  EXPECT_TRUE(q.accepts(10, 11));
  EXPECT_FALSE(q.accepts(10, 10)) << "already covered";
  EXPECT_FALSE(q.accepts(11, 12)) << "does not chain";
  q.hold_back();
  EXPECT_TRUE(q.lagging());
  EXPECT_FALSE(q.accepts(10, 11)) << "lagging";
  EXPECT_EQ(q.held_back(), 1u);
  EXPECT_EQ(q.dropped(), 0u);
  ASSERT_TRUE(q.needs_catch_up());
  EXPECT_EQ(q.covered_through(), 10u);
  EXPECT_EQ(q.offer_catch_up({10, 14, 14}), 14u);
  EXPECT_FALSE(q.lagging());
  EXPECT_TRUE(q.accepts(14, 15)) << "behind the catch-up's write, it is queued";
  EXPECT_FALSE(q.offer(delta(14, 15)).has_value());
  EXPECT_EQ(q.queued(), 1u);
}

TEST(StreamQueue, AcceptsIsFalseWhenTheQueueIsFull) {
  Queue q(1, 0);
  EXPECT_TRUE(q.accepts(0, 1));
  EXPECT_FALSE(q.offer(delta(0, 1)).has_value());  // queued behind the snapshot
  EXPECT_FALSE(q.accepts(1, 2));
}

TEST(StreamQueue, AGapInTicksIsAcceptedWhenFramesChain) {
  Queue q(1, 5);
  ASSERT_TRUE(q.write_done() == std::nullopt);
  // The room skipped ticks 6 and 7 (overrun): the frame of tick 8 covers
  // changes after tick 5 and still chains.
  EXPECT_EQ(q.offer(delta(5, 8)), 8u);
  EXPECT_FALSE(q.lagging());
}

TEST(StreamQueue, AFrameThatDoesNotChainMakesTheStreamLag) {
  Queue q(4, 5);
  ASSERT_TRUE(q.write_done() == std::nullopt);
  EXPECT_FALSE(q.offer(delta(6, 7)).has_value());  // changes of tick 6 missing
  EXPECT_TRUE(q.needs_catch_up());
  EXPECT_FALSE(q.offer(delta(7, 8)).has_value());  // still lagging
  EXPECT_EQ(q.offer_catch_up({5, 8, 8}), 8u);
}

TEST(StreamQueue, FramesAlreadyCoveredAreIgnored) {
  Queue q(4, 20);
  EXPECT_FALSE(q.offer(delta(19, 20)).has_value());
  EXPECT_FALSE(q.lagging());
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(StreamQueue, AFrameChainsWhenNothingChangedSinceItsPrevTick) {
  Queue q(4, 10);
  ASSERT_FALSE(q.write_done().has_value());
  // The stream skipped ticks 11..14 (nothing changed, no frame was sent);
  // the frame of tick 15 covers changes after tick 8, the last change.
  EXPECT_EQ(q.offer(delta(8, 15)), 15u);
  EXPECT_FALSE(q.lagging());
  ASSERT_FALSE(q.write_done().has_value());
  EXPECT_EQ(q.offer(delta(15, 16)), 16u);
  EXPECT_EQ(q.covered_through(), 16u);
}

}  // namespace
}  // namespace rotsync::grpc_service
