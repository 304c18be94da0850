// SPDX-License-Identifier: Apache-2.0
// DriveGroup: what both drive protocols share on the per-tick path and in the enable and disable steps.
#include "sslbpinn/hal/drive_group.hpp"

#include <algorithm>
#include <bit>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::hal {

namespace {

std::string field_error(std::string_view joint, const char* field, double value, const char* allowed) {
  std::array<char, 256> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*s.%s = %g: %s", static_cast<int>(joint.size()), joint.data(), field,
                value, allowed);
  return buf.data();
}

// Empty when `name` holds a terminator and only the characters [lowest, '~'] before it; else
// "<owner>.name = <what is wrong>: <allowed>".
std::string name_error(std::span<const char> name, char lowest, std::string_view owner, std::string_view allowed) {
  const std::size_t len = strnlen(name.data(), name.size());
  const auto end = name.begin() + static_cast<std::ptrdiff_t>(len);
  const auto bad = std::find_if(name.begin(), end, [lowest](char c) { return c < lowest || c > 0x7E; });
  if (len < name.size() && bad == end) return {};
  std::array<char, 48> value{};
  if (len == name.size()) {
    std::snprintf(value.data(), value.size(), "%zu characters or more", name.size());
  } else {
    std::snprintf(value.data(), value.size(), "a name with the character 0x%02X", static_cast<unsigned char>(*bad));
  }
  return concat({owner, ".name = ", value.data(), ": ", allowed});
}

}  // namespace

JointName joint_name(std::string_view text) noexcept {
  JointName n{};
  std::memcpy(n.data(), text.data(), std::min(text.size(), kMaxJointNameLength));
  return n;
}

JointName joint_name_or_default(const JointName& name, std::size_t index) noexcept {
  if (name[0] != '\0') return name;
  JointName n{};
  std::snprintf(n.data(), n.size(), "joint %zu", index);
  return n;
}

std::string validate_joint_name(const JointName& name, std::string_view joint) {
  return name_error(name, ' ', joint,
                    concat({"must be up to ", std::to_string(kMaxJointNameLength),
                            " printable ASCII characters (it names the joint in messages; empty: \"joint <index>\")"}));
}

std::string validate_bus_name(const BusName& name, std::string_view bus) {
  return name_error(name, '!', bus,
                    concat({"must be up to ", std::to_string(kMaxBusNameLength),
                            " printable ASCII characters without spaces (it names the bus in messages and counters; "
                            "empty: its index)"}));
}

std::string validate_joint_mapping(const JointMapping& m, MotorProtocol protocol, canid_t host_id,
                                   std::string_view joint) {
  if (m.sign != 1.0 && m.sign != -1.0) return field_error(joint, "sign", m.sign, "must be +1 or -1");
  if (!std::isfinite(m.gear_ratio) || !(m.gear_ratio > 0.0)) {
    return field_error(joint, "gear_ratio", m.gear_ratio, "must be finite and > 0");
  }
  if (!std::isfinite(m.zero_offset)) return field_error(joint, "zero_offset", m.zero_offset, "must be finite");
  if (!(m.torque_max > 0.0)) return field_error(joint, "torque_max", m.torque_max, "must be > 0 (inf = none)");
  switch (protocol) {
    case MotorProtocol::mit:
      if (m.motor_id < 1 || m.motor_id > 255 || m.motor_id == host_id) {
        return field_error(joint, "motor_id", m.motor_id,
                           "must be 1..255 (the reply names it in one byte) and differ from mit_host_id");
      }
      if (const std::string e = validate_mit_limits(m.mit_limits); !e.empty()) {
        return concat({joint, ".mit_limits: ", e});
      }
      return {};
    case MotorProtocol::odrive:
      if (m.motor_id > odrive::kMaxNodeId) return field_error(joint, "motor_id", m.motor_id, "ODrive node id must be 0..63");
      return {};
  }
  return concat({joint, ".protocol = ", std::to_string(static_cast<int>(protocol)), ": must be mit or odrive"});
}

