// SPDX-License-Identifier: Apache-2.0
// MitMotorEmulator: a MIT-mode drive as seen from the bus: one reply per frame, modes, zeroing, watchdog.
#pragma once

#include <cstdint>

#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/hal/mit_codec.hpp"

namespace sslbpinn::sim {

// Rotor state on the drive's side of any external gearing (rad, rad/s, N m), as the plant knows
// it. Shared by the MIT and ODrive emulators.
struct MotorState {
  double position{0.0};
  double velocity{0.0};
  double torque{0.0};  // the torque actually produced, reported back in MIT replies
};

struct MitEmulatorConfig {
  std::uint8_t motor_id{1};
  canid_t host_id{0};
  hal::MitLimits limits{hal::kAk80_9Limits};
  // CAN_TIMEOUT: drive control cycles without a frame after which the command is zeroed (0 = off).
  std::uint32_t watchdog_cycles{25};
  bool reply_dlc8{false};  // CubeMars drives append temperature and error code
};

// A pure object: the caller moves frames and time. Per received frame the drive (reference
// firmware) acts on it and answers once with the state it measured before the frame took effect.
// Commands outside motor mode are answered but not applied; frames for this ID with a DLC other
// than 8 are ignored without a reply (the drive would misread them) and counted.
class MitMotorEmulator {
 public:
  explicit MitMotorEmulator(const MitEmulatorConfig& config) noexcept : config_(config) {}

  // Returns true and writes `reply` when `rx` is addressed to this motor.
  bool on_frame(const hal::CanFrame& rx, const MotorState& state, hal::CanFrame& reply) noexcept;
  // One drive control cycle has passed: advances the watchdog.
  void step() noexcept;
  // The torque the drive applies now: kp (p_des - p) + kd (v_des - v) + t_ff with p measured from
  // the drive's zero, clamped to [t_min, t_max]; 0 outside motor mode.
  [[nodiscard]] double torque(const MotorState& state) const noexcept;

  [[nodiscard]] bool motor_mode() const noexcept { return motor_mode_; }
  [[nodiscard]] bool watchdog_expired() const noexcept { return watchdog_expired_; }
  [[nodiscard]] double zero_offset() const noexcept { return zero_offset_; }  // rotor rad at the last zero
  [[nodiscard]] const hal::MitCommand& command() const noexcept { return command_; }
  [[nodiscard]] std::uint64_t frames_received() const noexcept { return frames_; }
  [[nodiscard]] std::uint64_t frames_ignored() const noexcept { return ignored_; }
  [[nodiscard]] const MitEmulatorConfig& config() const noexcept { return config_; }

  void set_error_code(std::uint8_t code) noexcept { error_code_ = code; }
  [[nodiscard]] std::uint8_t error_code() const noexcept { return error_code_; }
  void set_temperature_raw(std::uint8_t t) noexcept { temperature_raw_ = t; }

 private:
  MitEmulatorConfig config_;
  bool motor_mode_{false};
  bool watchdog_expired_{false};
  double zero_offset_{0.0};
  hal::MitCommand command_{};
  std::uint32_t cycles_since_frame_{0};
  std::uint64_t frames_{0};
  std::uint64_t ignored_{0};
  std::uint8_t error_code_{0};
  std::uint8_t temperature_raw_{0};
};

}  // namespace sslbpinn::sim
