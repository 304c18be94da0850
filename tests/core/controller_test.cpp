// SPDX-License-Identifier: Apache-2.0
// Controller: baseline vs SS-LbPINN paths, algebraic-loop strategies, options and validation.
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace {

using namespace sslbpinn;
using Ctl = core::Controller<2>;

Ctl::Weights uniform_weights(std::uint64_t seed, double scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  Ctl::Weights w;
  for (Eigen::Index i = 0; i < w.M.size(); ++i) w.M(i) = u(rng);
  for (Eigen::Index i = 0; i < w.C.size(); ++i) w.C(i) = u(rng);
  for (Eigen::Index i = 0; i < w.F.size(); ++i) w.F(i) = u(rng);
  for (Eigen::Index i = 0; i < w.G.size(); ++i) w.G(i) = u(rng);
  return w;
}

template <typename V>
bool bitwise_equal(const V& a, const V& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// Runs the paper's closed loop for `ticks` ticks and returns the controller.
Ctl run(const core::ControllerConfig<2>& cfg, int ticks, std::uint64_t seed = 0) {
  Ctl c(cfg);
  c.reset(uniform_weights(seed));
  sim::RigidBodySim<sim::TwoLinkArm> plant(sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3));
  const core::PaperTrajectory<2> traj;
  for (int k = 0; k < ticks; ++k) plant.step(c.step({plant.q(), plant.qd()}, traj.sample(k * 1e-3), 1e-3), 1e-3);
  return c;
}

TEST(Controller, BaselineEqualsSsLbPinnWithPredictionErrorTermsOff) {
  core::ControllerConfig<2> base;
  base.method = core::Method::baseline;
  core::ControllerConfig<2> ss;
  ss.prediction_error_feedback = false;
  const Ctl a = run(base, 3000), b = run(ss, 3000);
  EXPECT_TRUE(bitwise_equal(a.weights().M, b.weights().M));
  EXPECT_TRUE(bitwise_equal(a.weights().C, b.weights().C));
  EXPECT_TRUE(bitwise_equal(a.weights().F, b.weights().F));
  EXPECT_TRUE(bitwise_equal(a.diagnostics().tau, b.diagnostics().tau));
  EXPECT_EQ(a.ehat(), b.ehat());  // the shadow filter runs identically
  // With the terms on the two methods really differ.
  const Ctl c = run(core::ControllerConfig<2>{}, 3000);
  EXPECT_GT((c.weights().C - a.weights().C).norm(), 1e-6);
}

// sigma-modification takes sigma Gamma_i theta_i off each rate before the projection: one step
// from the same state differs from the paper's by exactly -dt sigma Gamma_i theta_i (the
// projection inactive well inside theta_bar), for both methods.
TEST(Controller, SigmaModificationSubtractsSigmaGammaThetaFromEachRate) {
  for (const core::Method method : {core::Method::sslbpinn, core::Method::baseline}) {
    core::ControllerConfig<2> paper;
    paper.method = method;
    const Ctl warm = run(paper, 500);  // a state from the closed loop (rates, Ehat) shared by both
    core::ControllerConfig<2> leaky = paper;
    leaky.sigma_modification = 0.01;
    Ctl a = warm, b = warm;
    b.configure(leaky);
    const Ctl::Weights w0 = warm.weights();
    const core::JointState<2> m{core::Vec<2>(0.3, -0.1), core::Vec<2>(0.5, 0.2)};
    const core::DesiredSample<2> d{core::Vec<2>(0.2, 0.1), core::Vec<2>(0.4, 0.3), core::Vec<2>(-0.5, 0.6)};
    const double dt = 1e-3;
    (void)a.step(m, d, dt);
    (void)b.step(m, d, dt);
    const core::Gains<2>& g = paper.gains;
    const auto expect_leak = [&](const auto& pa, const auto& pb, const auto& theta, double gamma, const char* net) {
      const auto expected = (-dt * leaky.sigma_modification * gamma * theta).eval();
      EXPECT_LT((pb - pa - expected).norm(), 1e-9 * expected.norm()) << net;  // rounding of theta + dt rate
      EXPECT_GT(expected.norm(), 1e-7) << net;
    };
    expect_leak(a.weights().M, b.weights().M, w0.M, g.gamma_M, "M");
    expect_leak(a.weights().C, b.weights().C, w0.C, g.gamma_C, "C");
    expect_leak(a.weights().F, b.weights().F, w0.F, g.gamma_F, "F");
    // The torque of the step is computed before the update: the same.
    EXPECT_EQ(a.diagnostics().tau, b.diagnostics().tau);
  }
}

TEST(Controller, AlgebraicLoopStrategiesAgreeWhereTheLoopContracts) {
  // A mid-run state of the paper's set-up, then one tick with each strategy from the same state.
  core::ControllerConfig<2> cfg;
  const Ctl base = run(cfg, 1500);
  const core::JointState<2> m{core::Vec<2>(0.3, -0.1), core::Vec<2>(0.9, -1.2)};
  const core::DesiredSample<2> d = core::PaperTrajectory<2>{}.sample(1.5);
  static Ctl::LoopSolveWorkspace ws;
  const auto tick = [&](const Ctl& from, core::AlgebraicLoop mode, int iters) {
    Ctl c = from;
    c.attach_loop_solve_workspace(&ws);
    core::ControllerConfig<2> k = cfg;
    k.algebraic_loop = mode;
    k.fixed_point_iterations = iters;
    c.configure(k);
    c.step(m, d, 1e-3);
    return std::pair<Ctl::NetM::Theta, Ctl::Counters>(c.weight_rates().M, c.counters());
  };
  const auto [exact, ce] = tick(base, core::AlgebraicLoop::exact_solve, 1);
  const auto [fp, cf] = tick(base, core::AlgebraicLoop::fixed_point, 30);
  const auto [prev, cp] = tick(base, core::AlgebraicLoop::previous_tick, 1);
  EXPECT_EQ(ce.loop_solve_singular, 0);
  EXPECT_EQ(ce.loop_solve_unavailable, 0);
  EXPECT_EQ(cf.loop_not_contracting, base.counters().loop_not_contracting);
  // The fixed point converges to the exact solution ...
  EXPECT_LT((fp - exact).norm() / exact.norm(), 1e-12);
  // ... which is a fixed point of the previous-tick scheme.
  Ctl seeded = base;
  seeded.set_prediction_state(base.ehat(), exact);
  const auto [prev_at_exact, cs] = tick(seeded, core::AlgebraicLoop::previous_tick, 1);
  EXPECT_LT((prev_at_exact - exact).norm() / exact.norm(), 1e-12);
  // From last tick's rate the one-step scheme differs, but only slightly on the paper's set-up.
  const double prev_gap = (prev - exact).norm() / exact.norm();
  std::printf("previous_tick vs exact_solve: relative difference %.3e\n", prev_gap);
  EXPECT_GT(prev_gap, 1e-9);
  EXPECT_LT(prev_gap, 0.05);
  // Without a workspace exact_solve says so and falls back to the previous-tick scheme.
  Ctl bare = base;
  core::ControllerConfig<2> k = cfg;
  k.algebraic_loop = core::AlgebraicLoop::exact_solve;
  bare.configure(k);
  bare.step(m, d, 1e-3);
  EXPECT_EQ(bare.counters().loop_solve_unavailable, 1);
  EXPECT_LT((bare.weight_rates().M - prev).norm() / prev.norm(), 1e-12);
}

TEST(Controller, LoopGainMonitorFlagsANonContractingLoop) {
  // Large weights and a large Etilde make Gamma_M |H_w| exceed one.
  core::ControllerConfig<2> cfg;
  cfg.gains.gamma_M = 50.0;
  Ctl c(cfg);
  c.reset(uniform_weights(7, 3.0));
  c.set_prediction_state(-2.0, 0.5 * Ctl::NetM::Theta::Ones());
  const core::JointState<2> m{core::Vec<2>(0.3, -0.1), core::Vec<2>(0.9, -1.2)};
  c.step(m, core::PaperTrajectory<2>{}.sample(1.0), 1e-3);
  EXPECT_GE(c.diagnostics().loop_gain, 1.0);
  EXPECT_EQ(c.counters().loop_not_contracting, 1);
  // The paper's set-up stays contracting.
  const Ctl p = run(core::ControllerConfig<2>{}, 2000);
  EXPECT_EQ(p.counters().loop_not_contracting, 0);
  EXPECT_GT(p.diagnostics().loop_gain, 0.0);
  EXPECT_LT(p.diagnostics().loop_gain, 1.0);
}

TEST(Controller, SignOfZeroIsZeroAndSmoothingIsAnOption) {
  core::ControllerConfig<2> cfg;
  cfg.gains.k1 = 0.0 + 1.0;
  Ctl c(cfg);
  c.reset(Ctl::Weights{});
  // q = q_d and qd = qd_d: r = 0, so the sliding term vanishes with sgn(0) = 0.
  const core::DesiredSample<2> d = core::PaperTrajectory<2>{}.sample(2.0);
  c.step({d.q, d.qd}, d, 1e-3);
  EXPECT_EQ(c.diagnostics().tau, core::Vec<2>::Zero());
  // A small r: exact sgn applies the full sliding gain, tanh(r/eps) only a fraction of it.
  const core::JointState<2> m{d.q + core::Vec<2>(1e-4, 1e-4), d.qd};
  Ctl exact(cfg);
  exact.reset(Ctl::Weights{});
  exact.step(m, d, 1e-3);
  cfg.sign = core::SignFunction::smooth;
  cfg.sign_epsilon = 0.01;
  Ctl smooth(cfg);
  smooth.reset(Ctl::Weights{});
  smooth.step(m, d, 1e-3);
  const double r = 3.8e-4;
  const double sliding = 0.5 + 0.5 * (d.qd - 3.8 * core::Vec<2>::Constant(1e-4)).norm() + 0.3 * d.qdd.norm();
  EXPECT_NEAR(exact.diagnostics().tau(0), -1.0 * r - 1e-4 - sliding, 1e-12);
  EXPECT_NEAR(smooth.diagnostics().tau(0), -1.0 * r - 1e-4 - sliding * std::tanh(r / 0.01), 1e-12);
}

TEST(Controller, ScalarTermsReading) {
  core::ControllerConfig<2> cfg;
  Ctl a(cfg);
  cfg.scalar_terms = core::ScalarTerms::scalar;
  Ctl b(cfg);
  for (Ctl* c : {&a, &b}) {
    c->reset(Ctl::Weights{});  // zero weights: the skew residual is 0, only mu's scalar terms act
    c->set_prediction_state(0.01, Ctl::NetM::Theta::Zero());
    c->step({core::Vec<2>(0.1, 0.2), core::Vec<2>(0.3, 0.4)}, core::DesiredSample<2>{}, 1e-3);
  }
  const double mu = 186.1 * -0.01 + (1.2 + 6.5 + 2.7 * 0.5) * -1.0;
  EXPECT_NEAR(a.diagnostics().ehat_dot, 0.64 * mu, 1e-12);
  EXPECT_NEAR(b.diagnostics().ehat_dot, mu, 1e-12);
}

TEST(ControllerConfig, ValidationNamesTheFieldValueAndRange) {
  core::ControllerConfig<2> cfg;
  EXPECT_FALSE(core::validate(cfg));
  cfg.gains.k1 = -2.0;
  core::ConfigIssue i = core::validate(cfg);
  ASSERT_TRUE(i);
  EXPECT_STREQ(i.field, "gains.k1");
  EXPECT_EQ(i.value, -2.0);
  EXPECT_STREQ(i.allowed, "a number in (0, 1e6]");
  cfg = {};
  cfg.gains.gamma_C = 1e308;  // finite, but tau and the update laws overflow with it
  i = core::validate(cfg);
  ASSERT_TRUE(i);
  EXPECT_STREQ(i.field, "gains.gamma_C");
  EXPECT_EQ(i.value, 1e308);
  EXPECT_STREQ(i.allowed, "a number in [0, 1e6]");
  cfg = {};
  cfg.gains.k2 = 1e6;  // the bound itself is allowed
  EXPECT_FALSE(core::validate(cfg));
  cfg.gains.xi(0) = 1001.0;
  EXPECT_STREQ(core::validate(cfg).allowed, "numbers in (0, 1e3]");
  cfg = {};
  cfg.bound_C.theta_bar = std::nan("");
  i = core::validate(cfg);
  ASSERT_TRUE(i);
  EXPECT_STREQ(i.field, "projection.theta_bar_C");
  cfg = {};
  cfg.gains.xi(1) = 0.0;
  EXPECT_STREQ(core::validate(cfg).field, "gains.xi");
}

}  // namespace
