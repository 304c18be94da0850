// MotorDriver: per-tick torque commands and feedback collection for MIT and ODrive drives.
#include "sslbpinn/hal/motor_driver.hpp"

#include <algorithm>
#include <bit>
#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::hal {

namespace {

std::string field_error(std::size_t j, const char* field, double value, const char* allowed) {
  std::array<char, 192> buf{};
  std::snprintf(buf.data(), buf.size(), "joints[%zu].%s = %g: %s", j, field, value, allowed);
  return buf.data();
}

std::uint32_t bit(std::size_t j) noexcept { return 1U << j; }

}  // namespace

std::string MotorDriver::validate(const MotorDriverConfig& c) {
  if (c.joint_count < 1 || c.joint_count > kMaxJoints) {
    return concat({"joint_count = ", std::to_string(c.joint_count), ": must be 1..", std::to_string(kMaxJoints)});
  }
  if (c.protocol == MotorProtocol::mit && c.mit_host_id > CAN_SFF_MASK) {
    return concat({"mit_host_id = ", std::to_string(c.mit_host_id), ": must be a standard ID 0..2047"});
  }
  for (std::size_t j = 0; j < c.joint_count; ++j) {
    const JointMapping& m = c.joints[j];
    if (m.sign != 1.0 && m.sign != -1.0) return field_error(j, "sign", m.sign, "must be +1 or -1");
    if (!std::isfinite(m.gear_ratio) || !(m.gear_ratio > 0.0)) {
      return field_error(j, "gear_ratio", m.gear_ratio, "must be finite and > 0");
    }
    if (!std::isfinite(m.zero_offset)) return field_error(j, "zero_offset", m.zero_offset, "must be finite");
    if (!(m.torque_max > 0.0)) return field_error(j, "torque_max", m.torque_max, "must be > 0 (inf = none)");
    if (c.protocol == MotorProtocol::mit) {
      if (m.motor_id < 1 || m.motor_id > 255 || m.motor_id == c.mit_host_id) {
        return field_error(j, "motor_id", m.motor_id,
                           "must be 1..255 (the reply names it in one byte) and differ from mit_host_id");
      }
      if (const std::string e = validate_mit_limits(m.mit_limits); !e.empty()) {
        return concat({"joints[", std::to_string(j), "].mit_limits: ", e});
      }
    } else if (m.motor_id > odrive::kMaxNodeId) {
      return field_error(j, "motor_id", m.motor_id, "ODrive node id must be 0..63");
    }
    for (std::size_t k = 0; k < j; ++k) {
      if (c.joints[k].motor_id == m.motor_id) {
        return field_error(j, "motor_id", m.motor_id,
                           concat({"already used by joints[", std::to_string(k), "]"}).c_str());
      }
    }
  }
  return {};
}

Result<MotorDriver> MotorDriver::create(CanBus& bus, const MotorDriverConfig& config) {
  if (std::string e = validate(config); !e.empty()) return Error{std::move(e), 0};
  return MotorDriver(bus, config);
}

std::size_t MotorDriver::expected_reply_ids(const MotorDriverConfig& c, std::span<canid_t> out) noexcept {
  std::size_t n = 0;
  const auto add = [&](canid_t id) {
    if (n < out.size()) out[n++] = id;
  };
  if (c.protocol == MotorProtocol::mit) {
    add(c.mit_host_id);
  } else {
    for (std::size_t j = 0; j < std::min(c.joint_count, kMaxJoints); ++j) {
      add(odrive::make_id(c.joints[j].motor_id, odrive::kHeartbeat));
      add(odrive::make_id(c.joints[j].motor_id, odrive::kGetEncoderEstimates));
    }
  }
  return n;
}

MotorDriver::MotorDriver(CanBus& bus, const MotorDriverConfig& config) noexcept : bus_(&bus), config_(config) {}

const JointFeedback& MotorDriver::feedback(std::size_t joint) const noexcept {
  return feedback_[std::min(joint, kMaxJoints - 1)];
}

