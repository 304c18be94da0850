// SPDX-License-Identifier: Apache-2.0
// One ArmSimulation per joint count, chosen when the simulation is made.
#include "sslbpinn/sim_hal/arm_simulation.hpp"

#include <stdexcept>
#include <string>
#include <utility>

#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"

namespace sslbpinn::sim {

namespace {

template <int N>
class FixedArmSimulation final : public ArmSimulation {
 public:
  using Vec = core::Vec<N>;

  FixedArmSimulation(const ArmModelConfig& model, std::span<const double> q0, std::optional<double> snr_db,
                     std::uint64_t seed)
      : sim_(ArmModel<N>(model), Eigen::Map<const Vec>(q0.data()), Vec::Zero()) {
    if (snr_db) noise_.emplace(*snr_db, seed);
  }

  [[nodiscard]] std::size_t joints() const noexcept override { return N; }
  void step(std::span<const double> tau, double dt) noexcept override {
    sim_.step(Eigen::Map<const Vec>(tau.data()), dt, 1);
  }
  [[nodiscard]] std::span<const double> q() const noexcept override { return {sim_.q().data(), N}; }
  [[nodiscard]] std::span<const double> qd() const noexcept override { return {sim_.qd().data(), N}; }
  void measure(std::span<double> q, std::span<double> qd) noexcept override {
    Eigen::Map<Vec> mq(q.data()), mqd(qd.data());
    if (noise_) {
      mq = noise_->apply(sim_.q(), 0);
      mqd = noise_->apply(sim_.qd(), 1);
    } else {
      mq = sim_.q();
      mqd = sim_.qd();
    }
  }

 private:
  RigidBodySim<ArmModel<N>> sim_;
  std::optional<MeasurementNoise<N>> noise_;
};

template <std::size_t... I>
std::unique_ptr<ArmSimulation> make_fixed(std::size_t n, const ArmModelConfig& model, std::span<const double> q0,
                                          std::optional<double> snr_db, std::uint64_t seed,
                                          std::index_sequence<I...> /*counts*/) {
  std::unique_ptr<ArmSimulation> out;
  ((n == I + 1 ? (void)(out = std::make_unique<FixedArmSimulation<static_cast<int>(I + 1)>>(model, q0, snr_db, seed))
               : void()),
   ...);
  return out;
}

}  // namespace

std::unique_ptr<ArmSimulation> make_arm_simulation(const ArmModelConfig& model, std::span<const double> q0,
                                                   std::optional<double> snr_db, std::uint64_t seed) {
  if (const std::string e = validate(model); !e.empty()) throw std::invalid_argument("arm model: " + e);
  const auto n = static_cast<std::size_t>(model.joints());
  if (q0.size() != n) {
    throw std::invalid_argument("arm simulation: " + std::to_string(q0.size()) + " initial angles for " +
                                std::to_string(n) + " joints; allowed: one per joint");
  }
  return make_fixed(n, model, q0, snr_db, seed, std::make_index_sequence<kMaxArmJoints>{});
}

}  // namespace sslbpinn::sim
