// SPDX-License-Identifier: Apache-2.0
// CLOCK_MONOTONIC time source and absolute-deadline sleep.
#include "sslbpinn/hal/clock.hpp"

#include <cerrno>

namespace sslbpinn::hal {

std::int64_t to_ns(const timespec& ts) noexcept {
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + static_cast<std::int64_t>(ts.tv_nsec);
}

timespec to_timespec(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerSecond);
  ts.tv_nsec = static_cast<long>(ns % kNsPerSecond);
  return ts;
}

std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return to_ns(ts);
}

std::int64_t realtime_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return to_ns(ts);
}

std::int64_t MonotonicClock::now_ns() const noexcept { return monotonic_now_ns(); }

void MonotonicClock::sleep_until(std::int64_t deadline_ns) noexcept {
  const timespec ts = to_timespec(deadline_ns);
  // With TIMER_ABSTIME an interrupted sleep is simply restarted on the same deadline.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace sslbpinn::hal
