// SPDX-License-Identifier: Apache-2.0
// The simulated arms: skew symmetry, Mdot = C + C^T, inertia bounds, and the integrator.
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "sslbpinn/sim_hal/planar_arm.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace {

using namespace sslbpinn;

template <typename Plant>
void check_structure(const Plant& p, unsigned seed) {
  constexpr int N = Plant::kJoints;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    core::Vec<N> q, qd;
    for (int i = 0; i < N; ++i) {
      q(i) = u(rng);
      qd(i) = u(rng);
    }
    const core::Mat<N> Md = p.M_dot(q, qd), C = p.C(q, qd);
    const core::Mat<N> S = Md - 2.0 * C;
    EXPECT_LT((S + S.transpose()).cwiseAbs().maxCoeff(), 1e-12) << "Mdot - 2C not skew";
    EXPECT_LT((Md - C - C.transpose()).cwiseAbs().maxCoeff(), 1e-12) << "Mdot != C + C^T";
    // Mdot itself against a central difference of M along qd.
    const double h = 1e-6;
    const core::Mat<N> fd = (p.M(q + h * qd) - p.M(q - h * qd)) / (2 * h);
    EXPECT_LT((fd - Md).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((p.M(q) - p.M(q).transpose()).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(TwoLinkArm, SkewSymmetryInClosedForm) {
  const sim::TwoLinkArm arm;
  check_structure(arm, 1);
  const core::Vec<2> q(0.3, 1.1), qd(-0.7, 2.0);
  const double k = arm.parameters().p3 * std::sin(q(1)) * (2 * qd(0) + qd(1));
  core::Mat<2> expected;
  expected << 0.0, k, -k, 0.0;
  EXPECT_LT((arm.M_dot(q, qd) - 2 * arm.C(q, qd) - expected).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(TwoLinkArm, InertiaPositiveDefiniteWithStatedBounds) {
  const sim::TwoLinkArm arm;
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i <= 3600; ++i) {
    const double q2 = -M_PI + 2 * M_PI * i / 3600.0;
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<core::Mat<2>>(arm.M(core::Vec<2>(0.0, q2))).eigenvalues();
    lo = std::min(lo, ev.minCoeff());
    hi = std::max(hi, ev.maxCoeff());
  }
  EXPECT_NEAR(lo, 0.1457, 5e-5);
  EXPECT_NEAR(hi, 4.0073, 5e-5);
}

TEST(PlanarArm, TwoLinksReduceToTheLabParameterForm) {
  sim::PlanarArm<2>::Links l{};
  l[0] = {2.0, 0.6, 0.3, 0.04, 0.0};
  l[1] = {1.2, 0.5, 0.22, 0.02, 0.0};
  const sim::PlanarArm<2> arm(l);
  sim::TwoLinkParameters p;
  p.p1 = l[0].mass * l[0].com * l[0].com + l[1].mass * (l[0].length * l[0].length + l[1].com * l[1].com) +
         l[0].inertia + l[1].inertia;
  p.p2 = l[1].mass * l[1].com * l[1].com + l[1].inertia;
  p.p3 = l[1].mass * l[0].length * l[1].com;
  const sim::TwoLinkArm lab(p);
  const core::Vec<2> q(0.4, -1.3), qd(1.5, -0.8);
  EXPECT_LT((arm.M(q) - lab.M(q)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((arm.C(q, qd) - lab.C(q, qd)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(PlanarArm, ThreeLinksChristoffelStructure) {
  const sim::PlanarArm<3> arm = sim::three_link_arm();
  check_structure(arm, 2);
  for (int i = 0; i < 100; ++i) {
    const core::Vec<3> q = 3.0 * core::Vec<3>::Random();
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<core::Mat<3>>(arm.M(q)).eigenvalues().minCoeff(), 0.0);
  }
}

TEST(RigidBodySim, ConservesEnergyWithoutFriction) {
  sim::TwoLinkParameters p;
  p.fd1 = p.fd2 = p.fs1 = p.fs2 = 0.0;
  sim::RigidBodySim<sim::TwoLinkArm> s(sim::TwoLinkArm(p), core::Vec<2>(0.4, -0.3), core::Vec<2>(1.0, -2.0));
  const auto energy = [&] { return 0.5 * s.qd().dot(s.plant().M(s.q()) * s.qd()); };
  const double e0 = energy();
  for (int k = 0; k < 5000; ++k) s.step(core::Vec<2>::Zero(), 1e-3);
  EXPECT_NEAR(energy(), e0, 1e-8 * e0);
  EXPECT_GT(std::abs(s.q()(1) + 0.3), 0.1);  // it moved
}

TEST(RigidBodySim, Rk4ConvergesAtFourthOrder) {
  const core::Vec<2> q0(0.4, -0.3), tau(3.0, -1.0);
  const auto run = [&](int substeps) {
    sim::RigidBodySim<sim::TwoLinkArm> s(sim::TwoLinkArm{}, q0);
    for (int k = 0; k < 100; ++k) s.step(tau, 1e-2, substeps);
    return s.q();
  };
  const core::Vec<2> ref = run(64);
  const double e1 = (run(1) - ref).norm(), e2 = (run(2) - ref).norm();
  const double order = std::log2(e1 / e2);  // 4 asymptotically
  EXPECT_GT(order, 3.5);
  EXPECT_LT(order, 4.6);
}

}  // namespace