std::string DriveGroup::validate_group(const DriveGroupConfig& c, MotorProtocol protocol) {
  if (c.joint_count < 1 || c.joint_count > kMaxJoints) {
    return concat({"joint_count = ", std::to_string(c.joint_count), ": must be 1..", std::to_string(kMaxJoints)});
  }
  if (protocol == MotorProtocol::mit && c.mit_host_id > CAN_SFF_MASK) {
    return concat({"mit_host_id = ", std::to_string(c.mit_host_id), ": must be a standard ID 0..2047"});
  }
  for (std::size_t j = 0; j < c.joint_count; ++j) {
    const std::string joint = concat({"joints[", std::to_string(c.arm_index[j]), "]"});
    if (std::string e = validate_joint_name(c.names[j], joint); !e.empty()) return e;
    const std::string named = concat({joint, " (", joint_name_or_default(c.names[j], c.arm_index[j]).data(), ")"});
    if (std::string e = validate_joint_mapping(c.joints[j], protocol, c.mit_host_id, named); !e.empty()) return e;
    for (std::size_t k = 0; k < j; ++k) {
      if (c.joints[k].motor_id == c.joints[j].motor_id) {
        return concat({named, ".motor_id = ", std::to_string(c.joints[j].motor_id), ": already used by joints[",
                       std::to_string(c.arm_index[k]), "] (",
                       joint_name_or_default(c.names[k], c.arm_index[k]).data(), ")"});
      }
    }
  }
  return {};
}

DriveGroupConfig::DriveGroupConfig() noexcept {
  for (std::size_t i = 0; i < kMaxJoints; ++i) arm_index[i] = i;
}

DriveGroup::DriveGroup(CanBus& bus, const DriveGroupConfig& config, const char* id_label, bool streamed) noexcept
    : config_(config), bus_(&bus), id_label_(id_label), streamed_mask_(streamed ? all_joints() : 0U) {
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    config_.names[j] = joint_name_or_default(config_.names[j], config_.arm_index[j]);
    command_lo_[j] = -config_.joints[j].torque_max;
    command_hi_[j] = config_.joints[j].torque_max;
  }
  if (config_.bus_name[0] != '\0') {
    std::snprintf(bus_prefix_.data(), bus_prefix_.size(), "%.15s: ", config_.bus_name.data());
  }
}

void DriveGroup::limit_command(std::size_t j, double lo, double hi) noexcept {
  command_lo_[j] = std::max(command_lo_[j], lo);
  command_hi_[j] = std::min(command_hi_[j], hi);
}

DriveGroup::Label DriveGroup::label(std::size_t j) const noexcept {
  Label l;
  std::snprintf(l.text.data(), l.text.size(), "%s (joint %zu, %s %" PRIu32 ")", config_.names[j].data(),
                config_.arm_index[j], id_label_, config_.joints[j].motor_id);
  return l;
}

const JointFeedback& DriveGroup::feedback(std::size_t joint) const noexcept {
  return feedback_[std::min(joint, kMaxJoints - 1)];
}

std::uint32_t DriveGroup::saturated_mask() const noexcept {
  std::uint32_t mask = 0;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (feedback_[j].saturated) mask |= bit(j);
  }
  return mask;
}

int DriveGroup::joint_of_motor(std::uint32_t motor_id) const noexcept {
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (config_.joints[j].motor_id == motor_id) return static_cast<int>(j);
  }
  return -1;
}

void DriveGroup::share_bus(DriveGroup& other) noexcept {
  peer_ = &other;
  other.peer_ = this;
}

ActuatorStatus DriveGroup::command_torque(std::span<const double> tau) noexcept {
  if (tau.size() != config_.joint_count) {
    return ActuatorStatus::failure(ActuatorError::bad_command, -1, "command has %zu torques for %zu joints",
                                   tau.size(), config_.joint_count);
  }
  ActuatorStatus status;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    const JointMapping& m = config_.joints[j];
    if (!std::isfinite(tau[j])) {
      // Zero torque is the safe substitute: the drive stays fed and the joint goes limp.
      tau_motor_[j] = 0.0;
      ++counters_.command_not_finite;
      if (status.ok()) {
        status = ActuatorStatus::failure(ActuatorError::bad_command, arm_joint(j),
                                         "%s: torque = %g is not finite; sending 0", label(j).c_str(), tau[j]);
      }
      continue;
    }
    const double motor = limp_ ? 0.0 : m.sign * tau[j] / m.gear_ratio;
    const double limited = std::clamp(motor, command_lo_[j], command_hi_[j]);
    if (limited != motor) ++counters_.command_clamped;
    tau_motor_[j] = limited;
  }
  return status;
}

ActuatorStatus DriveGroup::send_one(std::size_t j, const CanFrame& frame) noexcept {
  // Taken before the send: the answer may arrive before send() returns.
  const std::int64_t now = bus_->now_ns();
  switch (bus_->send(frame)) {
    case SendStatus::ok:
      ++counters_.commands_sent;
      sent_ns_[j] = now;
      return ActuatorStatus::success();
    case SendStatus::queue_full:
      ++counters_.tx_queue_full;
      return ActuatorStatus::failure(ActuatorError::tx_queue_full, arm_joint(j),
                                     "%s: TX queue full, frame 0x%03X dropped", label(j).c_str(), frame.id());
    case SendStatus::error:
      break;
  }
  ++counters_.tx_errors;
  return ActuatorStatus::failure(ActuatorError::bus_error, arm_joint(j), "%s: the bus refused frame 0x%03X",
                                 label(j).c_str(), frame.id());
}

