// SPDX-License-Identifier: Apache-2.0
// OdriveDrives: CAN Simple frames, heartbeats and estimates, and the closed-loop/idle sequences.
#include "sslbpinn/hal/odrive_drives.hpp"

#include <algorithm>
#include <cinttypes>

#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::hal {

std::string OdriveDrives::validate(const DriveGroupConfig& config) {
  return validate_group(config, MotorProtocol::odrive);
}

Result<OdriveDrives> OdriveDrives::create(CanBus& bus, const DriveGroupConfig& config) {
  if (std::string e = validate(config); !e.empty()) return Error{std::move(e), 0};
  return OdriveDrives(bus, config);
}

std::size_t OdriveDrives::expected_reply_ids(const DriveGroupConfig& c, std::span<canid_t> out) noexcept {
  std::size_t n = 0;
  for (std::size_t j = 0; j < std::min(c.joint_count, kMaxJoints); ++j) {
    for (const std::uint32_t cmd : {odrive::kHeartbeat, odrive::kGetEncoderEstimates}) {
      if (n < out.size()) out[n++] = odrive::make_id(c.joints[j].motor_id, cmd);
    }
  }
  return n;
}

CanFrame OdriveDrives::encode_torque(const JointMapping& m, double tau_motor) noexcept {
  return odrive::encode_set_input_torque(m.motor_id, static_cast<float>(tau_motor));
}

CanFrame OdriveDrives::encode_disable(const JointMapping& m) noexcept {
  return odrive::encode_set_axis_state(m.motor_id, odrive::kAxisStateIdle);
}

OdriveDrives::OdriveDrives(CanBus& bus, const DriveGroupConfig& config) noexcept
    : DriveGroup(bus, config, "node", true) {}

std::uint8_t OdriveDrives::axis_state(std::size_t joint) const noexcept {
  return axis_state_[std::min(joint, kMaxJoints - 1)];
}

CanFrame OdriveDrives::torque_frame(std::size_t j, double tau_motor) const noexcept {
  return encode_torque(config_.joints[j], tau_motor);
}

bool OdriveDrives::claims(const CanFrame& frame) const noexcept {
  return joint_of_motor(odrive::node_of(frame.id())) >= 0;
}

void OdriveDrives::handle(const ReceivedFrame& rx) noexcept {
  const CanFrame& f = rx.frame;
  if (!f.is_classic_data()) {
    ++counters_.malformed;
    return;
  }
  const int found = joint_of_motor(odrive::node_of(f.id()));
  const std::uint32_t cmd = odrive::cmd_of(f.id());
  if (found < 0 || (cmd != odrive::kHeartbeat && cmd != odrive::kGetEncoderEstimates)) {
    ++counters_.wrong_id;
    return;
  }
  const auto j = static_cast<std::size_t>(found);
  const std::uint32_t node = config_.joints[j].motor_id;
  if (cmd == odrive::kHeartbeat) {
    const Decoded<OdriveHeartbeat> d = odrive::decode_heartbeat(f, node);
    if (!d.ok()) {
      ++counters_.malformed;
      return;
    }
    axis_state_[j] = d.value.axis_state;
    feedback_[j].drive_error = d.value.axis_error;
    heartbeat_seen_ |= bit(j);
    // Enabled, the axis stays in the state the enable asked for (closed loop; idle when limp).
    const bool left_state = enabled_ && d.value.axis_state != target_state_;
    if (d.value.axis_error != 0 || left_state) {
      ++counters_.drive_faults;
      if (enabled_ && drive_fault_.ok()) {
        const std::string_view state = odrive::axis_state_name(d.value.axis_state);
        drive_fault_ = ActuatorStatus::failure(ActuatorError::drive_fault, arm_joint(j),
                                               "%s: axis_error 0x%08" PRIX32 ", axis state %u (%.*s) while running",
                                               label(j).c_str(), d.value.axis_error,
                                               static_cast<unsigned>(d.value.axis_state),
                                               static_cast<int>(state.size()), state.data());
      }
    }
    return;
  }
  const Decoded<OdriveEncoderEstimates> d = odrive::decode_encoder_estimates(f, node);
  if (d.error == DecodeError::not_finite) {
    ++counters_.out_of_range;
    return;
  }
  if (!d.ok()) {
    ++counters_.malformed;
    return;
  }
  accept_feedback(j, d.value.position_rad, d.value.velocity_rad_s, tau_motor_[j], rx.rx_time_ns, false);
}

