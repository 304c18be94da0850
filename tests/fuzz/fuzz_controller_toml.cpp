// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the controller configuration parser (firmware/src/controller_toml.cpp,
// parse_config), as sslbpinn-sim --config reads it.
//
// Properties: any text either parses or throws ConfigError naming the file, the value and what is
// allowed (see config_error_check.hpp); a parsed configuration passes validate() again.
#include <cstdint>
#include <string_view>

#include "config_error_check.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"

namespace fw = sslbpinn::firmware;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fw::RuntimeConfig c;
  try {
    c = fw::parse_config(text, sslbpinn::fuzz::kSource);
  } catch (const fw::ConfigError& e) {
    sslbpinn::fuzz::check_config_error(e, text);
    return 0;
  }
  try {
    fw::validate(c, sslbpinn::fuzz::kSource);
  } catch (const fw::ConfigError& e) {
    FUZZ_CHECK(false, "a parsed configuration does not validate: %s", e.what());
  }
  return 0;
}
