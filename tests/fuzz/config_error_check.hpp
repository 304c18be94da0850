// SPDX-License-Identifier: Apache-2.0
// The contract of the configuration parsers' errors, shared by the TOML fuzz targets: bad input
// throws ConfigError (any other exception escapes the target and libFuzzer reports it), and the
// error names the file, says what was found and what is allowed. A syntax error is reported only
// for text that is not TOML: a document toml++ reads fails on a key, if at all. (The key may be
// empty: TOML allows the quoted key "".)
#pragma once

#include <string_view>

#include <toml++/toml.h>

#include "fuzz_check.hpp"
#include "sslbpinn/firmware/config_error.hpp"

namespace sslbpinn::fuzz {

inline constexpr const char* kSource = "fuzz.toml";

inline void check_config_error(const firmware::ConfigError& e, std::string_view text) {
  FUZZ_CHECK(e.file() == kSource, "error names file '%s'", e.file().c_str());
  FUZZ_CHECK(!e.value().empty() && !e.allowed().empty(), "incomplete error: %s", e.what());
  if (std::string_view(e.value()).starts_with("syntax error")) {
    bool is_toml = true;
    try {
      (void)toml::parse(text, std::string_view(kSource));
    } catch (const toml::parse_error&) {
      is_toml = false;
    }
    FUZZ_CHECK(!is_toml, "valid TOML refused without a key: %s", e.what());
  }
}

}  // namespace sslbpinn::fuzz
