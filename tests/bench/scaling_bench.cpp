// SPDX-License-Identifier: Apache-2.0
// How the step scales with the arm: N = 1, 2, 3, 6 and 7 joints with the paper's nets (3 hidden
// layers of 7), and hidden widths 7, 16 and 32 at N = 2 and N = 6. Each row times every step of
// a closed loop on an N-link planar arm; the flop estimate counts 2 flops per weight and pass of
// the products and 10 per weight for the vector work.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/planar_arm.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"

namespace {

using namespace sslbpinn;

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

}  // namespace

TEST_CASE("step scaling with joints and width", "[scaling]") {
  const std::vector<Row> rows = {time_step<1, 7>(),  time_step<2, 7>(),  time_step<3, 7>(),
                                 time_step<6, 7>(),  time_step<7, 7>(),  time_step<2, 16>(),
                                 time_step<2, 32>(), time_step<6, 16>(), time_step<6, 32>()};
  std::printf("%3s %6s %8s %10s %12s %10s %10s %11s\n", "N", "width", "weights", "~flops", "median [ns]",
              "p99 [ns]", "% of 1 kHz", "% of 10 kHz");
  for (const Row& r : rows)
    std::printf("%3d %6d %8ld %10.0f %12.0f %10.0f %10.3f %11.2f\n", r.n, r.width, r.weights, r.flops, r.median_ns,
                r.p99_ns, r.median_ns / 1e4, r.median_ns / 1e3);
  CHECK(rows.front().median_ns > 0.0);
}
