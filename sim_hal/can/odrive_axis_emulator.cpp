// SPDX-License-Identifier: Apache-2.0
// OdriveAxisEmulator: CAN Simple command handling, cyclic messages and the axis watchdog.
#include "sslbpinn/sim_hal/odrive_axis_emulator.hpp"

#include <algorithm>

#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::sim {

namespace od = hal::odrive;

hal::CanFrame OdriveAxisEmulator::encoder_frame(const MotorState& state) const noexcept {
  return od::encode_encoder_estimates(config_.node_id, static_cast<float>(state.position / od::kRadPerRev),
                                      static_cast<float>(state.velocity / od::kRadPerRev));
}

void OdriveAxisEmulator::raise_error(std::uint32_t error_bits) noexcept {
  axis_error_ |= error_bits;
  axis_state_ = static_cast<std::uint8_t>(od::kAxisStateIdle);
}

std::size_t OdriveAxisEmulator::on_frame(const hal::CanFrame& rx, std::int64_t now_ns, const MotorState& state,
                                         std::span<hal::CanFrame> out) noexcept {
  if (rx.error() || rx.extended() || rx.fd || od::node_of(rx.id()) != config_.node_id) return 0;
  ++frames_;
  last_frame_ns_ = now_ns;  // any frame addressed to the axis feeds its watchdog
  const std::uint32_t cmd = od::cmd_of(rx.id());
  if (rx.remote()) {
    if (cmd == od::kGetEncoderEstimates && !out.empty()) {
      out[0] = encoder_frame(state);
      return 1;
    }
    ++ignored_;
    return 0;
  }
  const std::uint32_t node = config_.node_id;
  switch (cmd) {
    case od::kEstop:
      raise_error(od::kErrorEstopRequested);
      break;
    case od::kClearErrors:
      axis_error_ = 0;
      break;
    case od::kSetAxisState: {
      const hal::Decoded<std::uint32_t> d = od::decode_set_axis_state(rx, node);
      if (!d.ok()) {
        ++ignored_;
      } else if (d.value == od::kAxisStateIdle) {
        axis_state_ = static_cast<std::uint8_t>(od::kAxisStateIdle);
      } else if (d.value == od::kAxisStateClosedLoop && axis_error_ == 0) {
        axis_state_ = static_cast<std::uint8_t>(od::kAxisStateClosedLoop);
        last_frame_ns_ = now_ns;
      } else {
        ++ignored_;  // refused: error pending, or a state this emulator does not model
      }
      break;
    }
    case od::kSetControllerMode: {
      const hal::Decoded<hal::OdriveControllerMode> d = od::decode_set_controller_mode(rx, node);
      if (d.ok()) {
        control_mode_ = d.value.control_mode;
        input_mode_ = d.value.input_mode;
      } else {
        ++ignored_;
      }
      break;
    }
    case od::kSetInputTorque: {
      const hal::Decoded<float> d = od::decode_set_input_torque(rx, node);
      if (d.ok()) {
        input_torque_ = d.value;
      } else {
        ++ignored_;
      }
      break;
    }
    default:
      ++ignored_;
      break;
  }
  return 0;
}

std::size_t OdriveAxisEmulator::poll(std::int64_t now_ns, const MotorState& state,
                                     std::span<hal::CanFrame> out) noexcept {
  if (!started_) {
    started_ = true;
    next_heartbeat_ns_ = now_ns;
    next_encoder_ns_ = now_ns;
    last_frame_ns_ = now_ns;
  }
  if (config_.watchdog_timeout_ns > 0 && axis_state_ == od::kAxisStateClosedLoop &&
      now_ns - last_frame_ns_ > config_.watchdog_timeout_ns) {
    raise_error(od::kErrorWatchdogTimerExpired);
  }
  std::size_t n = 0;
  if (now_ns >= next_heartbeat_ns_ && n < out.size()) {
    hal::OdriveHeartbeat hb;
    hb.axis_error = axis_error_;
    hb.axis_state = axis_state_;
    out[n++] = od::encode_heartbeat(config_.node_id, hb);
    next_heartbeat_ns_ = now_ns + config_.heartbeat_period_ns;
  }
  if (config_.encoder_period_ns > 0 && now_ns >= next_encoder_ns_ && n < out.size()) {
    out[n++] = encoder_frame(state);
    next_encoder_ns_ = now_ns + config_.encoder_period_ns;
  }
  return n;
}

double OdriveAxisEmulator::torque() const noexcept {
  if (axis_state_ != od::kAxisStateClosedLoop || control_mode_ != od::kControlModeTorque) return 0.0;
  return std::clamp(static_cast<double>(input_torque_), -config_.torque_max, config_.torque_max);
}

}  // namespace sslbpinn::sim
