// SPDX-License-Identifier: Apache-2.0
// Projection: the norm bound holds over long random runs; inside the ball it changes nothing.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "sslbpinn/core/euler_step.hpp"
#include "sslbpinn/core/projection.hpp"

namespace {

using namespace sslbpinn::core;
using V = Eigen::Matrix<double, 165, 1>;

V random_vec(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  V v;
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = scale * n(rng);
  return v;
}

TEST(Projection, IdentityInsideTheInnerBall) {
  std::mt19937_64 rng(1);
  const ProjectionBound b{10.0, 0.05};
  for (int k = 0; k < 1000; ++k) {
    V th = random_vec(rng, 1.0);
    th *= 9.4 / th.norm() * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const V tau = random_vec(rng, 3.0);
    V p = tau;
    EXPECT_FALSE(project_update(th, p, b));
    EXPECT_EQ(p, tau);
  }
}

TEST(Projection, OutwardUpdateOnTheBoundaryIsTangent) {
  std::mt19937_64 rng(2);
  const ProjectionBound b{10.0, 0.05};
  for (int k = 0; k < 1000; ++k) {
    V th = random_vec(rng, 1.0);
    th *= b.theta_bar / th.norm();
    V tau = random_vec(rng, 1.0);
    if (th.dot(tau) < 0) tau = -tau;
    V p = tau;
    EXPECT_TRUE(project_update(th, p, b));
    EXPECT_LE(th.dot(p), 1e-12 * tau.norm() * th.norm());
    EXPECT_GT(p.norm(), 0.0);
  }
}

TEST(Projection, ContinuousAcrossTheInnerRadius) {
  const ProjectionBound b{10.0, 0.05};
  V th = V::Ones();
  const V tau = V::Ones();
  V below = tau, above = tau;
  V th_lo = th * (9.5 - 1e-9) / th.norm(), th_hi = th * (9.5 + 1e-9) / th.norm();
  project_update(th_lo, below, b);
  project_update(th_hi, above, b);
  EXPECT_LT((below - above).norm(), 1e-6);
}

TEST(Projection, NormBoundHoldsOverLongRandomRuns) {
  std::mt19937_64 rng(3);
  const ProjectionBound b{5.0, 0.05};
  V th = random_vec(rng, 0.1);
  long active = 0, clipped = 0;
  double max_norm = 0.0;
  for (int k = 0; k < 200000; ++k) {
    // A persistent outward drift plus noise drives the estimate against the bound.
    V tau = 2.0 * th.normalized() + random_vec(rng, 5.0);
    active += project_update(th, tau, b);
    th += 1e-3 * tau;
    clipped += clip_to_ball(th, b);
    max_norm = std::max(max_norm, th.norm());
  }
  EXPECT_LE(max_norm, b.theta_bar * (1.0 + 1e-12));
  EXPECT_GT(active, 100000);  // the bound was actually reached and held
  EXPECT_GT(max_norm, 0.99 * b.theta_bar);
  RecordProperty("clipped", static_cast<int>(clipped));
}

}  // namespace

// The one-pass Euler step against Eigen's separate passes, on a padded size (the packet loop, with
// its blocked part and its tail) and on an odd one (the fallback).
template <int K>
void check_euler_step() {
  Eigen::Matrix<double, K, 1> w, r;
  for (int i = 0; i < K; ++i) {
    w(i) = std::sin(0.7 * i + 0.3);
    r(i) = std::cos(1.3 * i) * (i % 3 == 0 ? -2.0 : 0.5);
  }
  const Eigen::Matrix<double, K, 1> expected = w + 1e-3 * r;
  const double r2 = r.squaredNorm();
  const sslbpinn::core::EulerNorms n = sslbpinn::core::euler_step(w, r, 1e-3);
  EXPECT_LT((w - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(n.theta2, expected.squaredNorm(), 1e-13 * expected.squaredNorm());
  EXPECT_NEAR(n.thetadot2, r2, 1e-13 * r2);
}

TEST(EulerStep, OnePassAgreesWithSeparatePasses) {
  check_euler_step<168>();
  check_euler_step<8>();
  check_euler_step<40>();
  check_euler_step<165>();
}
