// SPDX-License-Identifier: Apache-2.0
// OdriveDrives: the ODrive axes (CAN Simple, firmware 0.6) of one bus (docs/can.md, section 2).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "sslbpinn/hal/drive_group.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

// write() sends one Set_Input_Torque per axis; axes stream Get_Encoder_Estimates cyclically
// (encoder_rate_ms = 1 for 1 kHz), so a read waits for one estimate per axis, and heartbeats update
// the drive state. Feedback torque is the last commanded torque (Get_Torques is not streamed).
//
// A heartbeat with axis_error != 0, or a state other than closed loop, while enabled is a drive fault.
class OdriveDrives final : public DriveGroup {
 public:
  // Checks the whole configuration; errors name the joint, the field, the value and the allowed range.
  [[nodiscard]] static Result<OdriveDrives> create(CanBus& bus, const DriveGroupConfig& config);
  [[nodiscard]] static std::string validate(const DriveGroupConfig& config);
  // The identifiers the axes send on, for the bus filter: heartbeat and encoder estimates per axis.
  // Returns how many were written.
  [[nodiscard]] static std::size_t expected_reply_ids(const DriveGroupConfig& config, std::span<canid_t> out) noexcept;

  // The frames OdriveDrives sends: Set_Input_Torque of write(), and the disable (Set_Axis_State(idle)).
  [[nodiscard]] static CanFrame encode_torque(const JointMapping& m, double tau_motor) noexcept;
  [[nodiscard]] static CanFrame encode_disable(const JointMapping& m) noexcept;

  [[nodiscard]] std::string_view name() const noexcept override { return "odrive"; }
  // The last heartbeat's axis state of joint j (0 before the first heartbeat).
  [[nodiscard]] std::uint8_t axis_state(std::size_t joint) const noexcept;

 private:
  OdriveDrives(CanBus& bus, const DriveGroupConfig& config) noexcept;

  [[nodiscard]] CanFrame torque_frame(std::size_t j, double tau_motor) const noexcept override;
  [[nodiscard]] bool claims(const CanFrame& frame) const noexcept override;
  void handle(const ReceivedFrame& rx) noexcept override;
  ActuatorStatus send_enable() noexcept override;
  ActuatorStatus send_disable() noexcept override;
  [[nodiscard]] bool confirmed(std::size_t j) const noexcept override;
  [[nodiscard]] ActuatorStatus unconfirmed(std::size_t j) const noexcept override;

  std::array<std::uint8_t, kMaxJoints> axis_state_{};
  std::uint32_t heartbeat_seen_{0};  // joints with a heartbeat since the last enable/disable request
  std::uint32_t target_state_{0};    // the axis state the pending request asks for (and, enabled, keeps)
  bool want_estimate_{false};        // the request confirms only with an encoder estimate (enables)
  const char* step_{""};             // that request, for messages
};

}  // namespace sslbpinn::hal
