// SPDX-License-Identifier: Apache-2.0
// One row of the scaling benchmark (scaling_bench.cpp): the step of an N-joint, Width-wide
// controller timed over a closed loop on an N-link planar arm. The rows are instantiated in
// scaling_rows_*.cpp, a few per file, so that the build compiles them side by side.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/planar_arm.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"

namespace sslbpinn::bench {

// Links of decreasing size, the proximal one of the paper's scale (three_link_arm's pattern).
template <int N>
sim::PlanarArm<N> arm() {
  typename sim::PlanarArm<N>::Links l{};
  for (int i = 0; i < N; ++i) {
    const double f = 1.0 - 0.6 * i / std::max(1, N - 1);
    l[static_cast<std::size_t>(i)] = {6.0 * f, 0.6 * f, 0.3 * f, 0.25 * f * f, 5.0 * f};
  }
  return sim::PlanarArm<N>(l);
}

struct Row {
  int n, width;
  long weights;
  double flops, median_ns, p99_ns;
};

template <int N, int Width>
Row time_step() {
  using Ctl = core::Controller<N, core::BiasNode::appended, core::TanhKind::fast, Width>;
  typename Ctl::Weights w;
  std::mt19937_64 rng(3);
  // Scaled so the first layer's pre-activations stay O(1) as the width grows.
  std::uniform_real_distribution<double> u(-std::sqrt(7.0 / Width), std::sqrt(7.0 / Width));
  for (Eigen::Index i = 0; i < w.M.size(); ++i) w.M(i) = u(rng);
  for (Eigen::Index i = 0; i < w.C.size(); ++i) w.C(i) = u(rng);
  for (Eigen::Index i = 0; i < w.F.size(); ++i) w.F(i) = u(rng);
  Ctl ctl;
  ctl.reset(w);
  sim::RigidBodySim<sim::PlanarArm<N>> plant(arm<N>(), core::Vec<N>::Constant(0.2));
  core::PaperTrajectory<N> traj;
  std::vector<double> ns;
  const int warmup = 1000, timed = 5000;
  ns.reserve(timed);
  for (int k = 0; k < warmup + timed; ++k) {
    const core::DesiredSample<N> d = traj.sample(k * 1e-3);
    const auto t0 = std::chrono::steady_clock::now();
    const core::Vec<N> tau = ctl.step({plant.q(), plant.qd()}, d, 1e-3);
    const auto t1 = std::chrono::steady_clock::now();
    if (k >= warmup) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    plant.step(tau, 1e-3);
  }
  std::sort(ns.begin(), ns.end());
  const long kM = Ctl::NetM::kParams, kC = Ctl::NetC::kParams, kF = Ctl::NetF::kParams;
  // Passes over each weight, 2 flops each: M forward, input tangent, weight tangent and two fused
  // sweeps (2 passes each) = 7; C and F forward and backward (error and outer product) = 3. Plus
  // about 10 per weight for the projection, the Euler step, the clip and the norms.
  const double flops = 2.0 * (7.0 * static_cast<double>(kM) + 3.0 * static_cast<double>(kC + kF)) +
                       10.0 * static_cast<double>(kM + kC + kF);
  return {N, Width, kM + kC + kF, flops, ns[ns.size() / 2], ns[ns.size() * 99 / 100]};
}

#define SSLBPINN_SCALING_ROWS(X) X(1, 7) X(2, 7) X(3, 7) X(6, 7) X(7, 7) X(2, 16) X(2, 32) X(6, 16) X(6, 32)
#define SSLBPINN_EXTERN_ROW(n, w) extern template Row time_step<n, w>();
SSLBPINN_SCALING_ROWS(SSLBPINN_EXTERN_ROW)
#undef SSLBPINN_EXTERN_ROW

}  // namespace sslbpinn::bench
