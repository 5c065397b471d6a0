#include "server/core/tick_schedule.h"

#include <gtest/gtest.h>

namespace rotsync::core {
namespace {

using std::chrono::milliseconds;

TEST(TickSchedule, PeriodIsRoundedToNanoseconds) {
  EXPECT_EQ(TickSchedule(Nanos(0), 60).period(), Nanos(16'666'667));
  EXPECT_EQ(TickSchedule(Nanos(0), 240).period(), Nanos(4'166'667));
  EXPECT_EQ(TickSchedule(Nanos(0), 1).period(), Nanos(1'000'000'000));
}

TEST(TickSchedule, NothingDueBeforeTheFirstDeadline) {
  TickSchedule s(Nanos(1000), 60);
  EXPECT_FALSE(s.poll(Nanos(999)).has_value());
  const auto due = s.poll(Nanos(1000));
  ASSERT_TRUE(due.has_value());
  EXPECT_EQ(due->tick, 0u);
  EXPECT_EQ(due->lateness, Nanos(0));
  EXPECT_FALSE(s.poll(Nanos(1000)).has_value());  // tick 0 ran
}

// Deadlines come from the start, not from when the previous tick ran, so a
// late tick does not push the next one back.
TEST(TickSchedule, AbsoluteDeadlinesDoNotDrift) {
  const Nanos start(123);
  TickSchedule s(start, 60);
  for (Tick k = 0; k < 1'000'000; ++k) {
    // Every tick runs 3 ms late.
    const auto due = s.poll(s.deadline(k) + milliseconds(3));
    ASSERT_TRUE(due.has_value());
    ASSERT_EQ(due->tick, k);
    ASSERT_EQ(due->missed, 0u);
    ASSERT_EQ(due->lateness, milliseconds(3));
  }
  EXPECT_EQ(s.next_deadline(), start + Nanos(16'666'667) * 1'000'000);
  EXPECT_EQ(s.missed_total(), 0u);
}

// An overrun of several periods skips the passed deadlines instead of
// running them in a burst.
TEST(TickSchedule, OverrunSkipsAndCountsMissedTicks) {
  TickSchedule s(Nanos(0), 100);  // 10 ms
  ASSERT_EQ(s.poll(Nanos(0))->tick, 0u);
  const auto late = s.poll(milliseconds(45));  // deadlines 10..40 passed
  ASSERT_TRUE(late.has_value());
  EXPECT_EQ(late->tick, 4u);
  EXPECT_EQ(late->missed, 3u);
  EXPECT_EQ(late->deadline, milliseconds(40));
  EXPECT_EQ(late->lateness, milliseconds(5));
  EXPECT_FALSE(s.poll(milliseconds(49)).has_value());
  EXPECT_EQ(s.poll(milliseconds(50))->tick, 5u);
  EXPECT_EQ(s.missed_total(), 3u);
}

}  // namespace
}  // namespace rotsync::core