ActuatorStatus DriveGroup::send_to_all(std::span<const CanFrame> frames, bool expect_reply) noexcept {
  for (std::size_t j = 0; j < config_.joint_count && j < frames.size(); ++j) {
    const ActuatorStatus s = send_one(j, frames[j]);
    if (!s.ok()) return s;
    if (expect_reply) awaiting_ |= bit(j);
  }
  return ActuatorStatus::success();
}

ActuatorStatus DriveGroup::send_each(std::span<const CanFrame> frames, bool expect_reply) noexcept {
  ActuatorStatus first;
  for (std::size_t j = 0; j < config_.joint_count && j < frames.size(); ++j) {
    const ActuatorStatus s = send_one(j, frames[j]);
    if (s.ok() && expect_reply) awaiting_ |= bit(j);
    if (!s.ok() && first.ok()) first = s;
  }
  return first;
}

ActuatorStatus DriveGroup::write() noexcept {
  ++counters_.writes;
  if (bus_->state() == BusState::bus_off) {
    // Queuing now would feed the stale-command backlog that is sent when the bus comes back.
    return ActuatorStatus::failure(ActuatorError::bus_off, -1, "%sbus-off: no commands sent", bus_prefix());
  }
  ActuatorStatus status;
  bool dropped = false;
  std::uint32_t sent = 0;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    const ActuatorStatus s = send_one(j, torque_frame(j, enabled_ ? tau_motor_[j] : 0.0));
    if (s.ok()) {
      sent |= bit(j);
    } else {
      dropped = dropped || s.error == ActuatorError::tx_queue_full;
      if (status.ok()) status = s;
    }
  }
  awaiting_ |= sent | streamed_mask_;
  consecutive_tx_drops_ = dropped ? consecutive_tx_drops_ + 1 : 0;
  if (dropped && consecutive_tx_drops_ >= config_.max_consecutive_tx_drops) {
    return ActuatorStatus::failure(ActuatorError::tx_queue_stuck, status.joint,
                                   "%sTX queue full on %" PRIu32 " writes in a row (limit %" PRIu32
                                   "): the drives are not acknowledging",
                                   bus_prefix(), consecutive_tx_drops_, config_.max_consecutive_tx_drops);
  }
  return status;
}

void DriveGroup::store_feedback(std::size_t j, double motor_p, double motor_v, double motor_t,
                                std::int64_t rx_time_ns, bool saturated) noexcept {
  const JointMapping& m = config_.joints[j];
  JointFeedback& fb = feedback_[j];
  fb.position = m.sign * (motor_p - m.zero_offset) / m.gear_ratio;
  fb.velocity = m.sign * motor_v / m.gear_ratio;
  fb.torque = m.sign * motor_t * m.gear_ratio;
  fb.rx_time_ns = rx_time_ns;
  fb.saturated = saturated;
}

void DriveGroup::accept_feedback(std::size_t j, double motor_p, double motor_v, double motor_t,
                                 std::int64_t rx_time_ns, bool saturated) noexcept {
  // A duplicate is a second reply within one read; ODrive estimates streaming in while an enable
  // or disable waits for its confirmation are not.
  if (step_ == Step::reading && (received_in_read_ & bit(j)) != 0) ++counters_.duplicate_replies;
  received_in_read_ |= bit(j);
  received_now_ |= bit(j);
  awaiting_ &= ~bit(j);
  ++counters_.replies;
  store_feedback(j, motor_p, motor_v, motor_t, rx_time_ns, saturated);
  feedback_[j].fresh = true;
}

void DriveGroup::drain() noexcept {
  // Bounded so a babbling bus cannot hold the tick here; what is left is read next time.
  for (int round = 0; round < 8; ++round) {
    const std::size_t n = bus_->receive(rx_buf_);
    for (std::size_t i = 0; i < n; ++i) {
      const ReceivedFrame& rx = rx_buf_[i];
      if (peer_ != nullptr && !claims(rx.frame) && peer_->claims(rx.frame)) {
        peer_->handle(rx);
      } else {
        handle(rx);
      }
    }
    if (n < rx_buf_.size()) return;
  }
}

bool DriveGroup::collect() noexcept {
  drain();  // everything pending first, so the newest reply is the one kept
  if (step_ != Step::confirming) return (awaiting_ & all_joints()) == 0;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (!confirmed(j)) return false;
  }
  return true;
}

