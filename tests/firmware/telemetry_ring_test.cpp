// SPDX-License-Identifier: Apache-2.0
// The SPSC telemetry ring: wraparound, drop counting when full, and a producer/consumer thread pair.
#include "sslbpinn/firmware/telemetry_ring.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

namespace fw = sslbpinn::firmware;

namespace {
struct Rec {
  std::uint64_t seq;
  double payload[3];
};
}  // namespace

TEST(TelemetryRing, WrapsAround) {
  fw::TelemetryRing<Rec, 4> ring;
  Rec out{};
  std::uint64_t next = 0;
  for (std::uint64_t i = 0; i < 50; ++i) {
    ASSERT_TRUE(ring.push(Rec{i, {double(i), 0.0, 0.0}}));
    if (i % 3 == 2) {  // drain in bursts so the indices cross the capacity many times
      while (ring.pop(out)) {
        EXPECT_EQ(out.seq, next);
        EXPECT_EQ(out.payload[0], double(next));
        ++next;
      }
    }
  }
  while (ring.pop(out)) EXPECT_EQ(out.seq, next++);
  EXPECT_EQ(next, 50u);
  EXPECT_EQ(ring.dropped(), 0u);
  EXPECT_FALSE(ring.pop(out));
}

TEST(TelemetryRing, FullRingDropsAndCounts) {
  fw::TelemetryRing<Rec, 8> ring;
  for (std::uint64_t i = 0; i < 8; ++i) EXPECT_TRUE(ring.push(Rec{i, {}}));
  EXPECT_EQ(ring.size(), 8u);
  for (std::uint64_t i = 0; i < 5; ++i) EXPECT_FALSE(ring.push(Rec{100 + i, {}}));
  EXPECT_EQ(ring.dropped(), 5u);
  Rec out{};
  ASSERT_TRUE(ring.pop(out));
  EXPECT_EQ(out.seq, 0u);  // the oldest records are kept, the new ones dropped
  EXPECT_TRUE(ring.push(Rec{200, {}}));
  std::uint64_t last = 0;
  while (ring.pop(out)) last = out.seq;
  EXPECT_EQ(last, 200u);
  EXPECT_EQ(ring.dropped(), 5u);
}

TEST(TelemetryRing, OneProducerOneConsumer) {
  constexpr std::uint64_t kCount = 20000;
  static fw::TelemetryRing<Rec, 256> ring;  // static: 8 KB of slots off the test's stack
  std::uint64_t received = 0, expected_next = 0, out_of_order = 0;
  std::thread consumer([&] {
    Rec r{};
    while (expected_next < kCount) {
      if (ring.pop(r)) {
        if (r.seq != expected_next || r.payload[2] != double(r.seq) * 2.0) ++out_of_order;
        expected_next = r.seq + 1;
        ++received;
      } else {
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t accepted = 0;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    // Retry on full so every sequence number arrives (the loop itself never retries).
    while (!ring.push(Rec{i, {0.0, 1.0, double(i) * 2.0}})) std::this_thread::yield();
    ++accepted;
  }
  consumer.join();
  EXPECT_EQ(accepted, kCount);
  EXPECT_EQ(received, kCount);
  EXPECT_EQ(out_of_order, 0u);
}
