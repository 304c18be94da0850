// SPDX-License-Identifier: Apache-2.0
// OdriveAxisEmulator: one ODrive axis on CAN Simple 0.6: state machine, cyclic heartbeat and encoder estimates, watchdog.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"  // MotorState

namespace sslbpinn::sim {

struct OdriveEmulatorConfig {
  std::uint32_t node_id{0};
  std::int64_t heartbeat_period_ns{100'000'000};  // axis.config.can.heartbeat_rate_ms = 100
  std::int64_t encoder_period_ns{1'000'000};      // encoder_rate_ms = 1 for a 1 kHz loop
  std::int64_t watchdog_timeout_ns{0};            // axis.config.watchdog_timeout; 0 = disabled
  double torque_max{std::numeric_limits<double>::infinity()};  // N m
};

// A pure object: the caller passes frames, the time and the rotor state. Supported: Estop,
// Set_Axis_State (1 idle, 8 closed loop; a closed-loop request with an error pending is refused),
// Set_Controller_Mode, Set_Input_Torque, Clear_Errors, and the RTR form of Get_Encoder_Estimates.
// Torque is applied only in closed loop with control_mode 1 (torque); other modes produce 0.
class OdriveAxisEmulator {
 public:
  static constexpr std::size_t kMaxFramesOut = 2;

  explicit OdriveAxisEmulator(const OdriveEmulatorConfig& config) noexcept : config_(config) {}

  // Handles one frame at now_ns; returns how many frames were written to `out` (only a remote
  // request is answered directly). Frames for other nodes are ignored.
  std::size_t on_frame(const hal::CanFrame& rx, std::int64_t now_ns, const MotorState& state,
                       std::span<hal::CanFrame> out) noexcept;
  // Emits the cyclic messages due at now_ns (a late poll sends one, never a burst) and runs the
  // watchdog. The first poll sends both at once.
  std::size_t poll(std::int64_t now_ns, const MotorState& state, std::span<hal::CanFrame> out) noexcept;

  [[nodiscard]] double torque() const noexcept;  // N m applied now
  [[nodiscard]] std::uint8_t axis_state() const noexcept { return axis_state_; }
  [[nodiscard]] std::uint32_t axis_error() const noexcept { return axis_error_; }
  [[nodiscard]] std::uint32_t control_mode() const noexcept { return control_mode_; }
  [[nodiscard]] std::uint32_t input_mode() const noexcept { return input_mode_; }
  [[nodiscard]] float input_torque() const noexcept { return input_torque_; }
  [[nodiscard]] std::uint64_t frames_received() const noexcept { return frames_; }
  [[nodiscard]] std::uint64_t frames_ignored() const noexcept { return ignored_; }

  // A fault inside the drive: sets the error bits and drops to idle, as the firmware does.
  void raise_error(std::uint32_t error_bits) noexcept;

 private:
  hal::CanFrame encoder_frame(const MotorState& state) const noexcept;

  OdriveEmulatorConfig config_;
  std::uint8_t axis_state_{1};
  std::uint32_t axis_error_{0};
  std::uint32_t control_mode_{3};  // firmware default: position control
  std::uint32_t input_mode_{1};
  float input_torque_{0.0F};
  bool started_{false};
  std::int64_t next_heartbeat_ns_{0};
  std::int64_t next_encoder_ns_{0};
  std::int64_t last_frame_ns_{0};
  std::uint64_t frames_{0};
  std::uint64_t ignored_{0};
};

}  // namespace sslbpinn::sim
