// SPDX-License-Identifier: Apache-2.0
// CLI11 validators of sslbpinn-fw's and sslbpinn-sim's flags: they run on the text before CLI11
// converts it, so a bad value ("nan", "-1", "abc", "") stops with exit code 2 and a message
// "--flag: <value>; allowed: <range>" naming the same range as the configuration key.
#pragma once

#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

#include "sslbpinn/firmware/value_range.hpp"

namespace sslbpinn::firmware::cli {

inline std::string shown(const std::string& s) { return s.empty() ? std::string("\"\"") : s; }

// A number (as strtod reads it, the whole text) in `range`.
inline CLI::Validator number_in(const ValueRange& range) {
  return CLI::Validator(
      [range](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (!s.empty() && end == s.c_str() + s.size() && range.contains(v)) return {};
        return shown(s) + "; allowed: " + range.text();
      },
      range.text());
}

// A decimal integer in [lo, hi]: no fraction, no exponent, no wrap-around of negative values.
inline CLI::Validator integer_in(std::int64_t lo, std::int64_t hi) {
  const std::string allowed = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, allowed](std::string& s) -> std::string {
        std::int64_t v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (!s.empty() && r.ec == std::errc{} && r.ptr == s.data() + s.size() && v >= lo && v <= hi) return {};
        return shown(s) + "; allowed: " + allowed;
      },
      allowed);
}

// A non-empty path (an empty one is a mistake, not "no file").
inline CLI::Validator path() {
  return CLI::Validator(
      [](std::string& s) -> std::string { return s.empty() ? "\"\"; allowed: a file path" : std::string(); },
      "PATH");
}

}  // namespace sslbpinn::firmware::cli
