// SPDX-License-Identifier: Apache-2.0
// The closed loop on the paper's set-up (and on a three-link arm) tracks, with bounds taken from
// measured runs (see the comments at each bound).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/planar_arm.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace {

using namespace sslbpinn;

// Bounds from measured runs (seed 0, 60 dB noise on the two-link arm, none on the three-link):
// RMS |e| over the last 10 s was 4.1e-4 rad (SS-LbPINN) and 3.1e-4 rad (baseline) on the paper's
// set-up and 1.5e-3 rad on the three-link arm; max |Etilde| after the first second 0.012 and
// 0.025. The bounds leave a factor of about four for other seeds and platforms' rounding.
constexpr double kBoundRmsELast10 = 2e-3;        // [rad]
constexpr double kBoundRmsELast10ThreeLink = 6e-3;  // [rad]
constexpr double kBoundEtildeAfter1s = 0.1;

struct Result {
  double rms_e_first10 = 0, rms_e_last10 = 0, rms_etilde = 0, max_etilde_after1 = 0, max_theta = 0;
  double t_near_bound = -1.0;  // [s] when a weight norm first passed 0.9 theta_bar (-1: never)
  bool finite = true;
};

template <int N, typename Plant>
Result run(const Plant& plant_model, core::Method method, std::uint64_t seed, double snr_db,
           const core::Vec<N>& q0, double duration = 50.0, double sigma = 0.0) {
  using Ctl = core::Controller<N>;
  core::ControllerConfig<N> cfg;
  cfg.method = method;
  cfg.sigma_modification = sigma;
  static Ctl c;
  c = Ctl(cfg);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  typename Ctl::Weights w;
  for (Eigen::Index i = 0; i < w.M.size(); ++i) w.M(i) = u(rng);
  for (Eigen::Index i = 0; i < w.C.size(); ++i) w.C(i) = u(rng);
  for (Eigen::Index i = 0; i < w.F.size(); ++i) w.F(i) = u(rng);
  c.reset(w);
  sim::RigidBodySim<Plant> plant(plant_model, q0);
  sim::MeasurementNoise<N> noise(snr_db, seed + 1000);
  const core::PaperTrajectory<N> traj;
  const double dt = 1e-3;
  const int ticks = static_cast<int>(std::lround(duration / dt));
  Result r;
  double s_first = 0, s_last = 0, s_et = 0;
  int n_first = 0, n_last = 0;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    core::JointState<N> m{plant.q(), plant.qd()};
    if (snr_db > 0) m = {noise.apply(plant.q(), 0), noise.apply(plant.qd(), 1)};
    const core::DesiredSample<N> d = traj.sample(t);
    const core::Vec<N> tau = c.step(m, d, dt);
    const double e2 = (plant.q() - d.q).squaredNorm();
    if (t < 10.0) { s_first += e2; ++n_first; }
    if (t >= duration - 10.0) { s_last += e2; ++n_last; }
    s_et += c.diagnostics().etilde * c.diagnostics().etilde;
    if (t >= 1.0) r.max_etilde_after1 = std::max(r.max_etilde_after1, std::abs(c.diagnostics().etilde));
    r.finite = r.finite && tau.allFinite();
    plant.step(tau, dt);
    r.max_theta = std::max({r.max_theta, c.weights().M.norm(), c.weights().C.norm(), c.weights().F.norm()});
    if (r.t_near_bound < 0.0 && r.max_theta > 0.9 * cfg.bound_M.theta_bar) r.t_near_bound = t;
  }
  r.rms_e_first10 = std::sqrt(s_first / n_first);
  r.rms_e_last10 = std::sqrt(s_last / n_last);
  r.rms_etilde = std::sqrt(s_et / ticks);
  return r;
}

