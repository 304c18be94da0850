// The in-process plant behind the Backend interface (see sim_backend.hpp).
#include "sslbpinn/firmware/sim_backend.hpp"

#include <optional>

#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace sslbpinn::firmware {

struct SimBackend::Impl {
  const hal::Clock* clock;
  sim::RigidBodySim<sim::TwoLinkArm> plant;
  std::optional<sim::MeasurementNoise<2>> noise;
  int substeps = 1;
  bool enabled = false;
  std::uint64_t steps = 0;
  Impl(const FwConfig& c, const hal::Clock& k)
      : clock(&k),
        plant(sim::TwoLinkArm(c.runtime.plant), core::Vec<2>(c.runtime.simulation.q0[0], c.runtime.simulation.q0[1]),
              core::Vec<2>(c.runtime.simulation.qd0[0], c.runtime.simulation.qd0[1])),
        substeps(c.runtime.simulation.plant_substeps) {
    if (c.runtime.simulation.noise) noise.emplace(c.runtime.simulation.snr_db, c.weights.seed + 1);
  }
};

SimBackend::SimBackend(const FwConfig& config, const hal::Clock& clock)
    : impl_(std::make_unique<Impl>(config, clock)) {}
SimBackend::~SimBackend() = default;

hal::ActuatorStatus SimBackend::enable(std::int64_t) noexcept {
  impl_->enabled = true;
  return hal::ActuatorStatus::success();
}
hal::ActuatorStatus SimBackend::disable(std::int64_t) noexcept {
  impl_->enabled = false;
  return hal::ActuatorStatus::success();
}

void SimBackend::read(std::int64_t, BackendFeedback& out) noexcept {
  core::Vec<2> q = impl_->plant.q(), qd = impl_->plant.qd();
  if (impl_->noise) {
    q = impl_->noise->apply(q, 0);
    qd = impl_->noise->apply(qd, 1);
  }
  out.q = {q(0), q(1)};
  out.qd = {qd(0), qd(1)};
  const std::int64_t now = impl_->clock->now_ns();
  out.rx_time_ns = {now, now};
  out.stale_mask = 0;
  out.saturated_mask = 0;
  out.bus = hal::BusState::error_active;
  out.fault = hal::ActuatorStatus::success();
}

void SimBackend::write(const std::array<double, 2>& tau, double dt) noexcept {
  // A disabled drive produces no torque; the arm still moves (friction brings it to rest).
  const core::Vec<2> t = impl_->enabled ? core::Vec<2>(tau[0], tau[1]) : core::Vec<2>::Zero();
  impl_->plant.step(t, dt, impl_->substeps);
  ++impl_->steps;
}

std::array<double, 2> SimBackend::true_q() const noexcept { return {impl_->plant.q()(0), impl_->plant.q()(1)}; }

std::vector<std::pair<std::string, std::uint64_t>> SimBackend::counters() const {
  return {{"plant_steps", impl_->steps}};
}

}  // namespace sslbpinn::firmware
