// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the sslbpinn-fw configuration parser (firmware/src/fw_config.cpp,
// parse_fw_config).
//
// Properties: any text either parses or throws ConfigError naming the file, the value and what is
// allowed (see config_error_check.hpp); a parsed configuration passes validate() again, its MIT
// ranges pass validate_mit_limits, and on a CAN bus its CanArm configuration is valid.
#include <cstdint>
#include <string_view>

#include "config_error_check.hpp"
#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/can_arm.hpp"

namespace fw = sslbpinn::firmware;
namespace hal = sslbpinn::hal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fw::FwConfig c;
  try {
    c = fw::parse_fw_config(text, sslbpinn::fuzz::kSource);
  } catch (const fw::ConfigError& e) {
    sslbpinn::fuzz::check_config_error(e, text);
    return 0;
  }
  try {
    fw::validate(c, sslbpinn::fuzz::kSource);
  } catch (const fw::ConfigError& e) {
    FUZZ_CHECK(false, "a parsed configuration does not validate: %s", e.what());
  }
  for (const fw::JointConfig& j : c.joints) {
    const std::string e = hal::validate_mit_limits(j.limits);
    FUZZ_CHECK(e.empty(), "joint %s: %s", j.name.c_str(), e.c_str());
  }
  if (!c.bus.is_sim()) {
    const std::string e = hal::CanArm::validate(fw::can_arm_config(c));
    FUZZ_CHECK(e.empty(), "bus %s: %s", c.bus.interface.c_str(), e.c_str());
  }
  return 0;
}
