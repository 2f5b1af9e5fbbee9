#include "server/idle_watchdog.h"

#include <gtest/gtest.h>

#include <atomic>

#include "absl/time/clock.h"

namespace gallop::server {
namespace {

TEST(IdleWatchdogTest, AnIdleWatchIsCancelledOnceAndABusyOneNever) {
  IdleWatchdog dog(absl::Milliseconds(200));
  std::atomic<int> idle_cancels{0}, busy_cancels{0};
  const auto idle = dog.Start([&] { ++idle_cancels; });
  const auto busy = dog.Start([&] { ++busy_cancels; });
  for (int i = 0; i < 20; ++i) {
    absl::SleepFor(absl::Milliseconds(50));
    busy->Touch();
  }
  EXPECT_EQ(idle_cancels.load(), 1);
  EXPECT_TRUE(idle->timed_out());
  EXPECT_EQ(busy_cancels.load(), 0);
  EXPECT_FALSE(busy->timed_out());
}

TEST(IdleWatchdogTest, AWatchGoneBeforeItsTimeoutIsNeverCancelled) {
  std::atomic<int> cancels{0};
  {
    IdleWatchdog dog(absl::Milliseconds(100));
    dog.Start([&] { ++cancels; }).reset();
    absl::SleepFor(absl::Milliseconds(400));
  }
  EXPECT_EQ(cancels.load(), 0);
}

}  // namespace
}  // namespace gallop::server
