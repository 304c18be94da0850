// SPDX-License-Identifier: Apache-2.0
// The allowed values of a numeric configuration key or command-line flag, and how errors state them.
#pragma once

#include <string>

#include "sslbpinn/firmware/config_error.hpp"

namespace sslbpinn::firmware {

// [lo, hi], or (lo, hi] when lo_open; NaN lies in no range.
struct ValueRange {
  double lo, hi;
  bool lo_open = false;
  const char* unit = "";  // "s", "Hz", "N m"; empty for a pure number
  const char* note = "";  // appended in parentheses, e.g. "0 = until SIGINT/SIGTERM"

  [[nodiscard]] constexpr bool contains(double v) const noexcept {
    return (lo_open ? v > lo : v >= lo) && v <= hi;
  }
  // "a number in (0, 1e6] [Hz]", then " (note)" when there is one.
  [[nodiscard]] std::string text() const;
};

// Throws ConfigError(file, key, v, range.text()) unless range.contains(v).
void check_range(const ValueRange& range, double v, const std::string& file, const std::string& key);

// A range bound as people write it: 1e6 rather than 1e+06, 0.9, -1e4.
[[nodiscard]] std::string bound_text(double v);

}  // namespace sslbpinn::firmware