void report(const Result& r) {
  ::testing::Test::RecordProperty("rms_e_first10", std::to_string(r.rms_e_first10));
  ::testing::Test::RecordProperty("rms_e_last10", std::to_string(r.rms_e_last10));
  ::testing::Test::RecordProperty("rms_etilde", std::to_string(r.rms_etilde));
  std::printf("rms_e first 10 s %.5f, last 10 s %.5f rad; rms Etilde %.5f, max |Etilde| after 1 s %.5f; max |theta| %.3f"
              " (0.9 theta_bar at %.1f s)\n",
              r.rms_e_first10, r.rms_e_last10, r.rms_etilde, r.max_etilde_after1, r.max_theta, r.t_near_bound);
}

TEST(ClosedLoop, PaperSetUpTracksWithSsLbPinn) {
  const Result r = run<2>(sim::TwoLinkArm{}, core::Method::sslbpinn, 0, 60.0, core::Vec<2>(0.4, -0.3));
  report(r);
  ASSERT_TRUE(r.finite);
  EXPECT_LT(r.rms_e_last10, kBoundRmsELast10);
  EXPECT_LT(r.rms_e_last10, 0.5 * r.rms_e_first10);
  EXPECT_LT(r.max_etilde_after1, kBoundEtildeAfter1s);
  EXPECT_LT(r.max_theta, 50.0);
}

TEST(ClosedLoop, PaperSetUpTracksWithBaseline) {
  const Result r = run<2>(sim::TwoLinkArm{}, core::Method::baseline, 0, 60.0, core::Vec<2>(0.4, -0.3));
  report(r);
  ASSERT_TRUE(r.finite);
  EXPECT_LT(r.rms_e_last10, kBoundRmsELast10);
}

TEST(ClosedLoop, ThreeLinkArmConverges) {
  const Result r = run<3>(sim::three_link_arm(), core::Method::sslbpinn, 0, 0.0, core::Vec<3>(0.4, -0.3, 0.2));
  report(r);
  ASSERT_TRUE(r.finite);
  EXPECT_LT(r.rms_e_last10, kBoundRmsELast10ThreeLink);
  EXPECT_LT(r.rms_e_last10, 0.5 * r.rms_e_first10);
  EXPECT_LT(r.max_etilde_after1, kBoundEtildeAfter1s);
}

// Over long runs the paper's laws let the weights drift to the projection bound, where the
// prediction error leaves its band; sigma-modification bounds the drift (docs/math.md, section 7).
TEST(ClosedLoop, LongRunDriftsToTheBoundWithoutSigmaModificationAndStaysBoundedWithIt) {
  const double duration = 1200.0;
  const Result paper = run<2>(sim::TwoLinkArm{}, core::Method::sslbpinn, 0, 60.0, core::Vec<2>(0.4, -0.3), duration);
  const Result sigma =
      run<2>(sim::TwoLinkArm{}, core::Method::sslbpinn, 0, 60.0, core::Vec<2>(0.4, -0.3), duration, 1e-3);
  report(paper);
  report(sigma);
  // The paper's laws: a weight norm reaches the bound (0.9 theta_bar after about 930 s), and riding
  // it the prediction error leaves its band: max |Etilde| 0.7 to 2.8 over seeds 0-5 where the
  // bound is reached, against 0.012 without. Whether the loop then diverges for good (NaN, or
  // the firmware's torque limit) is chaotic: it changes with the seed and with the rounding of
  // the build, so it is not asserted.
  EXPECT_GT(paper.t_near_bound, 0.0);
  EXPECT_TRUE(!paper.finite || paper.max_theta > 0.999 * 50.0) << paper.max_theta;
  EXPECT_TRUE(!paper.finite || paper.max_etilde_after1 > 5.0 * kBoundEtildeAfter1s) << paper.max_etilde_after1;
  ASSERT_TRUE(sigma.finite);
  EXPECT_LT(sigma.max_theta, 12.0);
  EXPECT_LT(sigma.t_near_bound, 0.0);
  EXPECT_LT(sigma.rms_e_last10, kBoundRmsELast10);
}

}  // namespace
