// SPDX-License-Identifier: Apache-2.0
// The frames that stop every drive on one bus of a CanArmConfig, encoded ahead of time so that code
// that cannot run the arm (a crash handler) can still send them with a bare write() per bus.
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/can_frame.hpp"

namespace sslbpinn::hal {

inline constexpr std::size_t kMaxStopFrames = 2 * kMaxJoints;

struct StopFrames {
  std::array<CanFrame, kMaxStopFrames> frames{};
  std::size_t count{0};
  [[nodiscard]] std::span<const CanFrame> view() const noexcept { return {frames.data(), count}; }
};

// Zero torque for every joint on bus `bus`, then the disable for every one of them: the frames
// CanArm sends there for the same steps (write() while disabled; disable()), in the same order:
// MIT a pure-torque command with t = kp = kd = 0, then exit motor mode; ODrive Set_Input_Torque(0),
// then Set_Axis_State(idle). Empty for a bus the configuration does not have; the configuration is
// assumed valid (CanArm::validate).
[[nodiscard]] StopFrames encode_stop_frames(const CanArmConfig& config, std::size_t bus) noexcept;

}  // namespace sslbpinn::hal
