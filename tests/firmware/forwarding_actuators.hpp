// SPDX-License-Identifier: Apache-2.0
// Test support: actuators that forward every call to another JointActuators, for tests that
// change one call (script silence, age feedback, count sends) and keep the rest.
#pragma once

#include <span>
#include <string>

#include "sslbpinn/hal/joint_actuators.hpp"

namespace sslbpinn::testing {

class ForwardingActuators : public hal::JointActuators {
 public:
  explicit ForwardingActuators(hal::JointActuators& inner) : inner_(&inner) {}
  [[nodiscard]] std::string_view name() const noexcept override { return inner_->name(); }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return inner_->joint_count(); }
  hal::ActuatorStatus enable(std::int64_t d) noexcept override { return inner_->enable(d); }
  hal::ActuatorStatus disable(std::int64_t d) noexcept override { return inner_->disable(d); }
  [[nodiscard]] bool enabled() const noexcept override { return inner_->enabled(); }
  hal::ActuatorStatus command_torque(std::span<const double> tau) noexcept override {
    return inner_->command_torque(tau);
  }
  hal::ActuatorStatus write() noexcept override { return inner_->write(); }
  hal::ActuatorStatus read_until(std::int64_t d) noexcept override { return inner_->read_until(d); }
  [[nodiscard]] const hal::JointFeedback& feedback(std::size_t j) const noexcept override {
    return inner_->feedback(j);
  }
  [[nodiscard]] const hal::ActuatorCounters& counters() const noexcept override { return inner_->counters(); }
  [[nodiscard]] hal::BusState bus_state() const noexcept override { return inner_->bus_state(); }
  std::string flush_tx_queue() override { return inner_->flush_tx_queue(); }
  [[nodiscard]] hal::CounterList counter_list() const override { return inner_->counter_list(); }

 protected:
  hal::JointActuators& inner() noexcept { return *inner_; }

 private:
  hal::JointActuators* inner_;
};

}  // namespace sslbpinn::testing
