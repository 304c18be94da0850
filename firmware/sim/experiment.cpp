// The closed loop of the paper's simulation: controller, two-link plant, noise and metrics.
#include "experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace sslbpinn::simapp {
namespace {

using Ctl = core::Controller<2>;
using V2 = core::Vec<2>;
using M2 = core::Mat<2>;

template <typename Theta>
void to_theta(const std::vector<double>& v, Theta& th) {
  if (v.size() != static_cast<std::size_t>(th.size()))
    throw std::invalid_argument("weight vector of " + std::to_string(v.size()) + " values, expected " +
                                std::to_string(th.size()));
  for (Eigen::Index i = 0; i < th.size(); ++i) th(i) = v[static_cast<std::size_t>(i)];
}

template <typename Theta>
std::vector<double> from_theta(const Theta& th) {
  return std::vector<double>(th.data(), th.data() + th.size());
}

std::array<double, 2> arr(const V2& v) { return {v(0), v(1)}; }

}  // namespace

firmware::WeightCounts weight_counts(bool gravity_net) noexcept {
  return {static_cast<std::size_t>(Ctl::NetM::kParams), static_cast<std::size_t>(Ctl::NetC::kParams),
          static_cast<std::size_t>(Ctl::NetF::kParams),
          gravity_net ? static_cast<std::size_t>(Ctl::NetG::kParams) : std::size_t{0}};
}

firmware::WeightSet initial_weights(std::uint64_t seed, double bound, bool gravity_net) {
  std::mt19937_64 rng(seed);
  const auto draw = [&](std::size_t n) {
    std::vector<double> v(n);
    for (double& x : v) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      x = -bound + 2.0 * bound * u;
    }
    return v;
  };
  const firmware::WeightCounts n = weight_counts(true);
  firmware::WeightSet w;
  w.M = draw(n.M);
  w.C = draw(n.C);
  w.F = draw(n.F);
  w.G = draw(n.G);
  if (!gravity_net) w.G.clear();
  return w;
}

