// SPDX-License-Identifier: Apache-2.0
// Latency histograms, percentiles and the stats JSON (see loop_stats.hpp).
#include "sslbpinn/firmware/loop_stats.hpp"

#include <cmath>
#include <cstdio>
#include <string_view>

#include <nlohmann/json.hpp>

#include "sslbpinn/version.hpp"

namespace sslbpinn::firmware {
namespace {

template <typename Bins>
double percentile_of(const Bins& bins, std::uint64_t total, double q) noexcept {
  if (total == 0) return 0.0;
  const double need = q * static_cast<double>(total);
  std::uint64_t acc = 0;
  for (std::size_t i = 0; i < LatencyHistogram::kBins; ++i) {
    acc += bins(i);
    if (static_cast<double>(acc) >= need) return static_cast<double>(i);
  }
  return static_cast<double>(LatencyHistogram::kBins - 1);
}

}  // namespace

void LatencyHistogram::record_ns(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  std::size_t b = static_cast<std::size_t>(ns / 1000);
  if (b >= kBins) b = kBins - 1;
  bins_[b].store(bins_[b].load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  if (ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(ns, std::memory_order_relaxed);
}

void LatencyHistogram::reset() noexcept {
  for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
  count_.store(0, std::memory_order_relaxed);
  max_ns_.store(0, std::memory_order_relaxed);
}

double LatencyHistogram::percentile_us(double q) const noexcept {
  return percentile_of([this](std::size_t i) { return bin(i); }, count(), q);
}

Percentiles LatencyHistogram::percentiles() const noexcept {
  return {percentile_us(0.50), percentile_us(0.99), static_cast<double>(max_ns()) / 1000.0, percentile_us(0.999)};
}

Percentiles window_percentiles(const std::array<std::uint64_t, LatencyHistogram::kBins>& now,
                               const std::array<std::uint64_t, LatencyHistogram::kBins>& before) noexcept {
  std::uint64_t total = 0;
  std::size_t top = 0;
  for (std::size_t i = 0; i < LatencyHistogram::kBins; ++i) {
    const std::uint64_t d = now[i] - before[i];
    total += d;
    if (d > 0) top = i;
  }
  const auto bins = [&](std::size_t i) { return now[i] - before[i]; };
  return {percentile_of(bins, total, 0.50), percentile_of(bins, total, 0.99), static_cast<double>(top),
          percentile_of(bins, total, 0.999)};
}

void LoopStats::record_period(std::int64_t interval_ns, std::int64_t period_ns) noexcept {
  const std::int64_t j = interval_ns - period_ns;
  if (jitter_count == 0 || j < jitter_min_ns.load(std::memory_order_relaxed))
    jitter_min_ns.store(j, std::memory_order_relaxed);
  if (jitter_count == 0 || j > jitter_max_ns.load(std::memory_order_relaxed))
    jitter_max_ns.store(j, std::memory_order_relaxed);
  jitter_sum_sq += static_cast<double>(j) * static_cast<double>(j);
  ++jitter_count;
}

double LoopStats::jitter_rms_us() const noexcept {
  return jitter_count == 0 ? 0.0 : std::sqrt(jitter_sum_sq / static_cast<double>(jitter_count)) / 1000.0;
}

std::string stats_json(const LoopStats& s, std::string_view supervisor_state, std::string_view safe_stop_reason,
                       const std::string& extra_members) {
  const auto pct = [](const LatencyHistogram& h) {
    const Percentiles p = h.percentiles();
    return nlohmann::json{{"p50", p.p50}, {"p99", p.p99}, {"p999", p.p999}, {"max", p.max}};
  };
  nlohmann::json j;
  j["version"] = std::string(kVersion);
  j["ticks"] = s.ticks.load();
  j["overruns"] = s.overruns.load();
  j["skipped_periods"] = s.skipped_periods.load();
  j["stale_ticks"] = s.stale_ticks.load();
  j["latency_us"] = pct(s.wakeup);
  j["compute_us"] = pct(s.compute);
  j["jitter_us"] = {{"min", static_cast<double>(s.jitter_min_ns.load()) / 1000.0},
                    {"max", static_cast<double>(s.jitter_max_ns.load()) / 1000.0},
                    {"rms", s.jitter_rms_us()}};
  j["supervisor_state"] = std::string(supervisor_state);
  j["safe_stop_reason"] = std::string(safe_stop_reason);
  if (!extra_members.empty()) j.update(nlohmann::json::parse("{" + extra_members + "}"));
  return j.dump(2) + "\n";
}

std::string stats_text(const LoopStats& s) {
  const Percentiles w = s.wakeup.percentiles(), c = s.compute.percentiles();
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "ticks %llu, overruns %llu (skipped periods %llu)\n"
                "wake-up latency [us]: p50 %.0f  p99 %.0f  max %.1f\n"
                "compute per tick [us]: p50 %.0f  p99 %.0f  max %.1f\n"
                "period jitter [us]: min %.1f  max %.1f  rms %.2f\n",
                static_cast<unsigned long long>(s.ticks.load()), static_cast<unsigned long long>(s.overruns.load()),
                static_cast<unsigned long long>(s.skipped_periods.load()), w.p50, w.p99, w.max, c.p50, c.p99, c.max,
                static_cast<double>(s.jitter_min_ns.load()) / 1000.0,
                static_cast<double>(s.jitter_max_ns.load()) / 1000.0, s.jitter_rms_us());
  return buf;
}

}  // namespace sslbpinn::firmware