bool DriveGroup::wait_until(std::int64_t deadline_ns) noexcept {
  for (;;) {
    if (collect()) return false;
    const WaitStatus w = bus_->wait_readable_until(deadline_ns);
    if (w != WaitStatus::readable) return w == WaitStatus::error;
  }
}

void DriveGroup::begin_read() noexcept {
  ++counters_.reads;
  // received_now_ holds what came in since the previous read: replies taken in by an enable's
  // confirmation count for the first read after it.
  step_ = Step::reading;
  received_in_read_ = 0;
}

ActuatorStatus DriveGroup::no_reply_status(std::size_t j, int missing, std::size_t of) const noexcept {
  const JointFeedback& fb = feedback_[j];
  const std::int64_t age_us = fb.rx_time_ns == 0 ? -1 : (bus_->now_ns() - fb.rx_time_ns) / 1000;
  return ActuatorStatus::failure(ActuatorError::no_reply, arm_joint(j),
                                 "%s: no reply before the deadline (%d of %zu missing); last feedback %" PRId64
                                 " us old (-1 = never)",
                                 label(j).c_str(), missing, of, age_us);
}

ActuatorStatus DriveGroup::finish_read(bool wait_failed) noexcept {
  step_ = Step::none;
  const std::uint32_t all = all_joints();
  const std::uint32_t missing = awaiting_ & all;
  awaiting_ = 0;
  missing_mask_ = missing;
  stale_mask_ = all & ~received_now_;
  for (std::size_t j = 0; j < config_.joint_count; ++j) feedback_[j].fresh = (received_now_ & bit(j)) != 0;
  received_now_ = 0;
  counters_.missing_replies += static_cast<std::uint64_t>(std::popcount(missing));

  if (bus_->state() == BusState::bus_off) {
    return ActuatorStatus::failure(ActuatorError::bus_off, -1, "%sbus-off while reading feedback", bus_prefix());
  }
  if (wait_failed) return ActuatorStatus::failure(ActuatorError::bus_error, -1, "%swaiting on the bus failed", bus_prefix());
  // Ahead of a missing reply: the fault is why the drive may not answer, and the stop needs its code.
  if (!drive_fault_.ok()) return drive_fault_;
  if (missing != 0) {
    return no_reply_status(static_cast<std::size_t>(std::countr_zero(missing)), std::popcount(missing),
                           config_.joint_count);
  }
  return ActuatorStatus::success();
}

ActuatorStatus DriveGroup::read_until(std::int64_t deadline_ns) noexcept {
  begin_read();
  const bool wait_failed = wait_until(deadline_ns);
  return finish_read(wait_failed);
}

ActuatorStatus DriveGroup::begin_enable() noexcept {
  drain();  // frames from before the request must not count as its confirmation
  awaiting_ = 0;
  received_now_ = 0;
  drive_fault_ = {};
  consecutive_tx_drops_ = 0;
  tau_motor_.fill(0.0);  // never resume with a torque stored before the drives were enabled
  step_ = Step::confirming;
  const ActuatorStatus s = send_enable();
  if (!s.ok()) step_ = Step::none;
  return s;
}

ActuatorStatus DriveGroup::end_confirm() noexcept {
  step_ = Step::none;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (confirmed(j)) continue;
    const ActuatorStatus s = unconfirmed(j);
    awaiting_ = 0;  // only after confirmed() has read it: a late reply is not awaited any more
    return s;
  }
  awaiting_ = 0;
  return ActuatorStatus::success();
}

ActuatorStatus DriveGroup::finish_enable() noexcept {
  ActuatorStatus s = end_confirm();
  // A drive that answers with an error code would stop the first tick: refuse it here.
  if (s.ok()) s = check_enabled();
  enabled_ = s.ok();
  return s;
}

ActuatorStatus DriveGroup::enable(std::int64_t deadline_ns) noexcept {
  if (ActuatorStatus s = begin_enable(); !s.ok()) return s;
  (void)wait_until(deadline_ns);
  return finish_enable();
}

ActuatorStatus DriveGroup::begin_disable() noexcept {
  enabled_ = false;
  drive_fault_ = {};
  tau_motor_.fill(0.0);
  drain();
  awaiting_ = 0;
  received_now_ = 0;
  step_ = Step::confirming;
  disable_failure_ = send_disable();
  return disable_failure_;
}

ActuatorStatus DriveGroup::finish_disable() noexcept {
  const ActuatorStatus s = end_confirm();
  return disable_failure_.ok() ? s : disable_failure_;
}

ActuatorStatus DriveGroup::disable(std::int64_t deadline_ns) noexcept {
  (void)begin_disable();
  (void)wait_until(deadline_ns);
  return finish_disable();
}

}  // namespace sslbpinn::hal
