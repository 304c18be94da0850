// The frames that stop every drive of a MotorDriverConfig, encoded ahead of time so that code that
// cannot run the driver (a crash handler) can still send them with a bare write().
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/hal/motor_driver.hpp"

namespace sslbpinn::hal {

inline constexpr std::size_t kMaxStopFrames = 2 * kMaxJoints;

struct StopFrames {
  std::array<CanFrame, kMaxStopFrames> frames{};
  std::size_t count{0};
  [[nodiscard]] std::span<const CanFrame> view() const noexcept { return {frames.data(), count}; }
};

// Zero torque for every joint, then the disable for every joint, the frames MotorDriver sends for
// the same steps (write() while disabled; disable()): MIT a pure-torque command with t = kp = kd = 0
// then exit motor mode; ODrive Set_Input_Torque(0) then Set_Axis_State(idle). Joints beyond
// kMaxJoints are ignored; the config is assumed valid (MotorDriver::validate).
[[nodiscard]] StopFrames encode_stop_frames(const MotorDriverConfig& config) noexcept;

}  // namespace sslbpinn::hal
