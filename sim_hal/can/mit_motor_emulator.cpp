// SPDX-License-Identifier: Apache-2.0
// MitMotorEmulator: frame handling, reply packing and the drive's torque law.
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"

#include <algorithm>

namespace sslbpinn::sim {

bool MitMotorEmulator::on_frame(const hal::CanFrame& rx, const MotorState& state, hal::CanFrame& reply) noexcept {
  if (!rx.is_classic_data() || rx.id() != config_.motor_id) return false;
  if (rx.raw.len != 8) {
    ++ignored_;
    return false;
  }
  ++frames_;
  // Any frame for this ID feeds the watchdog, as in the reference firmware.
  cycles_since_frame_ = 0;
  watchdog_expired_ = false;

  // The reply carries the state measured before this frame acts (also before a re-zero).
  hal::MitReply r;
  r.motor_id = config_.motor_id;
  r.p = state.position - zero_offset_;
  r.v = state.velocity;
  r.t = state.torque;
  r.has_status = config_.reply_dlc8;
  r.temperature_raw = temperature_raw_;
  r.error_code = error_code_;
  reply = hal::mit::encode_reply(config_.host_id, r, config_.limits, config_.reply_dlc8);

  switch (hal::mit::special_of(rx)) {
    case hal::mit::Special::enter_motor_mode:
      motor_mode_ = true;
      command_ = {};  // entering motor mode starts from a zero command
      break;
    case hal::mit::Special::exit_motor_mode:
      motor_mode_ = false;
      command_ = {};
      break;
    case hal::mit::Special::set_zero:
      zero_offset_ = state.position;
      break;
    case hal::mit::Special::none:
      if (motor_mode_) {
        const hal::Decoded<hal::MitCommand> d = hal::mit::decode_command(rx, config_.motor_id, config_.limits);
        if (d.ok()) command_ = d.value;
      }
      break;
  }
  return true;
}

void MitMotorEmulator::step() noexcept {
  if (config_.watchdog_cycles == 0) return;
  if (cycles_since_frame_ < config_.watchdog_cycles) {
    ++cycles_since_frame_;
    return;
  }
  // CAN_TIMEOUT elapsed: the reference firmware zeroes gains and feed-forward, leaving a limp motor.
  watchdog_expired_ = true;
  command_ = {};
}

double MitMotorEmulator::torque(const MotorState& state) const noexcept {
  if (!motor_mode_) return 0.0;
  const double p = state.position - zero_offset_;
  const double tau = command_.kp * (command_.p - p) + command_.kd * (command_.v - state.velocity) + command_.t;
  return std::clamp(tau, config_.limits.t_min, config_.limits.t_max);
}

}  // namespace sslbpinn::sim
