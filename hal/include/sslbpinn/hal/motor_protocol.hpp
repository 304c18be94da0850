// SPDX-License-Identifier: Apache-2.0
// The drive protocols hal speaks on CAN (docs/can.md, sections 1 and 2).
#pragma once

#include <cstdint>

namespace sslbpinn::hal {

// MIT mode (mini-cheetah firmware, CubeMars AK) or ODrive CAN Simple (firmware 0.6).
enum class MotorProtocol : std::uint8_t { mit, odrive };

}  // namespace sslbpinn::hal
