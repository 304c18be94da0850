// MotorDriver: JointActuators over a CanBus for MIT-mode motors or ODrive axes (CAN Simple 0.6).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/drive_group.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

struct MotorDriverConfig {
  MotorProtocol protocol{MotorProtocol::mit};
  std::size_t joint_count{0};
  std::array<JointMapping, kMaxJoints> joints{};
  canid_t mit_host_id{0};  // MIT replies go to this ID
  // write() reports tx_queue_stuck once this many calls in a row dropped a frame.
  std::uint32_t max_consecutive_tx_drops{3};
};

// Per-tick use:  read_until(deadline) ; command_torque(tau) ; write().
// MIT: write() sends one pure-torque command (kp = kd = 0) per motor; each motor answers every
// frame once, so read_until waits for one reply per command sent. ODrive: write() sends one
// Set_Input_Torque per axis; axes stream Get_Encoder_Estimates cyclically (encoder_rate_ms = 1
// for 1 kHz), so read_until waits for one estimate per axis, and heartbeats update drive state.
// ODrive feedback torque is the last commanded torque (Get_Torques is not streamed).
// While disabled, write() sends zero torque so feedback keeps flowing and drive watchdogs stay fed.
//
// MIT replies carry no sequence number: a reply received before the motor's current command was
// sent answers an earlier one. It is counted (late_replies) and its values become the joint's
// feedback, but it does not make the joint fresh, so a drive a period behind shows as stale.
//
// Drive faults while enabled (MIT: a non-zero error byte in a DLC-8 reply; ODrive: a heartbeat
// with axis_error != 0 or a state other than closed loop) make read_until return drive_fault,
// naming the joint, the drive and the code, on every read until disable() or the next enable().
// enable() itself fails on them (MIT: an error byte in a reply to enter motor mode).
class MotorDriver final : public JointActuators {
 public:
  // Checks the whole configuration; errors name the field, the value and the allowed range.
  [[nodiscard]] static Result<MotorDriver> create(CanBus& bus, const MotorDriverConfig& config);
  [[nodiscard]] static std::string validate(const MotorDriverConfig& config);

  // The identifiers this configuration receives, for the bus filter. Returns how many were
  // written (MIT: 1, the host ID; ODrive: heartbeat and encoder estimates per axis).
  [[nodiscard]] static std::size_t expected_reply_ids(const MotorDriverConfig& config,
                                                      std::span<canid_t> out) noexcept;
  static constexpr std::size_t kMaxReplyIds = 2 * kMaxJoints;

  [[nodiscard]] std::string_view name() const noexcept override {
    return config_.protocol == MotorProtocol::mit ? "mit" : "odrive";
  }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return config_.joint_count; }
  ActuatorStatus enable(std::int64_t deadline_ns) noexcept override;
  ActuatorStatus disable(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] bool enabled() const noexcept override { return enabled_; }
  ActuatorStatus command_torque(std::span<const double> tau) noexcept override;
  ActuatorStatus write() noexcept override;
  ActuatorStatus read_until(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] const JointFeedback& feedback(std::size_t joint) const noexcept override;
  [[nodiscard]] const ActuatorCounters& counters() const noexcept override { return counters_; }

  // Joints that did not answer in the last read_until (bit j = joint j).
  [[nodiscard]] std::uint32_t stale_mask() const noexcept { return stale_mask_; }
  // Joints whose latest reading is saturated (JointFeedback::saturated; bit j = joint j).
  [[nodiscard]] std::uint32_t saturated_mask() const noexcept;
  // Last ODrive heartbeat state per joint (0 before the first heartbeat; MIT: always 0).
  [[nodiscard]] std::uint8_t odrive_axis_state(std::size_t joint) const noexcept;
  [[nodiscard]] const MotorDriverConfig& config() const noexcept { return config_; }

 private:
  MotorDriver(CanBus& bus, const MotorDriverConfig& config) noexcept;

  enum class Confirm : std::uint8_t { reply, closed_loop, idle };
  ActuatorStatus send_to_all(const CanFrame* frames_per_joint, std::size_t frames_per_joint_count,
                             bool expect_reply) noexcept;
  ActuatorStatus send_one(std::size_t joint, const CanFrame& frame) noexcept;
  ActuatorStatus wait_confirm(Confirm what, std::int64_t deadline_ns, const char* step) noexcept;
  void drain() noexcept;
  void handle(const ReceivedFrame& rx) noexcept;
  void handle_mit(const ReceivedFrame& rx) noexcept;
  void handle_odrive(const ReceivedFrame& rx) noexcept;
  int joint_of_motor(std::uint32_t motor_id) const noexcept;
  void store_feedback(std::size_t joint, double motor_p, double motor_v, double motor_t, std::int64_t rx_time_ns,
                      bool saturated) noexcept;
  void accept_feedback(std::size_t joint, double motor_p, double motor_v, double motor_t, std::int64_t rx_time_ns,
                       bool saturated) noexcept;
  bool confirmed(Confirm what, std::size_t joint) const noexcept;

  CanBus* bus_;
  MotorDriverConfig config_;
  bool enabled_{false};
  std::array<double, kMaxJoints> tau_motor_{};  // next command, motor side, already limited
  std::array<JointFeedback, kMaxJoints> feedback_{};
  std::array<std::uint8_t, kMaxJoints> axis_state_{};
  std::uint32_t awaiting_{0};         // joints whose reply this read still expects
  std::uint32_t received_now_{0};     // joints with feedback since the previous read
  std::uint32_t received_in_read_{0}; // joints with feedback within the current read (duplicates)
  bool reading_{false};               // inside read_until
  std::uint32_t stale_mask_{0};
  std::uint32_t heartbeat_seen_{0};   // ODrive joints with a heartbeat since the last enable/disable
  std::uint32_t consecutive_tx_drops_{0};
  std::array<std::int64_t, kMaxJoints> sent_ns_{};  // MIT: when the last frame to each motor went out
  ActuatorStatus drive_fault_{};      // the first drive fault while enabled; cleared by enable/disable
  ActuatorCounters counters_{};
  std::array<ReceivedFrame, 16> rx_buf_{};
};

}  // namespace sslbpinn::hal