std::uint8_t MotorDriver::odrive_axis_state(std::size_t joint) const noexcept {
  return axis_state_[std::min(joint, kMaxJoints - 1)];
}

std::uint32_t MotorDriver::saturated_mask() const noexcept {
  std::uint32_t mask = 0;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (feedback_[j].saturated) mask |= bit(j);
  }
  return mask;
}

int MotorDriver::joint_of_motor(std::uint32_t motor_id) const noexcept {
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (config_.joints[j].motor_id == motor_id) return static_cast<int>(j);
  }
  return -1;
}

ActuatorStatus MotorDriver::command_torque(std::span<const double> tau) noexcept {
  if (tau.size() != config_.joint_count) {
    return ActuatorStatus::failure(ActuatorError::bad_command, -1,
                                   "command has %zu torques, the driver has %zu joints", tau.size(),
                                   config_.joint_count);
  }
  ActuatorStatus status;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    const JointMapping& m = config_.joints[j];
    if (!std::isfinite(tau[j])) {
      // Zero torque is the safe substitute: the drive stays fed and the joint goes limp.
      tau_motor_[j] = 0.0;
      ++counters_.command_not_finite;
      if (status.ok()) {
        status = ActuatorStatus::failure(ActuatorError::bad_command, static_cast<int>(j),
                                         "joint %zu torque = %g is not finite; sending 0", j, tau[j]);
      }
      continue;
    }
    double lo = -m.torque_max;
    double hi = m.torque_max;
    if (config_.protocol == MotorProtocol::mit) {
      lo = std::max(lo, m.mit_limits.t_min);
      hi = std::min(hi, m.mit_limits.t_max);
    }
    const double motor = m.sign * tau[j] / m.gear_ratio;
    const double limited = std::clamp(motor, lo, hi);
    if (limited != motor) ++counters_.command_clamped;
    tau_motor_[j] = limited;
  }
  return status;
}

ActuatorStatus MotorDriver::send_one(std::size_t j, const CanFrame& frame) noexcept {
  // Taken before the send: the answer may arrive before send() returns.
  const std::int64_t now = bus_->now_ns();
  switch (bus_->send(frame)) {
    case SendStatus::ok:
      ++counters_.commands_sent;
      sent_ns_[j] = now;
      return ActuatorStatus::success();
    case SendStatus::queue_full:
      ++counters_.tx_queue_full;
      return ActuatorStatus::failure(ActuatorError::tx_queue_full, static_cast<int>(j),
                                     "joint %zu (id %" PRIu32 "): TX queue full, frame 0x%03X dropped", j,
                                     config_.joints[j].motor_id, frame.id());
    case SendStatus::error:
      break;
  }
  ++counters_.tx_errors;
  return ActuatorStatus::failure(ActuatorError::bus_error, static_cast<int>(j),
                                 "joint %zu (id %" PRIu32 "): the bus refused frame 0x%03X", j,
                                 config_.joints[j].motor_id, frame.id());
}

ActuatorStatus MotorDriver::write() noexcept {
  ++counters_.writes;
  if (bus_->state() == BusState::bus_off) {
    // Queuing now would feed the stale-command backlog that is sent when the bus comes back.
    return ActuatorStatus::failure(ActuatorError::bus_off, -1, "bus-off: no commands sent");
  }
  ActuatorStatus status;
  bool dropped = false;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    const JointMapping& m = config_.joints[j];
    const double tau = enabled_ ? tau_motor_[j] : 0.0;
    CanFrame frame;
    if (config_.protocol == MotorProtocol::mit) {
      // Finite and already within the limits: encode cannot fail here.
      (void)mit::encode_command(m.motor_id, MitCommand{0.0, 0.0, 0.0, 0.0, tau}, m.mit_limits, frame);
    } else {
      frame = odrive::encode_set_input_torque(m.motor_id, static_cast<float>(tau));
    }
    const ActuatorStatus s = send_one(j, frame);
    if (s.ok()) {
      if (config_.protocol == MotorProtocol::mit) awaiting_ |= bit(j);
    } else {
      dropped = dropped || s.error == ActuatorError::tx_queue_full;
      if (status.ok()) status = s;
    }
    // ODrive estimates stream whether or not our frame went out.
    if (config_.protocol == MotorProtocol::odrive) awaiting_ |= bit(j);
  }
  consecutive_tx_drops_ = dropped ? consecutive_tx_drops_ + 1 : 0;
  if (dropped && consecutive_tx_drops_ >= config_.max_consecutive_tx_drops) {
    return ActuatorStatus::failure(ActuatorError::tx_queue_stuck, status.joint,
                                   "TX queue full on %" PRIu32 " writes in a row (limit %" PRIu32
                                   "): the drives are not acknowledging",
                                   consecutive_tx_drops_, config_.max_consecutive_tx_drops);
  }
  return status;
}

