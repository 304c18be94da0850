// SPDX-License-Identifier: Apache-2.0
// ArmSimulation: RigidBodySim<ArmModel<N>> and the measurement noise of its joints behind one
// interface, for a joint count known only at run time (1..kMaxArmJoints).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include "sslbpinn/sim_hal/arm_model.hpp"

namespace sslbpinn::sim {

class ArmSimulation {
 public:
  virtual ~ArmSimulation() = default;
  ArmSimulation(const ArmSimulation&) = delete;
  ArmSimulation& operator=(const ArmSimulation&) = delete;
  ArmSimulation(ArmSimulation&&) = delete;
  ArmSimulation& operator=(ArmSimulation&&) = delete;

  [[nodiscard]] virtual std::size_t joints() const noexcept = 0;
  // One RK4 step of dt with tau (one value per joint) held.
  virtual void step(std::span<const double> tau, double dt) noexcept = 0;
  [[nodiscard]] virtual std::span<const double> q() const noexcept = 0;
  [[nodiscard]] virtual std::span<const double> qd() const noexcept = 0;
  // q and qd as the encoders report them: with noise (if configured) drawn anew on every call, q's
  // joints first, then qd's, as MeasurementNoise<N>::apply(q, 0) then apply(qd, 1).
  virtual void measure(std::span<double> q, std::span<double> qd) noexcept = 0;

 protected:
  ArmSimulation() = default;
};

// Allocates; never use it on a real-time path. Throws std::invalid_argument unless
// validate(model) is empty and q0 has model.joints() values.
[[nodiscard]] std::unique_ptr<ArmSimulation> make_arm_simulation(const ArmModelConfig& model,
                                                                 std::span<const double> q0,
                                                                 std::optional<double> snr_db, std::uint64_t seed);

}  // namespace sslbpinn::sim