std::uint64_t noise_seed(std::uint64_t seed) noexcept {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

RunResult run_experiment(const firmware::RuntimeConfig& config, const RunRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  const firmware::SimulationOptions& so = config.simulation;
  core::ControllerConfig<2> cc = config.controller;
  cc.method = request.method;

  // About 20 KB of state, and the exact_solve scratch matrix (kappa_M^2 doubles) when that
  // option is chosen: kept off the thread's stack.
  auto ctl = std::make_unique<Ctl>(cc);
  std::unique_ptr<Ctl::LoopSolveWorkspace> loop_ws;
  if (cc.algebraic_loop == core::AlgebraicLoop::exact_solve) {
    loop_ws = std::make_unique<Ctl::LoopSolveWorkspace>();
    ctl->attach_loop_solve_workspace(loop_ws.get());
  }
  {
    const firmware::WeightSet w0 =
        request.initial ? *request.initial : initial_weights(request.seed, so.weight_init_bound, cc.gravity_net);
    Ctl::Weights w;
    to_theta(w0.M, w.M);
    to_theta(w0.C, w.C);
    to_theta(w0.F, w.F);
    if (cc.gravity_net) to_theta(w0.G, w.G);
    ctl->reset(w);
  }

  const sim::TwoLinkArm arm(config.plant);
  sim::RigidBodySim<sim::TwoLinkArm> plant(arm, V2(so.q0[0], so.q0[1]), V2(so.qd0[0], so.qd0[1]));
  core::PaperTrajectory<2>::Options to;
  to.literal_typo = so.literal_typo;
  const core::PaperTrajectory<2> traj(to);
  sim::MeasurementNoise<2> noise(so.snr_db, noise_seed(request.seed));

  const double dt = 1.0 / so.rate;
  const long ticks = std::lround(so.duration * so.rate);
  const auto window = static_cast<std::size_t>(std::max(1L, std::lround(so.qdd_average_window * so.rate)));
  TrailingMean qdd_mean(window, 2);

  RunResult res;
  res.method = request.method;
  res.seed = request.seed;
  if (request.trace) res.trace.reserve(static_cast<std::size_t>(ticks));
  RmsAccumulator acc;
  RmsValues block_sum{};
  std::array<double, 4> block_theta{};
  long block_n = 0;
  Metrics& m = res.metrics;

  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * dt;
    const V2 q = plant.q(), qd = plant.qd();
    core::JointState<2> meas{q, qd};
    if (so.noise) {
      meas.q = noise.apply(q, 0);
      meas.qd = noise.apply(qd, 1);
    }
    const core::DesiredSample<2> d = traj.sample(t);
    const Ctl::Weights& w = ctl->weights();
    const std::array<double, 4> theta{w.M.norm(), w.C.norm(), w.F.norm(), cc.gravity_net ? w.G.norm() : 0.0};
    for (std::size_t i = 0; i < 4; ++i) m.max_theta_norm_net[i] = std::max(m.max_theta_norm_net[i], theta[i]);

    const V2 tau = ctl->step(meas, d, dt);
    const Ctl::Diagnostics& D = ctl->diagnostics();

    // f~ = (M - Phi_M) qdd + (C - Phi_C) qd + (F - Phi_F) + (G - Phi_G) at the true state
    // (G and Phi_G are zero on the planar arm without a gravity network).
    const V2 qdd = plant.acceleration(q, qd, tau);
    const std::vector<double>& avg = qdd_mean.push(qdd.data());
    const V2 qdd_avg(avg[0], avg[1]);
    const M2 dM = arm.M(q) - core::unvec<2>(D.phi_M);
    const M2 dC = arm.C(q, qd) - core::unvec<2>(D.phi_C);
    const V2 dF = arm.F(qd) - D.phi_F;
    const V2 rest = dC * qd + dF + (arm.G(q) - D.phi_G);
    const V2 e = q - d.q;

    RmsValues n;
    n[static_cast<std::size_t>(Rms::e)] = e.norm();
    n[static_cast<std::size_t>(Rms::tau)] = tau.norm();
    n[static_cast<std::size_t>(Rms::ftilde)] = (dM * qdd + rest).norm();
    n[static_cast<std::size_t>(Rms::ftilde_avg)] = (dM * qdd_avg + rest).norm();
    n[static_cast<std::size_t>(Rms::ftilde_des)] = (dM * d.qdd + rest).norm();
    n[static_cast<std::size_t>(Rms::M)] = dM.norm();
    n[static_cast<std::size_t>(Rms::C)] = dC.norm();
    n[static_cast<std::size_t>(Rms::F)] = dF.norm();
    n[static_cast<std::size_t>(Rms::Etilde)] = std::abs(D.etilde);
    n[static_cast<std::size_t>(Rms::skew)] = std::abs(D.skew_residual);
    acc.add(n);

    if (request.trace)
      res.trace.push_back({t, arr(q), arr(qd), arr(d.q), arr(e), arr(D.r), arr(tau), D.etilde,
                           D.skew_residual, theta, n});
    if (request.plot_block_ticks > 0) {
      for (std::size_t i = 0; i < kRmsCount; ++i) block_sum[i] += n[i];
      for (std::size_t i = 0; i < 4; ++i) block_theta[i] += theta[i];
      if (++block_n == request.plot_block_ticks || k + 1 == ticks) {
        PlotRow row{t + dt, {}, {}};
        for (std::size_t i = 0; i < kRmsCount; ++i) row.norms[i] = block_sum[i] / static_cast<double>(block_n);
        for (std::size_t i = 0; i < 4; ++i) row.theta[i] = block_theta[i] / static_cast<double>(block_n);
        res.plot.push_back(row);
        block_sum = {};
        block_theta = {};
        block_n = 0;
      }
    }

    plant.step(tau, dt, so.plant_substeps);
  }

  const Ctl::Weights& wf = ctl->weights();
  const std::array<double, 4> theta_end{wf.M.norm(), wf.C.norm(), wf.F.norm(), cc.gravity_net ? wf.G.norm() : 0.0};
  for (std::size_t i = 0; i < 4; ++i) {
    m.max_theta_norm_net[i] = std::max(m.max_theta_norm_net[i], theta_end[i]);
    m.max_theta_norm = std::max(m.max_theta_norm, m.max_theta_norm_net[i]);
  }
  m.rms = acc.rms();
  m.ticks = acc.count();
  const Ctl::Counters& c = ctl->counters();
  m.projection_hits = c.M.active + c.C.active + c.F.active + c.G.active;
  m.projection_clips = c.M.clipped + c.C.clipped + c.F.clipped + c.G.clipped;
  m.loop_not_contracting = c.loop_not_contracting;

  res.final_weights.M = from_theta(wf.M);
  res.final_weights.C = from_theta(wf.C);
  res.final_weights.F = from_theta(wf.F);
  if (cc.gravity_net) res.final_weights.G = from_theta(wf.G);
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace sslbpinn::simapp