void MotorDriver::store_feedback(std::size_t j, double motor_p, double motor_v, double motor_t,
                                 std::int64_t rx_time_ns, bool saturated) noexcept {
  const JointMapping& m = config_.joints[j];
  JointFeedback& fb = feedback_[j];
  fb.position = m.sign * (motor_p - m.zero_offset) / m.gear_ratio;
  fb.velocity = m.sign * motor_v / m.gear_ratio;
  fb.torque = m.sign * motor_t * m.gear_ratio;
  fb.rx_time_ns = rx_time_ns;
  fb.saturated = saturated;
}

void MotorDriver::accept_feedback(std::size_t j, double motor_p, double motor_v, double motor_t,
                                  std::int64_t rx_time_ns, bool saturated) noexcept {
  // A duplicate is a second reply within one read; ODrive estimates streaming in while an enable
  // or disable waits for its confirmation are not.
  if (reading_ && (received_in_read_ & bit(j)) != 0) ++counters_.duplicate_replies;
  received_in_read_ |= bit(j);
  received_now_ |= bit(j);
  awaiting_ &= ~bit(j);
  ++counters_.replies;
  store_feedback(j, motor_p, motor_v, motor_t, rx_time_ns, saturated);
  feedback_[j].fresh = true;
}

void MotorDriver::handle_mit(const ReceivedFrame& rx) noexcept {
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
  const int j = joint_of_motor(f.raw.data[0]);
  if (j < 0) {
    ++counters_.unknown_motor;
    return;
  }
  const auto ju = static_cast<std::size_t>(j);
  const JointMapping& m = config_.joints[ju];
  const Decoded<MitReply> d =
      mit::decode_reply(f, config_.mit_host_id, static_cast<std::uint8_t>(m.motor_id), m.mit_limits);
  if (!d.ok()) {
    ++counters_.malformed;
    return;
  }
  if (d.value.has_status) {
    if (d.value.error_code != 0) ++counters_.drive_faults;
    feedback_[ju].drive_error = d.value.error_code;
    if (d.value.error_code != 0 && enabled_ && drive_fault_.ok()) {
      drive_fault_ = ActuatorStatus::failure(ActuatorError::drive_fault, j,
                                             "joint %zu (motor id %" PRIu32 "): drive reports error code 0x%02X",
                                             ju, m.motor_id, static_cast<unsigned>(d.value.error_code));
    }
  }
  const bool saturated = d.value.p_saturated || d.value.v_saturated;
  // One reply per frame and no sequence number: a reply stamped before the motor's latest frame
  // went out answers an earlier one. Taking it as the answer would hide a drive a period behind.
  if (rx.rx_time_ns > 0 && rx.rx_time_ns <= sent_ns_[ju]) {
    ++counters_.late_replies;
    store_feedback(ju, d.value.p, d.value.v, d.value.t, rx.rx_time_ns, saturated);
    return;
  }
  accept_feedback(ju, d.value.p, d.value.v, d.value.t, rx.rx_time_ns, saturated);
}

