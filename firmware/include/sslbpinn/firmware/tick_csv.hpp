// SPDX-License-Identifier: Apache-2.0
// The per-tick CSV of sslbpinn-fw (telemetry.csv) and sslbpinn-sim (--csv): one set of columns,
// one row format.
//
// Columns: t; per joint (named after the joint) q_, qd_, q_d_, e_, r_, tau_; theta_M theta_C
// theta_F (theta_G with gravity_net); the norms e and tau; with the simulated arm the metrics at
// its true state e_true ftilde ftilde_avg ftilde_des M C F (run_metrics.hpp); Etilde skew; approach
// (1 while the set-point is in an approach to the trajectory's start, else 0).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"

namespace sslbpinn::firmware {

struct CsvLayout {
  std::vector<std::string> joint_names;
  bool gravity_net = false;
  bool truth = false;  // the simulated arm's metrics
};

[[nodiscard]] std::vector<std::string> csv_columns(const CsvLayout& layout);
// The header line (with '\n').
[[nodiscard]] std::string csv_header(const CsvLayout& layout);
// One row (with '\n') into buf; returns its length (0 if it did not fit). Never allocates.
std::size_t format_csv_row(const TickRecord& r, const CsvLayout& layout, char* buf, std::size_t size) noexcept;
inline constexpr std::size_t kMaxCsvRowBytes = 4096;

}  // namespace sslbpinn::firmware
