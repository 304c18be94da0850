// The closed loop the HIL tracking tests compare against: seeded initial weights and the
// in-process simulation (controller step at t = k dt on the plant state, then plant.step(tau, dt)).
// Header-only, shared by the HIL driver, its host checker and the CanPlant unit tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace sslbpinn::hil {

using Controller2 = core::Controller<2>;

// Initial weights U(-1, 1) from mt19937_64(seed), drawn for M, then C, then F (G stays zero: the
// planar arm has no gravity network).
inline Controller2::Weights seeded_weights(std::uint64_t seed = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Controller2::Weights w;
  for (Eigen::Index i = 0; i < w.M.size(); ++i) w.M(i) = u(rng);
  for (Eigen::Index i = 0; i < w.C.size(); ++i) w.C(i) = u(rng);
  for (Eigen::Index i = 0; i < w.F.size(); ++i) w.F(i) = u(rng);
  return w;
}

// The weights in draw order M, C, F (as written to and read from the HIL result files).
inline std::vector<double> flatten(const Controller2::Weights& w) {
  std::vector<double> v;
  for (Eigen::Index i = 0; i < w.M.size(); ++i) v.push_back(w.M(i));
  for (Eigen::Index i = 0; i < w.C.size(); ++i) v.push_back(w.C(i));
  for (Eigen::Index i = 0; i < w.F.size(); ++i) v.push_back(w.F(i));
  return v;
}

// Root mean square of q - q_d(k dt) over every tick and joint.
inline double tracking_rms(const std::vector<core::Vec<2>>& q, double dt) {
  const core::PaperTrajectory<2> traj;
  double sum = 0.0;
  for (std::size_t k = 0; k < q.size(); ++k) {
    sum += (q[k] - traj.sample(static_cast<double>(k) * dt).q).squaredNorm();
  }
  return q.empty() ? 0.0 : std::sqrt(sum / (2.0 * static_cast<double>(q.size())));
}

struct ReferenceRun {
  std::vector<core::Vec<2>> q;    // measured state used at tick k (t = k dt)
  std::vector<core::Vec<2>> tau;  // torque of tick k
  double rms{0.0};
  double max_abs_tau{0.0};
};

// The in-process closed loop without noise, as tests/core/golden_vectors_test.cpp runs it.
inline ReferenceRun in_process_reference(const Controller2::Weights& w, std::size_t ticks, double dt,
                                         const core::Vec<2>& q0) {
  Controller2 ctl;
  ctl.reset(w);
  sim::RigidBodySim<sim::TwoLinkArm> plant(sim::TwoLinkArm{}, q0, core::Vec<2>::Zero());
  const core::PaperTrajectory<2> traj;
  ReferenceRun r;
  r.q.reserve(ticks);
  r.tau.reserve(ticks);
  for (std::size_t k = 0; k < ticks; ++k) {
    r.q.push_back(plant.q());
    const core::Vec<2> tau = ctl.step({plant.q(), plant.qd()}, traj.sample(static_cast<double>(k) * dt), dt);
    r.tau.push_back(tau);
    r.max_abs_tau = std::max(r.max_abs_tau, tau.cwiseAbs().maxCoeff());
    plant.step(tau, dt, 1);
  }
  r.rms = tracking_rms(r.q, dt);
  return r;
}

}  // namespace sslbpinn::hil
