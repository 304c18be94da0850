// SPDX-License-Identifier: Apache-2.0
// Clock interface and the CLOCK_MONOTONIC implementation the real-time loop sleeps on.
#pragma once

#include <time.h>

#include <cstdint>

namespace sslbpinn::hal {

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;

// Time as int64 nanoseconds: the loop does arithmetic on deadlines and a plain integer cannot be
// mixed up across clocks by a silent chrono conversion.
class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
  // Sleeps until the absolute time `deadline_ns` on this clock; returns at once if it has passed.
  virtual void sleep_until(std::int64_t deadline_ns) noexcept = 0;

 protected:
  Clock() = default;
  Clock(const Clock&) = default;
  Clock& operator=(const Clock&) = default;
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME): absolute sleeps do not accumulate the
// drift a relative sleep would, and a signal interrupting the sleep resumes the same deadline.
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override;
  void sleep_until(std::int64_t deadline_ns) noexcept override;
};

// Time that passes only when someone sleeps on it or advances it: a loop on it runs as fast as
// it computes, with deadlines met exactly (the offline simulation).
class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(std::int64_t start_ns = 0) noexcept : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void sleep_until(std::int64_t deadline_ns) noexcept override { advance_to(deadline_ns); }
  void advance_to(std::int64_t t) noexcept { now_ = t > now_ ? t : now_; }

 private:
  std::int64_t now_;
};

[[nodiscard]] std::int64_t monotonic_now_ns() noexcept;
[[nodiscard]] std::int64_t realtime_now_ns() noexcept;
// Negative values clamp to zero: a timespec cannot express them and no caller needs them.
[[nodiscard]] timespec to_timespec(std::int64_t ns) noexcept;
[[nodiscard]] std::int64_t to_ns(const timespec& ts) noexcept;

}  // namespace sslbpinn::hal
