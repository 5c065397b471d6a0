// load/run_state.h's WriteQueue: one write in flight, batches of what queued
// meanwhile, at most kMaxBatch a message, and a bounded queue whose excess
// is dropped and counted (a flood held back by the server's target limit).
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "load/run_state.h"

namespace rotsync::load::internal {
namespace {

PendingTarget push(std::uint64_t id) {
  PendingTarget t;
  t.push_id = id;
  return t;
}

TEST(WriteQueue, TheFirstPushWritesAtOnceTheRestWaitForItAndComeInOrder) {
  WriteQueue q;
  std::vector<PendingTarget> batch;
  ASSERT_TRUE(q.enqueue(push(1), batch));
  ASSERT_EQ(batch.size(), 1u);
  EXPECT_EQ(batch[0].push_id, 1u);
  for (std::uint64_t id = 2; id <= 4; ++id) EXPECT_FALSE(q.enqueue(push(id), batch));
  ASSERT_EQ(q.next(batch), WriteQueue::Next::kWrite);
  ASSERT_EQ(batch.size(), 3u);
  EXPECT_EQ(batch[0].push_id, 2u);
  EXPECT_EQ(batch[2].push_id, 4u);
  EXPECT_EQ(q.next(batch), WriteQueue::Next::kIdle);
  EXPECT_TRUE(q.enqueue(push(5), batch));
}

TEST(WriteQueue, ABatchIsAtMostKMaxBatch) {
  WriteQueue q;
  std::vector<PendingTarget> batch;
  ASSERT_TRUE(q.enqueue(push(0), batch));
  const std::uint64_t n = WriteQueue::kMaxBatch + 5;
  for (std::uint64_t id = 1; id <= n; ++id) q.enqueue(push(id), batch);
  ASSERT_EQ(q.next(batch), WriteQueue::Next::kWrite);
  ASSERT_EQ(batch.size(), WriteQueue::kMaxBatch);
  EXPECT_EQ(batch.front().push_id, 1u);
  EXPECT_EQ(batch.back().push_id, WriteQueue::kMaxBatch);
  ASSERT_EQ(q.next(batch), WriteQueue::Next::kWrite);
  ASSERT_EQ(batch.size(), 5u);
  EXPECT_EQ(batch.back().push_id, n);
  EXPECT_EQ(q.next(batch), WriteQueue::Next::kIdle);
}

TEST(WriteQueue, BeyondKMaxQueuedPushesAreDroppedAndCounted) {
  WriteQueue q;
  std::vector<PendingTarget> batch;
  ASSERT_TRUE(q.enqueue(push(0), batch));  // in flight, never completing
  for (std::uint64_t id = 1; id <= WriteQueue::kMaxQueued + 7; ++id) {
    EXPECT_FALSE(q.enqueue(push(id), batch));
  }
  EXPECT_EQ(q.dropped(), 7u);
  // The write completes: the queue drains in batches, oldest first.
  ASSERT_EQ(q.next(batch), WriteQueue::Next::kWrite);
  EXPECT_EQ(batch.front().push_id, 1u);
}

TEST(WriteQueue, CloseHalfClosesOnceTheQueueIsEmpty) {
  WriteQueue q;
  std::vector<PendingTarget> batch;
  ASSERT_TRUE(q.enqueue(push(1), batch));
  q.enqueue(push(2), batch);
  EXPECT_FALSE(q.close());  // a write is in flight
  EXPECT_EQ(q.next(batch), WriteQueue::Next::kWrite);
  EXPECT_EQ(q.next(batch), WriteQueue::Next::kWritesDone);
  EXPECT_EQ(q.next(batch), WriteQueue::Next::kIdle);
}

}  // namespace
}  // namespace rotsync::load::internal
