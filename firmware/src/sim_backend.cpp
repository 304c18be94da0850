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
  double period;                  // the longest single integration step [s]
  bool enabled = false;
  core::Vec<2> tau = core::Vec<2>::Zero();  // held until the next command
  std::int64_t plant_ns = -1;     // the clock time the plant state belongs to (-1: not started)
  std::uint64_t steps = 0;

  // The arm moves on the clock with the torque last commanded (a zero-order hold), however long
  // the loop took: a stalled or late loop finds the arm where physics put it.
  void advance_to(std::int64_t now) noexcept {
    if (plant_ns < 0) plant_ns = now;
    double left = static_cast<double>(now - plant_ns) * 1e-9;
    plant_ns = std::max(plant_ns, now);
    const core::Vec<2> t = enabled ? tau : core::Vec<2>::Zero();
    while (left > 1e-12) {
      const double h = std::min(left, period);
      plant.step(t, h, substeps);
      ++steps;
      left -= h;
    }
  }
  Impl(const FwConfig& c, const hal::Clock& k)
      : clock(&k),
        plant(sim::TwoLinkArm(c.runtime.plant), core::Vec<2>(c.runtime.simulation.q0[0], c.runtime.simulation.q0[1]),
              core::Vec<2>(c.runtime.simulation.qd0[0], c.runtime.simulation.qd0[1])),
        substeps(c.runtime.simulation.plant_substeps),
        period(1.0 / c.loop.rate) {
    if (c.runtime.simulation.noise) noise.emplace(c.runtime.simulation.snr_db, c.weights.seed + 1);
  }
};

SimBackend::SimBackend(const FwConfig& config, const hal::Clock& clock)
    : impl_(std::make_unique<Impl>(config, clock)) {}
SimBackend::~SimBackend() = default;

hal::ActuatorStatus SimBackend::enable(std::int64_t) noexcept {
  impl_->advance_to(impl_->clock->now_ns());
  impl_->tau.setZero();  // never resume with a torque from before the enable
  impl_->enabled = true;
  return hal::ActuatorStatus::success();
}
hal::ActuatorStatus SimBackend::disable(std::int64_t) noexcept {
  impl_->advance_to(impl_->clock->now_ns());
  impl_->enabled = false;
  return hal::ActuatorStatus::success();
}

void SimBackend::read(std::int64_t, BackendFeedback& out) noexcept {
  impl_->advance_to(impl_->clock->now_ns());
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

void SimBackend::write(const std::array<double, 2>& tau, double) noexcept {
  // A disabled drive produces no torque; the arm still moves (friction brings it to rest).
  impl_->advance_to(impl_->clock->now_ns());
  impl_->tau = core::Vec<2>(tau[0], tau[1]);
}


std::vector<std::pair<std::string, std::uint64_t>> SimBackend::counters() const {
  return {{"plant_steps", impl_->steps}};
}

}  // namespace sslbpinn::firmware
