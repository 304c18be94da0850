// SPDX-License-Identifier: Apache-2.0
// The core's fixed-size step against the literal dynamic-size form (explicit Kronecker products,
// Jacobians and their time derivatives as matrices): the same tau and weights to 1e-12, both
// methods, for the paper's two-link arm and a three-link arm.
#include "literal_controller.hpp"

#include <gtest/gtest.h>

#include <random>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/planar_arm.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace {

using namespace sslbpinn;

template <typename V>
double relative(const V& a, const Eigen::VectorXd& b) {
  double d2 = 0.0;
  for (Eigen::Index i = 0; i < b.size(); ++i) d2 += (a(i) - b(i)) * (a(i) - b(i));
  return std::sqrt(d2) / std::max(1e-300, b.norm());
}

template <int N, typename Plant>
void expect_literal_agrees(const Plant& arm, core::Method method, const core::Vec<N>& q0) {
  using Ctl = core::Controller<N>;
  typename Ctl::Weights w;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Eigen::Index i = 0; i < w.M.size(); ++i) w.M(i) = u(rng);
  for (Eigen::Index i = 0; i < w.C.size(); ++i) w.C(i) = u(rng);
  for (Eigen::Index i = 0; i < w.F.size(); ++i) w.F(i) = u(rng);
  core::ControllerConfig<N> cfg;
  cfg.method = method;
  Ctl ctl(cfg);
  ctl.reset(w);
  bench::LiteralController lit(N, method == core::Method::sslbpinn, Eigen::VectorXd(cfg.gains.xi));
  ASSERT_EQ(lit.params_M(), Ctl::NetM::kParams);
  ASSERT_EQ(lit.params_C(), Ctl::NetC::kParams);
  ASSERT_EQ(lit.params_F(), Ctl::NetF::kParams);
  lit.reset(w.M, w.C, w.F);

  sim::RigidBodySim<Plant> plant(arm, q0);
  core::PaperTrajectory<N> traj;
  const double dt = 1e-3;
  double worst_tau = 0.0, worst_theta = 0.0, ehat_diff = 0.0, ehat_size = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * dt;
    const core::DesiredSample<N> d = traj.sample(t);
    const core::Vec<N> tau = ctl.step({plant.q(), plant.qd()}, d, dt);
    const Eigen::VectorXd tau_lit = lit.step(plant.q(), plant.qd(), d.q, d.qd, d.qdd, dt);
    worst_tau = std::max(worst_tau, relative(tau, tau_lit));
    const typename Ctl::Weights now = ctl.weights();
    worst_theta = std::max({worst_theta, relative(now.M, lit.theta_M()), relative(now.C, lit.theta_C()),
                            relative(now.F, lit.theta_F())});
    ehat_diff = std::max(ehat_diff, std::abs(ctl.ehat() - lit.ehat()));
    ehat_size = std::max(ehat_size, std::abs(lit.ehat()));
    plant.step(tau, dt);
  }
  EXPECT_LT(worst_tau, 1e-12);
  EXPECT_LT(worst_theta, 1e-12);
  // Ehat crosses zero: its difference relative to its size over the run.
  EXPECT_GT(ehat_size, 0.0);
  EXPECT_LT(ehat_diff, 1e-12 * ehat_size);
  // The weights did move: the comparison is not of two untouched copies.
  EXPECT_GT((ctl.weights().M - w.M).norm(), 1e-3);
}

TEST(LiteralController, AgreesWithTheCoreOnThePapersArmForBothMethods) {
  expect_literal_agrees<2>(sim::TwoLinkArm{}, core::Method::sslbpinn, core::Vec<2>(0.4, -0.3));
  expect_literal_agrees<2>(sim::TwoLinkArm{}, core::Method::baseline, core::Vec<2>(0.4, -0.3));
}

TEST(LiteralController, AgreesWithTheCoreOnAThreeLinkArm) {
  expect_literal_agrees<3>(sim::three_link_arm(), core::Method::sslbpinn, core::Vec<3>(0.3, -0.2, 0.1));
}

}  // namespace
