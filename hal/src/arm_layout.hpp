// SPDX-License-Identifier: Apache-2.0
// How a CanArmConfig splits into drive groups: shared by CanArm and the stop frames, so the crash
// handler's frames go out in the order the arm itself sends them.
#pragma once

#include <array>
#include <cstddef>

#include "sslbpinn/hal/can_arm.hpp"

namespace sslbpinn::hal::detail {

struct GroupLayout {
  std::size_t bus{0};
  MotorProtocol protocol{MotorProtocol::mit};
  std::size_t count{0};
  std::array<std::size_t, kMaxJoints> joints{};  // arm indices, ascending
};

struct ArmLayout {
  std::size_t count{0};
  std::array<GroupLayout, kMaxJoints> groups{};  // at most one group per joint
};

// One group per bus and protocol, in the order of their first joint. Joints beyond kMaxJoints and
// buses beyond the configuration's are left out; the configuration is otherwise assumed valid.
[[nodiscard]] ArmLayout arm_layout(const CanArmConfig& config) noexcept;
// A group's configuration: its joints' mappings, arm indices and names, its bus's host ID, and the
// bus's name when the arm has several buses.
[[nodiscard]] DriveGroupConfig group_config(const CanArmConfig& config, const GroupLayout& group) noexcept;

}  // namespace sslbpinn::hal::detail
