// SPDX-License-Identifier: Apache-2.0
// Short closed-loop runs of the paper's set-up: plausible, finite, reproducible numbers.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "experiment.hpp"

namespace {

using namespace sslbpinn;
using namespace sslbpinn::simapp;

firmware::RuntimeConfig short_run(double duration = 2.0) {
  firmware::RuntimeConfig c;
  c.simulation.duration = duration;
  return c;
}

RunResult run(const firmware::RuntimeConfig& c, core::Method m, std::uint64_t seed, bool trace = false) {
  RunRequest r;
  r.method = m;
  r.seed = seed;
  r.trace = trace;
  return run_experiment(c, r);
}

TEST(Experiment, InitialWeightsAreUniformAndSeeded) {
  const firmware::WeightSet a = firmware::draw_initial_weights(3, 1.0, 2, false), b = firmware::draw_initial_weights(3, 1.0, 2, false);
  EXPECT_EQ(a.M, b.M);
  EXPECT_EQ(a.C, b.C);
  EXPECT_EQ(a.F, b.F);
  EXPECT_TRUE(a.G.empty());
  EXPECT_EQ(a.M.size(), 165u);
  EXPECT_EQ(a.C.size(), 179u);
  EXPECT_EQ(a.F.size(), 149u);
  const firmware::WeightSet g = firmware::draw_initial_weights(3, 1.0, 2, true);
  EXPECT_EQ(g.M, a.M);  // G is drawn last, so M, C, F do not depend on it
  EXPECT_EQ(g.F, a.F);
  EXPECT_EQ(g.G.size(), 149u);
  EXPECT_NE(firmware::draw_initial_weights(4, 1.0, 2, false).M, a.M);
  double lo = 1.0, hi = -1.0, sum = 0.0;
  std::size_t n = 0;
  for (const auto* v : {&a.M, &a.C, &a.F})
    for (double x : *v) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
      sum += x;
      ++n;
    }
  EXPECT_GE(lo, -1.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_LT(lo, -0.95);
  EXPECT_GT(hi, 0.95);
  EXPECT_LT(std::abs(sum / static_cast<double>(n)), 0.1);  // mean of 493 U(-1, 1): sd 0.026
  const firmware::WeightSet s = firmware::draw_initial_weights(3, 0.5, 2, false);
  EXPECT_DOUBLE_EQ(s.M[0], 0.5 * a.M[0]);
  EXPECT_NE(firmware::noise_seed(0), firmware::noise_seed(1));
  EXPECT_NE(firmware::noise_seed(0), 0u);
}

TEST(Experiment, TwoSecondsBothMethodsArePlausibleAndDiffer) {
  const firmware::RuntimeConfig c = short_run();
  const RunResult ss = run(c, core::Method::sslbpinn, 0), bl = run(c, core::Method::baseline, 0);
  for (const RunResult* r : {&ss, &bl}) {
    const Metrics& m = r->metrics;
    EXPECT_EQ(m.ticks, 2000);
    for (double v : m.rms) EXPECT_TRUE(std::isfinite(v));
    // e(0) = |[0.4, -0.3]| = 0.5 decays at about alpha = 3.8: RMS over 2 s between 0.05 and 0.3 rad.
    EXPECT_GT(m[Rms::e], 0.05);
    EXPECT_LT(m[Rms::e], 0.3);
    EXPECT_GT(m[Rms::tau], 2.0);
    EXPECT_LT(m[Rms::tau], 60.0);
    EXPECT_GT(m[Rms::M], 0.1);
    EXPECT_LT(m[Rms::M], 20.0);
    EXPECT_GT(m[Rms::Etilde], 0.0);
    EXPECT_LT(m[Rms::Etilde], 0.1);
    EXPECT_LE(m[Rms::ftilde_avg], m[Rms::ftilde] * 1.5);
    EXPECT_GT(m.max_theta_norm, 5.0);  // initial |theta| of U(-1, 1): about sqrt(165 / 3) = 7.4
    EXPECT_LT(m.max_theta_norm, 50.0);
    EXPECT_EQ(m.projection_clips, 0);
    EXPECT_EQ(r->final_weights.M.size(), 165u);
  }
  // Same tau law, gains and initial weights: tracking alike; the C and F estimates are not.
  EXPECT_NEAR(ss.metrics[Rms::e], bl.metrics[Rms::e], 0.05 * bl.metrics[Rms::e]);
  EXPECT_NE(ss.metrics[Rms::C], bl.metrics[Rms::C]);
  EXPECT_NE(ss.metrics[Rms::skew], bl.metrics[Rms::skew]);
  EXPECT_NE(ss.final_weights.C, bl.final_weights.C);
  EXPECT_NE(ss.final_weights.M, bl.final_weights.M);
  EXPECT_EQ(ss.final_weights.F.size(), bl.final_weights.F.size());
}

TEST(Experiment, ReproducibleAndDrivenBySeedAndNoise) {
  const firmware::RuntimeConfig c = short_run(0.5);
  const RunResult a = run(c, core::Method::sslbpinn, 1), b = run(c, core::Method::sslbpinn, 1);
  EXPECT_EQ(a.metrics.rms, b.metrics.rms);
  EXPECT_EQ(a.final_weights.M, b.final_weights.M);
  EXPECT_NE(run(c, core::Method::sslbpinn, 2).metrics.rms, a.metrics.rms);

  // Given initial weights equal to the seed's draw: the same run, bit for bit.
  RunRequest r;
  r.method = core::Method::sslbpinn;
  r.seed = 1;
  r.initial = firmware::draw_initial_weights(1, 1.0, 2, false);
  EXPECT_EQ(run_experiment(c, r).metrics.rms, a.metrics.rms);
  // Given other weights with the same seed: same noise, different run.
  r.initial = firmware::draw_initial_weights(5, 1.0, 2, false);
  EXPECT_NE(run_experiment(c, r).metrics.rms, a.metrics.rms);

  firmware::RuntimeConfig quiet = c;
  quiet.simulation.noise = false;
  const RunResult q1 = run(quiet, core::Method::sslbpinn, 1);
  EXPECT_NE(q1.metrics.rms, a.metrics.rms);
  RunRequest rq;
  rq.seed = 1;
  rq.initial = firmware::draw_initial_weights(1, 1.0, 2, false);
  EXPECT_EQ(run_experiment(quiet, rq).metrics.rms, q1.metrics.rms);
}

TEST(Experiment, WithoutFeedbackSsLbPinnIsTheBaseline) {
  firmware::RuntimeConfig c = short_run(1.0);
  c.controller.prediction_error_feedback = false;
  const RunResult ss = run(c, core::Method::sslbpinn, 0), bl = run(c, core::Method::baseline, 0);
  EXPECT_EQ(ss.metrics.rms, bl.metrics.rms);
  EXPECT_EQ(ss.final_weights.C, bl.final_weights.C);
}

TEST(Experiment, TraceAgreesWithTheMetrics) {
  const firmware::RuntimeConfig c = short_run(1.0);
  const RunResult r = run(c, core::Method::sslbpinn, 0, true);
  ASSERT_EQ(r.trace.size(), 1000u);
  EXPECT_EQ(r.trace[0].t, 0.0);
  EXPECT_DOUBLE_EQ(r.trace[999].t, 0.999);
  // The true error at t = 0 is q0 - q_d(0) = (0.4, -0.3); the trace's q is the noisy measurement.
  EXPECT_EQ(r.trace[0].truth[static_cast<std::size_t>(Rms::e)], 0.5);
  EXPECT_NE(r.trace[0].q[0], 0.4);
  EXPECT_NEAR(r.trace[0].q[0], 0.4, 0.01);
  EXPECT_EQ(r.trace[0].etilde, 0.0);  // Ehat(0) = 0
  for (std::size_t i = 0; i < kRmsCount; ++i) {
    double ss = 0.0;
    for (const firmware::TickRecord& row : r.trace) ss += row.truth[i] * row.truth[i];
    EXPECT_NEAR(std::sqrt(ss / 1000.0), r.metrics.rms[i], 1e-12 * (1.0 + r.metrics.rms[i])) << kRmsInfo[i].name;
  }
  // Every tick but the last (which commands the stop's zero torque) sends the controller's torque.
  for (std::size_t k = 0; k + 1 < r.trace.size(); ++k) {
    const firmware::TickRecord& row = r.trace[k];
    EXPECT_TRUE(row.has_truth);
    EXPECT_EQ(row.e[0], row.q[0] - row.q_d[0]);
    EXPECT_DOUBLE_EQ(row.truth[static_cast<std::size_t>(Rms::tau)], std::hypot(row.tau[0], row.tau[1]));
    EXPECT_EQ(row.truth[static_cast<std::size_t>(Rms::Etilde)], std::abs(row.etilde));
  }
  EXPECT_EQ(r.trace.back().tau[0], 0.0);
}

TEST(Experiment, AveragingWindowOfOneTickIsTheInstantaneousQdd) {
  firmware::RuntimeConfig c = short_run(0.5);
  c.simulation.qdd_average_window = 1e-3;
  const Metrics m = run(c, core::Method::baseline, 0).metrics;
  EXPECT_EQ(m[Rms::ftilde_avg], m[Rms::ftilde]);
  c.simulation.qdd_average_window = 0.01;
  const Metrics a = run(c, core::Method::baseline, 0).metrics;
  EXPECT_LT(a[Rms::ftilde_avg], a[Rms::ftilde]);  // averaging removes the sgn(r) chatter
}

TEST(Experiment, PlotRowsAreBlockMeans) {
  const firmware::RuntimeConfig c = short_run(0.105);
  RunRequest r;
  r.trace = true;
  r.plot_block_ticks = 10;
  const RunResult res = run_experiment(c, r);
  ASSERT_EQ(res.plot.size(), 11u);  // 105 ticks: 10 full blocks and one of 5
  EXPECT_DOUBLE_EQ(res.plot[0].t, 0.01);
  EXPECT_DOUBLE_EQ(res.plot[10].t, 0.105);
  double sum = 0.0;
  for (std::size_t k = 100; k < 105; ++k) sum += res.trace[k].truth[static_cast<std::size_t>(Rms::C)];
  EXPECT_NEAR(res.plot[10].norms[static_cast<std::size_t>(Rms::C)], sum / 5.0, 1e-14);
}

TEST(Experiment, RateSetsTheTickCount) {
  firmware::RuntimeConfig c = short_run(0.5);
  c.simulation.rate = 500.0;
  c.simulation.plant_substeps = 2;
  const Metrics m = run(c, core::Method::sslbpinn, 0).metrics;
  EXPECT_EQ(m.ticks, 250);
  for (double v : m.rms) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace

namespace {

TEST(Experiment, TheNetworkShapeComesFromTheConfiguration) {
  if (!firmware::kOtherShapesBuilt) GTEST_SKIP() << "this build has the paper's network shape only";
  firmware::RuntimeConfig c = short_run(1.0);
  const RunResult paper = run(c, core::Method::sslbpinn, 2);
  for (const firmware::NetworkShape shape : {firmware::NetworkShape{core::BiasNode::inside, 7},
                                             firmware::NetworkShape{core::BiasNode::appended, 16},
                                             firmware::NetworkShape{core::BiasNode::inside, 32}}) {
    c.controller.network = shape;
    const RunResult r = run(c, core::Method::sslbpinn, 2);
    const firmware::WeightCounts n = firmware::weight_counts(2, false, shape);
    EXPECT_EQ(r.final_weights.M.size(), n.M);
    EXPECT_EQ(r.final_weights.C.size(), n.C);
    EXPECT_EQ(r.final_weights.F.size(), n.F);
    // The same trajectory tracked, by other networks.
    EXPECT_EQ(r.metrics.ticks, 1000);
    EXPECT_LT(r.metrics[Rms::e], 0.5);
    EXPECT_NE(r.metrics[Rms::C], paper.metrics[Rms::C]);
    // Reproducible, and the initial weights were drawn for this shape.
    const RunResult again = run(c, core::Method::sslbpinn, 2);
    EXPECT_EQ(again.final_weights.C, r.final_weights.C);
  }
}

}  // namespace
