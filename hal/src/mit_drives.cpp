// SPDX-License-Identifier: Apache-2.0
// MitDrives: MIT-mode frames, replies and the enter/exit motor mode sequences.
#include "sslbpinn/hal/mit_drives.hpp"

#include <array>
#include <cinttypes>

namespace sslbpinn::hal {

std::string MitDrives::validate(const DriveGroupConfig& config) {
  return validate_group(config, MotorProtocol::mit);
}

Result<MitDrives> MitDrives::create(CanBus& bus, const DriveGroupConfig& config) {
  if (std::string e = validate(config); !e.empty()) return Error{std::move(e), 0};
  return MitDrives(bus, config);
}

std::size_t MitDrives::expected_reply_ids(const DriveGroupConfig& config, std::span<canid_t> out) noexcept {
  if (out.empty()) return 0;
  out[0] = config.mit_host_id;
  return 1;
}

CanFrame MitDrives::encode_torque(const JointMapping& m, double tau_motor) noexcept {
  CanFrame frame;
  // Finite and already within the limits: encode cannot fail here.
  (void)mit::encode_command(m.motor_id, MitCommand{0.0, 0.0, 0.0, 0.0, tau_motor}, m.mit_limits, frame);
  return frame;
}

CanFrame MitDrives::encode_disable(const JointMapping& m) noexcept {
  return mit::make_special(m.motor_id, mit::Special::exit_motor_mode);
}

MitDrives::MitDrives(CanBus& bus, const DriveGroupConfig& config) noexcept
    : DriveGroup(bus, config, "motor id", false) {
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    limit_command(j, config_.joints[j].mit_limits.t_min, config_.joints[j].mit_limits.t_max);
  }
}

CanFrame MitDrives::torque_frame(std::size_t j, double tau_motor) const noexcept {
  return encode_torque(config_.joints[j], tau_motor);
}

bool MitDrives::claims(const CanFrame& frame) const noexcept { return frame.id() == config_.mit_host_id; }

void MitDrives::handle(const ReceivedFrame& rx) noexcept {
  const CanFrame& f = rx.frame;
  if (!f.is_classic_data()) {
    ++counters_.malformed;
    return;
  }
  if (f.id() != config_.mit_host_id) {
    ++counters_.wrong_id;
    return;
  }
  if (f.raw.len != 6 && f.raw.len != 8) {
    ++counters_.malformed;
    return;
  }
  const int found = joint_of_motor(f.raw.data[0]);
  if (found < 0) {
    ++counters_.unknown_motor;
    return;
  }
  const auto j = static_cast<std::size_t>(found);
  const JointMapping& m = config_.joints[j];
  const Decoded<MitReply> d =
      mit::decode_reply(f, config_.mit_host_id, static_cast<std::uint8_t>(m.motor_id), m.mit_limits);
  if (!d.ok()) {
    ++counters_.malformed;
    return;
  }
  if (d.value.has_status) {
    if (d.value.error_code != 0) ++counters_.drive_faults;
    feedback_[j].drive_error = d.value.error_code;
    if (d.value.error_code != 0 && enabled_ && drive_fault_.ok()) {
      drive_fault_ = ActuatorStatus::failure(ActuatorError::drive_fault, arm_joint(j),
                                             "%s: drive reports error code 0x%02X", label(j).c_str(),
                                             static_cast<unsigned>(d.value.error_code));
    }
  }
  const bool saturated = d.value.p_saturated || d.value.v_saturated;
  // One reply per frame and no sequence number: a reply stamped before the motor's latest frame
  // went out answers an earlier one. Taking it as the answer would hide a drive a period behind.
  if (rx.rx_time_ns > 0 && rx.rx_time_ns <= sent_ns_[j]) {
    ++counters_.late_replies;
    store_feedback(j, d.value.p, d.value.v, d.value.t, rx.rx_time_ns, saturated);
    return;
  }
  accept_feedback(j, d.value.p, d.value.v, d.value.t, rx.rx_time_ns, saturated);
}

ActuatorStatus MitDrives::send_enable() noexcept {
  step_ = "enter motor mode";
  std::array<CanFrame, kMaxJoints> frames{};
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    frames[j] = mit::make_special(config_.joints[j].motor_id, mit::Special::enter_motor_mode);
    feedback_[j].drive_error = 0;  // what the replies to this request report
  }
  return send_to_all(std::span(frames.data(), config_.joint_count), true);
}

ActuatorStatus MitDrives::send_disable() noexcept {
  step_ = "exit motor mode";
  std::array<CanFrame, kMaxJoints> frames{};
  for (std::size_t j = 0; j < config_.joint_count; ++j) frames[j] = encode_disable(config_.joints[j]);
  return send_each(std::span(frames.data(), config_.joint_count), true);
}

bool MitDrives::confirmed(std::size_t j) const noexcept { return (awaiting_ & bit(j)) == 0; }

ActuatorStatus MitDrives::unconfirmed(std::size_t j) const noexcept {
  return ActuatorStatus::failure(ActuatorError::no_reply, arm_joint(j), "%s: no reply to %s before the deadline",
                                 label(j).c_str(), step_);
}

ActuatorStatus MitDrives::check_enabled() const noexcept {
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (feedback_[j].drive_error != 0) {
      return ActuatorStatus::failure(ActuatorError::drive_fault, arm_joint(j),
                                     "%s: drive reports error code 0x%02" PRIX32 " in its reply to enter motor mode",
                                     label(j).c_str(), feedback_[j].drive_error);
    }
  }
  return ActuatorStatus::success();
}

}  // namespace sslbpinn::hal
