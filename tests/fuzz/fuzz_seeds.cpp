// SPDX-License-Identifier: Apache-2.0
// Fuzz target: sslbpinn-sim's --seeds parser (firmware/sim/seeds.cpp).
//
// Properties: any text either parses or throws std::invalid_argument quoting the argument (any
// other exception escapes and libFuzzer reports it); a parsed list has 1 to 100000 seeds, none
// twice, and format_seeds writes it so that parse_seeds reads back the same list.
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "seeds.hpp"

namespace simapp = sslbpinn::simapp;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::uint64_t> seeds;
  try {
    seeds = simapp::parse_seeds(text);
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(std::string_view(e.what()).starts_with("--seeds \""), "error '%s'", e.what());
    return 0;
  }
  FUZZ_CHECK(!seeds.empty() && seeds.size() <= 100000, "%zu seeds", seeds.size());
  std::vector<std::uint64_t> sorted = seeds;
  std::sort(sorted.begin(), sorted.end());
  FUZZ_CHECK(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end(), "a seed appears twice");

  const std::string written = simapp::format_seeds(seeds);
  std::vector<std::uint64_t> back;
  try {
    back = simapp::parse_seeds(written);
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(false, "format_seeds wrote '%s', which does not parse: %s", written.c_str(), e.what());
  }
  FUZZ_CHECK(back == seeds, "format_seeds wrote '%s', which reads back as %zu other seeds", written.c_str(),
             back.size());
  return 0;
}
