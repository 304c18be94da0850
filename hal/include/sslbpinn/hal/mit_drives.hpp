// SPDX-License-Identifier: Apache-2.0
// MitDrives: the MIT-mode motors (mini-cheetah firmware, CubeMars AK) of one bus (docs/can.md, section 1).
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "sslbpinn/hal/drive_group.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

// write() sends one pure-torque command (kp = kd = 0) per motor; each motor answers every frame
// once, so a read waits for one reply per command sent.
//
// MIT replies carry no sequence number: a reply received before the motor's current command was
// sent answers an earlier one. It is counted (late_replies) and its values become the joint's
// feedback, but it does not make the joint fresh, so a drive a period behind shows as stale.
//
// A non-zero error byte in a DLC-8 reply while enabled is a drive fault; enable() fails on one in
// a reply to enter motor mode.
class MitDrives final : public DriveGroup {
 public:
  // Checks the whole configuration; errors name the joint, the field, the value and the allowed range.
  [[nodiscard]] static Result<MitDrives> create(CanBus& bus, const DriveGroupConfig& config);
  [[nodiscard]] static std::string validate(const DriveGroupConfig& config);
  // The identifiers the motors answer on, for the bus filter: the host ID. Returns how many were written.
  [[nodiscard]] static std::size_t expected_reply_ids(const DriveGroupConfig& config, std::span<canid_t> out) noexcept;

  // The frames MitDrives sends: the pure-torque command of write() (tau_motor finite and within
  // the limits), and the disable (exit motor mode).
  [[nodiscard]] static CanFrame encode_torque(const JointMapping& m, double tau_motor) noexcept;
  [[nodiscard]] static CanFrame encode_disable(const JointMapping& m) noexcept;

  [[nodiscard]] std::string_view name() const noexcept override { return "mit"; }

 private:
  MitDrives(CanBus& bus, const DriveGroupConfig& config) noexcept;

  [[nodiscard]] CanFrame torque_frame(std::size_t j, double tau_motor) const noexcept override;
  [[nodiscard]] bool claims(const CanFrame& frame) const noexcept override;
  void handle(const ReceivedFrame& rx) noexcept override;
  ActuatorStatus send_enable() noexcept override;
  ActuatorStatus send_disable() noexcept override;
  [[nodiscard]] bool confirmed(std::size_t j) const noexcept override;
  [[nodiscard]] ActuatorStatus unconfirmed(std::size_t j) const noexcept override;
  [[nodiscard]] ActuatorStatus check_enabled() const noexcept override;

  const char* step_{""};  // the request being confirmed, for messages
};

}  // namespace sslbpinn::hal
