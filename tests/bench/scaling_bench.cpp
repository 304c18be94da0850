// SPDX-License-Identifier: Apache-2.0
// How the step scales with the arm: N = 1, 2, 3, 6 and 7 joints with the paper's nets (3 hidden
// layers of 7), and hidden widths 7, 16 and 32 at N = 2 and N = 6. Each row times every step of
// a closed loop on an N-link planar arm; the flop estimate counts 2 flops per weight and pass of
// the products and 10 per weight for the vector work.
#include <cstdio>
#include <vector>

#include <catch2/catch.hpp>

#include "scaling_rows.hpp"

using sslbpinn::bench::Row;
using sslbpinn::bench::time_step;

TEST_CASE("step scaling with joints and width", "[scaling]") {
  const std::vector<Row> rows = {time_step<1, 7>(),  time_step<2, 7>(),  time_step<3, 7>(),
                                 time_step<6, 7>(),  time_step<7, 7>(),  time_step<2, 16>(),
                                 time_step<2, 32>(), time_step<6, 16>(), time_step<6, 32>()};
  std::printf("%3s %6s %8s %10s %12s %10s %10s %11s\n", "N", "width", "weights", "~flops", "median [ns]",
              "p99 [ns]", "% of 1 kHz", "% of 10 kHz");
  for (const Row& r : rows)
    std::printf("%3d %6d %8ld %10.0f %12.0f %10.0f %10.3f %11.2f\n", r.n, r.width, r.weights, r.flops, r.median_ns,
                r.p99_ns, r.median_ns / 1e4, r.median_ns / 1e3);
  CHECK(rows.front().median_ns > 0.0);
}