void MotorDriver::handle_odrive(const ReceivedFrame& rx) noexcept {
  const CanFrame& f = rx.frame;
  if (!f.is_classic_data()) {
    ++counters_.malformed;
    return;
  }
  const int j = joint_of_motor(odrive::node_of(f.id()));
  const std::uint32_t cmd = odrive::cmd_of(f.id());
  if (j < 0 || (cmd != odrive::kHeartbeat && cmd != odrive::kGetEncoderEstimates)) {
    ++counters_.wrong_id;
    return;
  }
  const auto ju = static_cast<std::size_t>(j);
  const std::uint32_t node = config_.joints[ju].motor_id;
  if (cmd == odrive::kHeartbeat) {
    const Decoded<OdriveHeartbeat> d = odrive::decode_heartbeat(f, node);
    if (!d.ok()) {
      ++counters_.malformed;
      return;
    }
    axis_state_[ju] = d.value.axis_state;
    feedback_[ju].drive_error = d.value.axis_error;
    heartbeat_seen_ |= bit(ju);
    const bool left_closed_loop = enabled_ && d.value.axis_state != odrive::kAxisStateClosedLoop;
    if (d.value.axis_error != 0 || left_closed_loop) {
      ++counters_.drive_faults;
      if (enabled_ && drive_fault_.ok()) {
        drive_fault_ = ActuatorStatus::failure(
            ActuatorError::drive_fault, j,
            "joint %zu (node %" PRIu32 "): axis_error 0x%08" PRIX32 ", axis state %u (%.*s) while running", ju, node,
            d.value.axis_error, static_cast<unsigned>(d.value.axis_state),
            static_cast<int>(odrive::axis_state_name(d.value.axis_state).size()),
            odrive::axis_state_name(d.value.axis_state).data());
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
  accept_feedback(ju, d.value.position_rad, d.value.velocity_rad_s, tau_motor_[ju], rx.rx_time_ns, false);
}

void MotorDriver::handle(const ReceivedFrame& rx) noexcept {
  if (config_.protocol == MotorProtocol::mit) {
    handle_mit(rx);
  } else {
    handle_odrive(rx);
  }
}

void MotorDriver::drain() noexcept {
  // Bounded so a babbling bus cannot hold the tick here; what is left is read next time.
  for (int round = 0; round < 8; ++round) {
    const std::size_t n = bus_->receive(rx_buf_);
    for (std::size_t i = 0; i < n; ++i) handle(rx_buf_[i]);
    if (n < rx_buf_.size()) return;
  }
}

ActuatorStatus MotorDriver::read_until(std::int64_t deadline_ns) noexcept {
  ++counters_.reads;
  const std::uint32_t all = (1U << config_.joint_count) - 1U;
  // received_now_ holds what came in since the previous read: replies taken in by an enable's
  // confirmation count for the first read after it.
  reading_ = true;
  received_in_read_ = 0;
  bool wait_failed = false;
  for (;;) {
    drain();  // everything pending first, so the newest reply is the one kept
    if ((awaiting_ & all) == 0) break;
    const WaitStatus w = bus_->wait_readable_until(deadline_ns);
    if (w == WaitStatus::timeout) break;
    if (w == WaitStatus::error) {
      wait_failed = true;
      break;
    }
  }
  reading_ = false;
  const std::uint32_t missing = awaiting_ & all;
  awaiting_ = 0;
  stale_mask_ = all & ~received_now_;
  for (std::size_t j = 0; j < config_.joint_count; ++j) feedback_[j].fresh = (received_now_ & bit(j)) != 0;
  received_now_ = 0;
  counters_.missing_replies += static_cast<std::uint64_t>(std::popcount(missing));

  if (bus_->state() == BusState::bus_off) {
    return ActuatorStatus::failure(ActuatorError::bus_off, -1, "bus-off while reading feedback");
  }
  if (wait_failed) return ActuatorStatus::failure(ActuatorError::bus_error, -1, "waiting on the bus failed");
  // Ahead of a missing reply: the fault is why the drive may not answer, and the stop needs its code.
  if (!drive_fault_.ok()) return drive_fault_;
  if (missing != 0) {
    const auto j = static_cast<std::size_t>(std::countr_zero(missing));
    const JointFeedback& fb = feedback_[j];
    const std::int64_t age_us = fb.rx_time_ns == 0 ? -1 : (bus_->now_ns() - fb.rx_time_ns) / 1000;
    return ActuatorStatus::failure(ActuatorError::no_reply, static_cast<int>(j),
                                   "joint %zu (id %" PRIu32 "): no reply before the deadline (%d of %zu "
                                   "missing); last feedback %" PRId64 " us old (-1 = never)",
                                   j, config_.joints[j].motor_id, std::popcount(missing),
                                   config_.joint_count, age_us);
  }
  return ActuatorStatus::success();
}

bool MotorDriver::confirmed(Confirm what, std::size_t j) const noexcept {
  switch (what) {
    case Confirm::reply: return (awaiting_ & bit(j)) == 0;
    case Confirm::closed_loop:
      // An estimate too: the first tick after the enable must not run on a state never received.
      return (heartbeat_seen_ & bit(j)) != 0 && axis_state_[j] == odrive::kAxisStateClosedLoop &&
             feedback_[j].drive_error == 0 && (received_now_ & bit(j)) != 0;
    case Confirm::idle:
      return (heartbeat_seen_ & bit(j)) != 0 && axis_state_[j] == odrive::kAxisStateIdle;
  }
  return false;
}

ActuatorStatus MotorDriver::wait_confirm(Confirm what, std::int64_t deadline_ns, const char* step) noexcept {
  received_now_ = 0;
  for (;;) {
    drain();
    bool all = true;
    for (std::size_t j = 0; j < config_.joint_count; ++j) all = all && confirmed(what, j);
    if (all) {
      awaiting_ = 0;
      return ActuatorStatus::success();
    }
    if (bus_->wait_readable_until(deadline_ns) != WaitStatus::readable) break;
  }
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (confirmed(what, j)) continue;
    const std::uint32_t id = config_.joints[j].motor_id;
    awaiting_ = 0;  // only after confirmed() has read it: a late reply is not awaited any more
    if (what == Confirm::reply) {
      return ActuatorStatus::failure(ActuatorError::no_reply, static_cast<int>(j),
                                     "joint %zu (motor id %" PRIu32 "): no reply to %s before the deadline",
                                     j, id, step);
    }
    if ((heartbeat_seen_ & bit(j)) == 0) {
      return ActuatorStatus::failure(ActuatorError::no_reply, static_cast<int>(j),
                                     "joint %zu (node %" PRIu32 "): no heartbeat after %s before the deadline "
                                     "(heartbeats come every 100 ms by default)",
                                     j, id, step);
    }
    if (what == Confirm::closed_loop && axis_state_[j] == odrive::kAxisStateClosedLoop &&
        feedback_[j].drive_error == 0) {
      return ActuatorStatus::failure(ActuatorError::no_reply, static_cast<int>(j),
                                     "joint %zu (node %" PRIu32 "): in closed loop after %s, but no encoder "
                                     "estimate before the deadline (set encoder_rate_ms, e.g. 1)",
                                     j, id, step);
    }
    return ActuatorStatus::failure(ActuatorError::drive_fault, static_cast<int>(j),
                                   "joint %zu (node %" PRIu32 "): after %s the axis reports state %u "
                                   "(want %" PRIu32 ") and axis_error 0x%08" PRIX32,
                                   j, id, step, static_cast<unsigned>(axis_state_[j]),
                                   what == Confirm::idle ? odrive::kAxisStateIdle : odrive::kAxisStateClosedLoop,
                                   feedback_[j].drive_error);
  }
  awaiting_ = 0;
  return ActuatorStatus::success();
}

ActuatorStatus MotorDriver::send_to_all(const CanFrame* frames, std::size_t count, bool expect_reply) noexcept {
  for (std::size_t j = 0; j < config_.joint_count && j < count; ++j) {
    const ActuatorStatus s = send_one(j, frames[j]);
    if (!s.ok()) return s;
    if (expect_reply) awaiting_ |= bit(j);
  }
  return ActuatorStatus::success();
}

ActuatorStatus MotorDriver::enable(std::int64_t deadline_ns) noexcept {
  drain();  // frames from before the request must not count as its confirmation
  awaiting_ = 0;
  heartbeat_seen_ = 0;
  drive_fault_ = {};
  consecutive_tx_drops_ = 0;
  tau_motor_.fill(0.0);  // never resume with a torque stored before the drives were enabled
  std::array<CanFrame, kMaxJoints> frames{};
  const std::size_t n = config_.joint_count;
  if (config_.protocol == MotorProtocol::mit) {
    for (std::size_t j = 0; j < n; ++j) {
      frames[j] = mit::make_special(config_.joints[j].motor_id, mit::Special::enter_motor_mode);
      feedback_[j].drive_error = 0;  // what the replies to this request report
    }
    if (ActuatorStatus s = send_to_all(frames.data(), n, true); !s.ok()) return s;
    ActuatorStatus s = wait_confirm(Confirm::reply, deadline_ns, "enter motor mode");
    for (std::size_t j = 0; j < n && s.ok(); ++j) {
      // A drive that answers with an error code would stop the first tick: refuse it here.
      if (feedback_[j].drive_error != 0) {
        s = ActuatorStatus::failure(ActuatorError::drive_fault, static_cast<int>(j),
                                    "joint %zu (motor id %" PRIu32 "): drive reports error code 0x%02" PRIX32
                                    " in its reply to enter motor mode",
                                    j, config_.joints[j].motor_id, feedback_[j].drive_error);
      }
    }
    enabled_ = s.ok();
    return s;
  }
  for (std::size_t j = 0; j < n; ++j) frames[j] = odrive::encode_clear_errors(config_.joints[j].motor_id);
  if (ActuatorStatus s = send_to_all(frames.data(), n, false); !s.ok()) return s;
  // The mode before the state: an axis entering closed loop runs whatever mode it has saved
  // (position control by default) until Set_Controller_Mode arrives.
  for (std::size_t j = 0; j < n; ++j) {
    frames[j] = odrive::encode_set_controller_mode(config_.joints[j].motor_id, odrive::kControlModeTorque,
                                                   odrive::kInputModePassthrough);
  }
  if (ActuatorStatus s = send_to_all(frames.data(), n, false); !s.ok()) return s;
  for (std::size_t j = 0; j < n; ++j) {
    frames[j] = odrive::encode_set_axis_state(config_.joints[j].motor_id, odrive::kAxisStateClosedLoop);
  }
  if (ActuatorStatus s = send_to_all(frames.data(), n, false); !s.ok()) return s;
  ActuatorStatus s = wait_confirm(Confirm::closed_loop, deadline_ns, "Set_Axis_State(closed loop)");
  enabled_ = s.ok();
  return s;
}

ActuatorStatus MotorDriver::disable(std::int64_t deadline_ns) noexcept {
  enabled_ = false;
  drive_fault_ = {};
  tau_motor_.fill(0.0);
  drain();
  awaiting_ = 0;
  heartbeat_seen_ = 0;
  std::array<CanFrame, kMaxJoints> frames{};
  const std::size_t n = config_.joint_count;
  const bool mit = config_.protocol == MotorProtocol::mit;
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint32_t id = config_.joints[j].motor_id;
    frames[j] = mit ? mit::make_special(id, mit::Special::exit_motor_mode)
                    : odrive::encode_set_axis_state(id, odrive::kAxisStateIdle);
  }
  // Every drive gets its frame even if one fails: a partial disable is worse than a late report.
  ActuatorStatus first;
  for (std::size_t j = 0; j < n; ++j) {
    const ActuatorStatus s = send_one(j, frames[j]);
    if (s.ok() && mit) awaiting_ |= bit(j);
    if (!s.ok() && first.ok()) first = s;
  }
  ActuatorStatus s = wait_confirm(mit ? Confirm::reply : Confirm::idle, deadline_ns,
                                  mit ? "exit motor mode" : "Set_Axis_State(idle)");
  return first.ok() ? s : first;
}

}  // namespace sslbpinn::hal
