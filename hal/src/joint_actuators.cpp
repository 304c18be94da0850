// SPDX-License-Identifier: Apache-2.0
// ActuatorStatus construction and names: fixed-size, allocation-free error reports.
#include "sslbpinn/hal/joint_actuators.hpp"

#include <cstdarg>
#include <cstdio>

namespace sslbpinn::hal {

std::string_view to_string(ActuatorError e) noexcept {
  switch (e) {
    case ActuatorError::none: return "none";
    case ActuatorError::bad_command: return "bad_command";
    case ActuatorError::tx_queue_full: return "tx_queue_full";
    case ActuatorError::tx_queue_stuck: return "tx_queue_stuck";
    case ActuatorError::bus_error: return "bus_error";
    case ActuatorError::bus_off: return "bus_off";
    case ActuatorError::no_reply: return "no_reply";
    case ActuatorError::drive_fault: return "drive_fault";
  }
  return "?";
}

std::string_view ActuatorStatus::what() const noexcept { return std::string_view(message.data()); }

ActuatorStatus ActuatorStatus::failure(ActuatorError error, int joint, const char* fmt, ...) noexcept {
  ActuatorStatus s;
  s.error = error;
  s.joint = static_cast<std::int8_t>(joint);
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(s.message.data(), s.message.size(), fmt, args);
  va_end(args);
  return s;
}

CounterList JointActuators::counter_list() const {
  const ActuatorCounters& c = counters();
  return {{"writes", c.writes},
          {"reads", c.reads},
          {"commands_sent", c.commands_sent},
          {"replies", c.replies},
          {"missing_replies", c.missing_replies},
          {"duplicate_replies", c.duplicate_replies},
          {"late_replies", c.late_replies},
          {"wrong_id", c.wrong_id},
          {"unknown_motor", c.unknown_motor},
          {"malformed", c.malformed},
          {"out_of_range", c.out_of_range},
          {"tx_queue_full", c.tx_queue_full},
          {"tx_errors", c.tx_errors},
          {"command_clamped", c.command_clamped},
          {"command_not_finite", c.command_not_finite},
          {"drive_faults", c.drive_faults}};
}

}  // namespace sslbpinn::hal
