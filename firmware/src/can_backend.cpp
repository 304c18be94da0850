// MotorDriver over a CanBus with the loop's fault latching (see can_backend.hpp).
#include "sslbpinn/firmware/can_backend.hpp"

namespace sslbpinn::firmware {

hal::Result<std::unique_ptr<CanBackend>> CanBackend::create(hal::CanBus& bus, const FwConfig& config) {
  hal::Result<hal::MotorDriver> d = hal::MotorDriver::create(bus, motor_driver_config(config));
  if (!d) return d.error();
  return std::unique_ptr<CanBackend>(new CanBackend(bus, std::move(d).value()));
}

hal::ActuatorStatus CanBackend::enable(std::int64_t deadline_ns) noexcept {
  const hal::ActuatorStatus st = driver_.enable(deadline_ns);
  if (!st.ok() || fault_.ok()) return st;
  const hal::BusState bus = bus_->state();
  if (bus == hal::BusState::error_active) {
    fault_ = {};
    return st;
  }
  // The drives answered, but the bus has not recovered: the first tick would stop on the old fault.
  const std::string_view b = hal::to_string(bus);
  const std::string_view f = fault_.what();
  return hal::ActuatorStatus::failure(hal::ActuatorError::bus_error, fault_.joint,
                                      "drives enabled, but the bus is %.*s, not error-active: still latched: %.*s",
                                      static_cast<int>(b.size()), b.data(), static_cast<int>(f.size()), f.data());
}

hal::ActuatorStatus CanBackend::read_until(std::int64_t deadline_ns) noexcept {
  const hal::ActuatorStatus st = driver_.read_until(deadline_ns);
  if (st.error == hal::ActuatorError::drive_fault && fault_.ok()) fault_ = st;
  if (!fault_.ok()) return fault_;
  return st.error == hal::ActuatorError::no_reply ? st : hal::ActuatorStatus::success();
}

hal::ActuatorStatus CanBackend::write() noexcept {
  const hal::ActuatorStatus st = driver_.write();
  if ((st.error == hal::ActuatorError::tx_queue_stuck || st.error == hal::ActuatorError::bus_off) && fault_.ok())
    fault_ = st;
  return st;
}

hal::CounterList CanBackend::counter_list() const {
  const hal::ActuatorCounters& c = driver_.counters();
  const hal::CanCounters b = bus_->counters();
  return {{"commands_sent", c.commands_sent},     {"replies", c.replies},
          {"missing_replies", c.missing_replies}, {"duplicate_replies", c.duplicate_replies},
          {"late_replies", c.late_replies},       {"command_not_finite", c.command_not_finite},
          {"wrong_id", c.wrong_id},               {"unknown_motor", c.unknown_motor},
          {"malformed", c.malformed},             {"out_of_range", c.out_of_range},
          {"tx_queue_full", c.tx_queue_full},     {"tx_errors", c.tx_errors},
          {"command_clamped", c.command_clamped}, {"drive_faults", c.drive_faults},
          {"bus_error_frames", b.error_frames},   {"bus_off", b.bus_off},
          {"error_passive", b.error_passive},     {"error_warning", b.error_warning},
          {"bus_restarted", b.restarted},         {"tx_timeouts", b.tx_timeouts},
          {"controller_overflow", b.controller_overflow},
          {"lost_arbitration", b.lost_arbitration}, {"protocol_errors", b.protocol_errors},
          {"bus_errors", b.bus_errors},           {"transceiver_errors", b.transceiver_errors},
          {"ack_errors", b.ack_errors},           {"rx_overflow", b.rx_overflow},
          {"unexpected_frames", b.unexpected}};
}

}  // namespace sslbpinn::firmware
