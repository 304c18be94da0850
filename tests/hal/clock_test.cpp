// SPDX-License-Identifier: Apache-2.0
// MonotonicClock: absolute sleeps never return early; timespec conversions.
#include "sslbpinn/hal/clock.hpp"

#include <gtest/gtest.h>

namespace sslbpinn::hal {
namespace {

TEST(MonotonicClock, SleepUntilReachesTheAbsoluteDeadline) {
  MonotonicClock clock;
  const std::int64_t t0 = clock.now_ns();
  for (int i = 1; i <= 5; ++i) {
    const std::int64_t deadline = t0 + i * 1'000'000;
    clock.sleep_until(deadline);
    EXPECT_GE(clock.now_ns(), deadline);
  }
  EXPECT_LT(clock.now_ns() - t0, 500'000'000);
  const std::int64_t before = clock.now_ns();
  clock.sleep_until(t0);  // in the past: returns at once
  EXPECT_LT(clock.now_ns() - before, 50'000'000);
}

TEST(MonotonicClock, TimespecConversions) {
  const timespec ts = to_timespec(3'123'456'789);
  EXPECT_EQ(ts.tv_sec, 3);
  EXPECT_EQ(ts.tv_nsec, 123'456'789);
  EXPECT_EQ(to_ns(ts), 3'123'456'789);
  const timespec neg = to_timespec(-5);
  EXPECT_EQ(neg.tv_sec, 0);
  EXPECT_EQ(neg.tv_nsec, 0);
  EXPECT_GT(monotonic_now_ns(), 0);
}

}  // namespace
}  // namespace sslbpinn::hal
