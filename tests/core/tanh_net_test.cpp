// SPDX-License-Identifier: Apache-2.0
// TanhNet: every derivative against central finite differences; fast products against the
// explicit reference forms.
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "sslbpinn/core/tanh_net.hpp"

namespace {

using namespace sslbpinn::core;

template <typename Net>
struct Sample {
  typename Net::Theta theta, thetadot;
  typename Net::Input x, xdot;
};

template <typename Net>
Sample<Net> draw(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sample<Net> s;
  for (auto* v : {&s.theta, &s.thetadot}) for (Eigen::Index i = 0; i < v->size(); ++i) (*v)(i) = u(rng);
  for (auto* v : {&s.x, &s.xdot}) for (Eigen::Index i = 0; i < v->size(); ++i) (*v)(i) = 1.5 * u(rng);
  s.thetadot *= 0.1;
  return s;
}

constexpr double kH = 1e-6;

template <typename Net>
void check_derivatives(unsigned seed) {
  const Sample<Net> s = draw<Net>(seed);
  using Theta = typename Net::Theta;
  // Weight Jacobian.
  const typename Net::WeightJacobian J = Net::weight_jacobian(s.theta, s.x);
  double err = 0.0;
  for (int i = 0; i < Net::kParams; ++i) {
    Theta p = s.theta, m = s.theta;
    p(i) += kH;
    m(i) -= kH;
    err = std::max(err, ((Net::forward(p, s.x) - Net::forward(m, s.x)) / (2 * kH) - J.col(i)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(err, 1e-7) << "weight Jacobian";
  // Input Jacobian.
  const typename Net::InputJacobian Jx = Net::input_jacobian(s.theta, s.x);
  err = 0.0;
  for (int i = 0; i < Net::kIn; ++i) {
    typename Net::Input p = s.x, m = s.x;
    p(i) += kH;
    m(i) -= kH;
    err = std::max(err, ((Net::forward(s.theta, p) - Net::forward(s.theta, m)) / (2 * kH) - Jx.col(i)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(err, 1e-7) << "input Jacobian";
  // d/dt J along (xdot, thetadot): central difference of J along the path.
  const typename Net::WeightJacobian Jd = Net::weight_jacobian_dot(s.theta, s.x, s.xdot, s.thetadot);
  const typename Net::WeightJacobian fd =
      (Net::weight_jacobian(s.theta + kH * s.thetadot, s.x + kH * s.xdot) -
       Net::weight_jacobian(s.theta - kH * s.thetadot, s.x - kH * s.xdot)) / (2 * kH);
  EXPECT_LT((Jd - fd).cwiseAbs().maxCoeff(), 1e-7) << "Jacobian time derivative";
  EXPECT_GT(Jd.cwiseAbs().maxCoeff(), 1e-3);  // the check is not vacuous
}

TEST(TanhNetDerivatives, MatchFiniteDifferencesNetM) { check_derivatives<TanhNet<2, 4>>(1); }
TEST(TanhNetDerivatives, MatchFiniteDifferencesNetC) { check_derivatives<TanhNet<4, 4>>(2); }
TEST(TanhNetDerivatives, MatchFiniteDifferencesNetF) { check_derivatives<TanhNet<2, 2>>(3); }
TEST(TanhNetDerivatives, MatchFiniteDifferencesBiasInside) {
  check_derivatives<TanhNet<2, 4, 7, 3, BiasNode::inside>>(4);
}

TEST(TanhNetShapes, ParameterCountsOfThePaper) {
  EXPECT_EQ((TanhNet<2, 4>::kParams), 165);
  EXPECT_EQ((TanhNet<4, 4>::kParams), 179);
  EXPECT_EQ((TanhNet<2, 2>::kParams), 149);
  EXPECT_EQ((TanhNet<2, 4, 7, 3, BiasNode::inside>::kParams), 147);
  EXPECT_EQ((TanhNet<4, 4, 7, 3, BiasNode::inside>::kParams), 161);
  EXPECT_EQ((TanhNet<2, 2, 7, 3, BiasNode::inside>::kParams), 133);
}

// The seeds u and w of the products, U(-1, 1).
template <typename Net>
std::pair<typename Net::Output, typename Net::Output> draw_seeds(unsigned seed) {
  std::mt19937 rng(seed + 100);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  typename Net::Output a, b;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    a(i) = u(rng);
    b(i) = u(rng);
  }
  return {a, b};
}

template <typename Net>
void check_fast_products(unsigned seed) {
  const Sample<Net> s = draw<Net>(seed);
  const auto [a, b] = draw_seeds<Net>(seed);
  typename Net::Cache c;
  Net::forward(s.theta, s.x, c);
  typename Net::Theta g;
  Net::jacobian_transpose_times(s.theta, c, a, g);
  const typename Net::WeightJacobian J = Net::weight_jacobian(s.theta, s.x);
  const typename Net::Theta ref = J.transpose() * a;
  EXPECT_LT((g - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff(), 1e-14);

  typename Net::Tangent t;
  Net::tangent(s.theta, c, s.xdot, &s.thetadot, t);
  Net::fused_adaptation_product(s.theta, &s.thetadot, c, t, a, b, g);
  const typename Net::Theta ref2 =
      ref + Net::weight_jacobian_dot(s.theta, s.x, s.xdot, s.thetadot).transpose() * b;
  EXPECT_LT((g - ref2).cwiseAbs().maxCoeff() / ref2.cwiseAbs().maxCoeff(), 1e-14);

  // The tangent's output: (dPhi/dx) xdot + J thetadot.
  const typename Net::Output ty = Net::input_jacobian(s.theta, s.x) * s.xdot + J * s.thetadot;
  EXPECT_LT((t.y - ty).cwiseAbs().maxCoeff() / ty.cwiseAbs().maxCoeff(), 1e-14);
}

// The monitor's split: the two tangents sum to the whole one, and the split sweep's grad and hv
// are the fused products along the sum and along the weight part (with u = 0), against the
// explicit dJ/dt.
template <typename Net>
void check_split_products(unsigned seed) {
  const Sample<Net> s = draw<Net>(seed);
  const auto [a, b] = draw_seeds<Net>(seed);
  typename Net::Cache c;
  Net::forward(s.theta, s.x, c);
  typename Net::Tangent t, tx, tw;
  Net::tangent(s.theta, c, s.xdot, &s.thetadot, t);
  Net::tangent_split(s.theta, c, s.xdot, s.thetadot, tx, tw);
  const auto rel = [](const auto& v, const auto& ref) { return (v - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff(); };
  EXPECT_LT(rel(tx.phi + tw.phi, t.phi), 1e-14);
  EXPECT_LT(rel(tx.y + tw.y, t.y), 1e-14);
  const typename Net::Output jx = Net::input_jacobian(s.theta, s.x) * s.xdot;
  EXPECT_LT(rel(tx.y, jx), 1e-14);
  EXPECT_LT(rel(tw.y, typename Net::Output(Net::weight_jacobian(s.theta, s.x) * s.thetadot)), 1e-14);

  typename Net::Theta grad, hv;
  Net::fused_adaptation_product_split(s.theta, s.thetadot, c, tx, tw, a, b, grad, hv);
  const typename Net::Theta ref_grad = Net::weight_jacobian(s.theta, s.x).transpose() * a +
                                       Net::weight_jacobian_dot(s.theta, s.x, s.xdot, s.thetadot).transpose() * b;
  const typename Net::Input zero = Net::Input::Zero();
  const typename Net::Theta ref_hv = Net::weight_jacobian_dot(s.theta, s.x, zero, s.thetadot).transpose() * b;
  EXPECT_LT(rel(grad, ref_grad), 1e-14);
  EXPECT_LT(rel(hv, ref_hv), 1e-14);
}

TEST(TanhNetFastProducts, SplitTangentsAndSweepNetM) { check_split_products<TanhNet<2, 4>>(31); }
TEST(TanhNetFastProducts, SplitTangentsAndSweepWideNet) { check_split_products<TanhNet<3, 9, 16>>(32); }
TEST(TanhNetFastProducts, SplitTangentsAndSweepBiasInside) {
  check_split_products<TanhNet<2, 4, 7, 3, BiasNode::inside>>(33);
}

TEST(TanhNetFastProducts, AgreeWithExplicitFormNetM) { check_fast_products<TanhNet<2, 4>>(11); }
TEST(TanhNetFastProducts, AgreeWithExplicitFormNetC) { check_fast_products<TanhNet<4, 4>>(12); }
TEST(TanhNetFastProducts, AgreeWithExplicitFormNetF) { check_fast_products<TanhNet<2, 2>>(13); }
TEST(TanhNetFastProducts, AgreeWithExplicitFormBiasInside) {
  check_fast_products<TanhNet<2, 4, 7, 3, BiasNode::inside>>(14);
}

TEST(TanhNetForward, FastTanhMatchesStdTanh) {
  const Sample<TanhNet<4, 4>> s = draw<TanhNet<4, 4>>(21);
  const auto fast = TanhNet<4, 4>::forward(s.theta, s.x);
  const auto exact = TanhNet<4, 4, 7, 3, BiasNode::appended, TanhKind::exact>::forward(s.theta, s.x);
  EXPECT_LT((fast - exact).cwiseAbs().maxCoeff() / exact.cwiseAbs().maxCoeff(), 1e-14);
  Eigen::Array<double, 8, 1> z;
  z << -800.0, -20.0, -1e-9, 0.0, 1e-9, 0.5, 20.0, 800.0;
  const Eigen::Array<double, 8, 1> f = fast_tanh(z);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(f(i), std::tanh(z(i)), 1e-15) << z(i);
}

}  // namespace
