// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the weights file parser (firmware/src/weights_file.cpp, parse_weights).
//
// Input: four characters giving the expected counts of M, C, F and G (a hex digit each, any
// other byte modulo 16; G = 0: no gravity network), then the file's text, e.g.
// "4320" + "[weights]\nM = [...]".
// Properties: the text either parses or throws ConfigError (see config_error_check.hpp); parsed
// weights have exactly the expected counts and only finite values; format_weights writes them
// so that parse_weights reads back the same doubles, bit for bit.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "config_error_check.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace fw = sslbpinn::firmware;

namespace {

std::size_t count_of(std::uint8_t c) {
  if (c >= '0' && c <= '9') return static_cast<std::size_t>(c - '0');
  if (c >= 'a' && c <= 'f') return static_cast<std::size_t>(c - 'a' + 10);
  return c % 16U;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void check_set(const std::vector<double>& v, std::size_t expected, const char* name) {
  FUZZ_CHECK(v.size() == expected, "%s has %zu values, expected %zu", name, v.size(), expected);
  for (double x : v) FUZZ_CHECK(std::isfinite(x), "%s holds %g", name, x);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const fw::WeightCounts n{count_of(data[0]), count_of(data[1]), count_of(data[2]), count_of(data[3])};
  const std::string_view text(reinterpret_cast<const char*>(data) + 4, size - 4);
  fw::WeightSet w;
  try {
    w = fw::parse_weights(text, sslbpinn::fuzz::kSource, n);
  } catch (const fw::ConfigError& e) {
    sslbpinn::fuzz::check_config_error(e, text);
    return 0;
  }
  check_set(w.M, n.M, "M");
  check_set(w.C, n.C, "C");
  check_set(w.F, n.F, "F");
  check_set(w.G, n.G, "G");

  const std::string written = fw::format_weights(w, "written back\nby the fuzzer");
  fw::WeightSet back;
  try {
    back = fw::parse_weights(written, sslbpinn::fuzz::kSource, n);
  } catch (const fw::ConfigError& e) {
    FUZZ_CHECK(false, "format_weights output does not parse: %s", e.what());
  }
  FUZZ_CHECK(same_bits(back.M, w.M) && same_bits(back.C, w.C) && same_bits(back.F, w.F) && same_bits(back.G, w.G),
             "weights changed on the way through format_weights");
  return 0;
}