ActuatorStatus OdriveDrives::send_enable() noexcept {
  heartbeat_seen_ = 0;
  want_estimate_ = true;
  const std::size_t n = config_.joint_count;
  std::array<CanFrame, kMaxJoints> frames{};
  const std::span<const CanFrame> all(frames.data(), n);
  for (std::size_t j = 0; j < n; ++j) frames[j] = odrive::encode_clear_errors(config_.joints[j].motor_id);
  if (ActuatorStatus s = send_to_all(all, false); !s.ok()) return s;
  if (limp_) {
    // Idle: no current in the motor, the estimates keep coming.
    target_state_ = odrive::kAxisStateIdle;
    step_ = "Set_Axis_State(idle) for limp";
    for (std::size_t j = 0; j < n; ++j) frames[j] = encode_disable(config_.joints[j]);
    return send_to_all(all, false);
  }
  target_state_ = odrive::kAxisStateClosedLoop;
  step_ = "Set_Axis_State(closed loop)";
  // The mode before the state: an axis entering closed loop runs whatever mode it has saved
  // (position control by default) until Set_Controller_Mode arrives.
  for (std::size_t j = 0; j < n; ++j) {
    frames[j] = odrive::encode_set_controller_mode(config_.joints[j].motor_id, odrive::kControlModeTorque,
                                                   odrive::kInputModePassthrough);
  }
  if (ActuatorStatus s = send_to_all(all, false); !s.ok()) return s;
  for (std::size_t j = 0; j < n; ++j) {
    frames[j] = odrive::encode_set_axis_state(config_.joints[j].motor_id, odrive::kAxisStateClosedLoop);
  }
  return send_to_all(all, false);
}

ActuatorStatus OdriveDrives::send_disable() noexcept {
  heartbeat_seen_ = 0;
  want_estimate_ = false;
  target_state_ = odrive::kAxisStateIdle;
  step_ = "Set_Axis_State(idle)";
  std::array<CanFrame, kMaxJoints> frames{};
  for (std::size_t j = 0; j < config_.joint_count; ++j) frames[j] = encode_disable(config_.joints[j]);
  return send_each(std::span(frames.data(), config_.joint_count), false);
}

bool OdriveDrives::confirmed(std::size_t j) const noexcept {
  if ((heartbeat_seen_ & bit(j)) == 0 || axis_state_[j] != target_state_) return false;
  // An enable also needs no error and an estimate: the first tick after it must not run on a state
  // never received.
  return !want_estimate_ || (feedback_[j].drive_error == 0 && (received_now_ & bit(j)) != 0);
}

ActuatorStatus OdriveDrives::unconfirmed(std::size_t j) const noexcept {
  if ((heartbeat_seen_ & bit(j)) == 0) {
    return ActuatorStatus::failure(ActuatorError::no_reply, arm_joint(j),
                                   "%s: no heartbeat after %s before the deadline "
                                   "(heartbeats come every 100 ms by default)",
                                   label(j).c_str(), step_);
  }
  if (want_estimate_ && axis_state_[j] == target_state_ && feedback_[j].drive_error == 0) {
    const std::string_view state = odrive::axis_state_name(target_state_);
    return ActuatorStatus::failure(ActuatorError::no_reply, arm_joint(j),
                                   "%s: in %.*s after %s, but no encoder estimate before the deadline "
                                   "(set encoder_rate_ms, e.g. 1)",
                                   label(j).c_str(), static_cast<int>(state.size()), state.data(), step_);
  }
  return ActuatorStatus::failure(ActuatorError::drive_fault, arm_joint(j),
                                 "%s: after %s the axis reports state %u (want %" PRIu32 ") and axis_error 0x%08" PRIX32,
                                 label(j).c_str(), step_, static_cast<unsigned>(axis_state_[j]), target_state_,
                                 feedback_[j].drive_error);
}

}  // namespace sslbpinn::hal
