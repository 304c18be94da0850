// SPDX-License-Identifier: Apache-2.0
// Loop statistics: histogram percentiles on known data, overflow bin, jitter and the stats JSON keys.
#include "sslbpinn/firmware/loop_stats.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <memory>

#include "sslbpinn/version.hpp"

namespace fw = sslbpinn::firmware;

TEST(LoopStats, PercentilesOfKnownData) {
  auto h = std::make_unique<fw::LatencyHistogram>();
  EXPECT_EQ(h->percentile_us(0.5), 0.0);
  // 1..100 us, one sample each (bin = whole microseconds).
  for (int us = 1; us <= 100; ++us) h->record_ns(us * 1000 + 400);
  EXPECT_EQ(h->count(), 100u);
  EXPECT_EQ(h->percentile_us(0.50), 50.0);
  EXPECT_EQ(h->percentile_us(0.99), 99.0);
  EXPECT_EQ(h->percentile_us(1.0), 100.0);
  const fw::Percentiles p = h->percentiles();
  EXPECT_DOUBLE_EQ(p.max, 100.4);
  h->record_ns(-5);  // counts as 0
  EXPECT_EQ(h->bin(0), 1u);
  h->record_ns(50'000'000);  // 50 ms: the last bin, exact max kept
  EXPECT_EQ(h->bin(fw::LatencyHistogram::kBins - 1), 1u);
  EXPECT_DOUBLE_EQ(h->percentiles().max, 50000.0);
}

TEST(LoopStats, SkewedDistribution) {
  auto h = std::make_unique<fw::LatencyHistogram>();
  for (int i = 0; i < 980; ++i) h->record_ns(3000);
  for (int i = 0; i < 20; ++i) h->record_ns(40000);
  EXPECT_EQ(h->percentile_us(0.50), 3.0);
  EXPECT_EQ(h->percentile_us(0.98), 3.0);
  EXPECT_EQ(h->percentile_us(0.99), 40.0);
  // p99.9: 999 of 1000 samples at or below 40 us, the last one at 900 us.
  h->reset();
  for (int i = 0; i < 990; ++i) h->record_ns(3000);
  for (int i = 0; i < 9; ++i) h->record_ns(40000);
  h->record_ns(900000);
  EXPECT_EQ(h->percentiles().p99, 3.0);
  EXPECT_EQ(h->percentiles().p999, 40.0);
  EXPECT_EQ(h->percentile_us(1.0), 900.0);
}

TEST(LoopStats, WindowPercentiles) {
  auto h = std::make_unique<fw::LatencyHistogram>();
  for (int i = 0; i < 100; ++i) h->record_ns(80000);
  auto before = std::make_unique<std::array<std::uint64_t, fw::LatencyHistogram::kBins>>();
  auto now = std::make_unique<std::array<std::uint64_t, fw::LatencyHistogram::kBins>>();
  for (std::size_t i = 0; i < fw::LatencyHistogram::kBins; ++i) (*before)[i] = h->bin(i);
  for (int i = 0; i < 10; ++i) h->record_ns(i * 1000);
  for (std::size_t i = 0; i < fw::LatencyHistogram::kBins; ++i) (*now)[i] = h->bin(i);
  const fw::Percentiles w = fw::window_percentiles(*now, *before);
  EXPECT_EQ(w.p50, 4.0);
  EXPECT_EQ(w.p99, 9.0);
  EXPECT_EQ(w.max, 9.0);  // the 80 us samples are outside the window
}

TEST(LoopStats, JitterAndJson) {
  auto s = std::make_unique<fw::LoopStats>();
  s->record_period(1'003'000, 1'000'000);
  s->record_period(996'000, 1'000'000);
  EXPECT_EQ(s->jitter_min_ns.load(), -4000);
  EXPECT_EQ(s->jitter_max_ns.load(), 3000);
  EXPECT_NEAR(s->jitter_rms_us(), 3.5355, 1e-3);
  s->ticks = 42;
  s->overruns = 1;
  s->wakeup.record_ns(12000);
  s->compute.record_ns(3000);
  const nlohmann::json j = nlohmann::json::parse(fw::stats_json(*s, "safe-stop", "stale feedback", "\"bus\": \"sim\""));
  EXPECT_EQ(j["ticks"], 42);
  EXPECT_EQ(j["overruns"], 1);
  EXPECT_EQ(j["latency_us"]["p50"], 12.0);
  EXPECT_EQ(j["latency_us"]["p999"], 12.0);
  EXPECT_EQ(j["latency_us"]["max"], 12.0);
  EXPECT_EQ(j["compute_us"]["p99"], 3.0);
  EXPECT_EQ(j["supervisor_state"], "safe-stop");
  EXPECT_EQ(j["safe_stop_reason"], "stale feedback");
  EXPECT_EQ(j["bus"], "sim");
  EXPECT_EQ(j["version"], std::string(sslbpinn::kVersion));
  EXPECT_NE(fw::stats_text(*s).find("ticks 42, overruns 1"), std::string::npos);
}
