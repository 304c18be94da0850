// SPDX-License-Identifier: Apache-2.0
// The --seeds argument: "N" (seeds 0..N-1), "a-b" (inclusive range) or a list "0,3,7-9".
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace sslbpinn::simapp {

// Throws std::invalid_argument naming the text and what is allowed. A single seed k is "k-k".
[[nodiscard]] std::vector<std::uint64_t> parse_seeds(std::string_view text);

// Compact text of a seed list ("0-9", "1,4,7", one seed k as "k-k") that parse_seeds reads back
// as the same list.
[[nodiscard]] std::string format_seeds(const std::vector<std::uint64_t>& seeds);

}  // namespace sslbpinn::simapp
