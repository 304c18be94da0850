// CanBackend: the joints as MIT or ODrive drives through hal::MotorDriver over one hal::CanBus,
// with the faults the loop must see latched until the next successful enable.
#pragma once

#include <memory>
#include <string>

#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"
#include "sslbpinn/hal/motor_driver.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::firmware {

class CanBackend final : public hal::JointActuators {
 public:
  // `bus` must outlive the backend. Fails with the driver's message.
  [[nodiscard]] static hal::Result<std::unique_ptr<CanBackend>> create(hal::CanBus& bus, const FwConfig& config);

  [[nodiscard]] std::string_view name() const noexcept override { return "can"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return driver_.joint_count(); }
  // The driver's enable sequence. A fault latched before (stuck TX queue, bus-off on write, a drive
  // fault) is cleared only when the sequence succeeds on a bus that is error-active again; on any
  // other bus state the enable fails with the bus state and the latched fault.
  hal::ActuatorStatus enable(std::int64_t deadline_ns) noexcept override;
  hal::ActuatorStatus disable(std::int64_t deadline_ns) noexcept override { return driver_.disable(deadline_ns); }
  [[nodiscard]] bool enabled() const noexcept override { return driver_.enabled(); }
  hal::ActuatorStatus command_torque(std::span<const double> tau) noexcept override {
    return driver_.command_torque(tau);
  }
  hal::ActuatorStatus write() noexcept override;
  // The latched fault if any; otherwise no_reply when a joint is stale, else ok (the bus state
  // itself is bus_state()).
  hal::ActuatorStatus read_until(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] const hal::JointFeedback& feedback(std::size_t joint) const noexcept override {
    return driver_.feedback(joint);
  }
  [[nodiscard]] const hal::ActuatorCounters& counters() const noexcept override { return driver_.counters(); }
  [[nodiscard]] hal::BusState bus_state() const noexcept override { return bus_->state(); }
  // The bus's flush (hal::CanBus::flush_tx_queue; on SocketCAN the link goes down and up).
  [[nodiscard]] std::string flush_tx_queue() override { return bus_->flush_tx_queue(); }
  [[nodiscard]] hal::CounterList counter_list() const override;
  [[nodiscard]] const hal::MotorDriver& driver() const noexcept { return driver_; }

 private:
  CanBackend(hal::CanBus& bus, hal::MotorDriver driver) : bus_(&bus), driver_(std::move(driver)) {}
  hal::CanBus* bus_;
  hal::MotorDriver driver_;
  hal::ActuatorStatus fault_{};  // latched tx_queue_stuck / bus_off on write / drive_fault, until enable()
};

}  // namespace sslbpinn::firmware
