// SPDX-License-Identifier: Apache-2.0
// Loop timing statistics: latency histograms in 1 us bins (as cyclictest keeps them) and period jitter.
//
// One thread records (the real-time loop); any thread may read a consistent-enough snapshot while
// it runs: bins are relaxed atomics with a single writer, so recording is a plain load and store.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

namespace sslbpinn::firmware {

struct Percentiles {
  double p50 = 0.0, p99 = 0.0, max = 0.0;  // [us]
  double p999 = 0.0;                       // [us] the 99.9th percentile
};

class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 10000;  // 0 .. 9999 us; longer values land in the last bin

  // Single writer. Negative values count as 0.
  void record_ns(std::int64_t ns) noexcept;
  void reset() noexcept;

  [[nodiscard]] std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_ns_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t bin(std::size_t i) const noexcept { return bins_[i].load(std::memory_order_relaxed); }
  // The smallest bin b (in us) such that at least fraction q of the samples are in bins <= b,
  // as cyclictest's histogram reads; 0 when empty.
  [[nodiscard]] double percentile_us(double q) const noexcept;
  [[nodiscard]] Percentiles percentiles() const noexcept;  // max from the exact maximum

 private:
  std::array<std::atomic<std::uint64_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

// Percentiles of the difference of two bin snapshots (the last second, for the status line).
[[nodiscard]] Percentiles window_percentiles(const std::array<std::uint64_t, LatencyHistogram::kBins>& now,
                                             const std::array<std::uint64_t, LatencyHistogram::kBins>& before) noexcept;

// Everything the loop measures about its own timing.
struct LoopStats {
  LatencyHistogram wakeup;   // actual wake-up minus the deadline
  LatencyHistogram compute;  // wake-up to the end of write()
  std::atomic<std::uint64_t> ticks{0};
  std::atomic<std::uint64_t> overruns{0};       // ticks that ended after the next deadline
  std::atomic<std::uint64_t> skipped_periods{0};  // deadlines given up because of overruns
  // Ticks in running on which some joint had no fresh feedback (each is within the stale budget
  // or ends in a safe stop).
  std::atomic<std::uint64_t> stale_ticks{0};
  // Period jitter: the interval between consecutive wake-ups minus the nominal period.
  std::atomic<std::int64_t> jitter_min_ns{0}, jitter_max_ns{0};
  double jitter_sum_sq = 0.0;  // writer only; read at the end
  std::uint64_t jitter_count = 0;

  void record_period(std::int64_t interval_ns, std::int64_t period_ns) noexcept;
  [[nodiscard]] double jitter_rms_us() const noexcept;
};

// The --stats-json document: ticks, overruns, skipped_periods, stale_ticks, latency_us, compute_us,
// jitter_us, supervisor_state, safe_stop_reason (+ extra key/value pairs already formatted as JSON
// members).
[[nodiscard]] std::string stats_json(const LoopStats& s, std::string_view supervisor_state,
                                     std::string_view safe_stop_reason, const std::string& extra_members = {});
// The summary printed at exit.
[[nodiscard]] std::string stats_text(const LoopStats& s);

}  // namespace sslbpinn::firmware
