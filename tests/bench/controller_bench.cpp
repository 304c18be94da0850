// SPDX-License-Identifier: Apache-2.0
// Benchmarks: one controller step (both methods), the network pieces, one plant RK4 step, and the
// anchors (the core's reference forms and the literal dynamic-size step) in one table.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "literal_controller.hpp"
#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace {

using namespace sslbpinn;
using Ctl = core::Controller<2>;

Ctl::Weights random_weights(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Ctl::Weights w;
  for (auto* v : {&w.M}) for (Eigen::Index i = 0; i < v->size(); ++i) (*v)(i) = u(rng);
  for (Eigen::Index i = 0; i < w.C.size(); ++i) w.C(i) = u(rng);
  for (Eigen::Index i = 0; i < w.F.size(); ++i) w.F(i) = u(rng);
  return w;
}

// Runs the closed loop for a while so the benchmarked state is a typical one.
struct Scene {
  Ctl ctl;
  sim::RigidBodySim<sim::TwoLinkArm> plant{sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3)};
  core::PaperTrajectory<2> traj;
  double t = 0.0;
  explicit Scene(core::Method m) {
    core::ControllerConfig<2> cfg;
    cfg.method = m;
    ctl.configure(cfg);
    ctl.reset(random_weights(0));
    for (int k = 0; k < 2000; ++k) tick();
  }
  void tick() {
    const core::Vec<2> tau = ctl.step({plant.q(), plant.qd()}, traj.sample(t), 1e-3);
    plant.step(tau, 1e-3);
    t += 1e-3;
  }
};

}  // namespace

TEST_CASE("controller step", "[controller]") {
  for (const auto method : {core::Method::sslbpinn, core::Method::baseline}) {
    Scene s(method);
    const core::JointState<2> m{s.plant.q(), s.plant.qd()};
    const core::DesiredSample<2> d = s.traj.sample(s.t);
    // Steps on a copy so every sample sees the same state.
    Ctl c = s.ctl;
    BENCHMARK(method == core::Method::sslbpinn ? "SS-LbPINN step" : "baseline step") {
      return c.step(m, d, 1e-3)(0);
    };
  }
  Scene s(core::Method::sslbpinn);
  core::ControllerConfig<2> cfg;
  cfg.monitor_loop_gain = false;
  Ctl c = s.ctl;
  c.configure(cfg);
  const core::JointState<2> m{s.plant.q(), s.plant.qd()};
  const core::DesiredSample<2> d = s.traj.sample(s.t);
  BENCHMARK("SS-LbPINN step, no loop-gain monitor") { return c.step(m, d, 1e-3)(0); };
}

TEST_CASE("network pieces, net M (2 -> 4, 165 weights)", "[net]") {
  using Net = Ctl::NetM;
  const Ctl::Weights w = random_weights(1);
  const Net::Input x(0.3, -0.2), xd(0.8, -1.1);
  Net::Theta thd = 0.01 * random_weights(2).M;
  Net::Cache c;
  Net::Tangent t;
  Net::Theta g;
  const Net::Output u(0.1, 0.2, -0.3, 0.4), wv(0.01, 0.02, 0.03, 0.04);
  BENCHMARK("forward") { return Net::forward(w.M, x, c)(0); };
  Net::forward(w.M, x, c);
  BENCHMARK("J^T u (backprop)") {
    Net::jacobian_transpose_times(w.M, c, u, g);
    return g(0);
  };
  BENCHMARK("tangent + (dJ/dt)^T w + J^T u (fused)") {
    Net::tangent(w.M, c, xd, &thd, t);
    Net::fused_adaptation_product(w.M, &thd, c, t, u, wv, g);
    return g(0);
  };
  BENCHMARK("explicit J (reference)") { return Net::weight_jacobian(w.M, x)(0, 0); };
  BENCHMARK("explicit dJ/dt (reference)") { return Net::weight_jacobian_dot(w.M, x, xd, thd)(0, 0); };
}

TEST_CASE("plant", "[plant]") {
  sim::RigidBodySim<sim::TwoLinkArm> p{sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3)};
  const core::Vec<2> tau(1.0, -0.5);
  BENCHMARK("two-link RK4 step") {
    p.step(tau, 1e-3);
    return p.q()(0);
  };
}

// Loop statistics: every step of a 20 s closed loop timed on its own; median, p99 and max.
TEST_CASE("controller step distribution in the closed loop", "[controller][distribution]") {
  for (const auto method : {core::Method::sslbpinn, core::Method::baseline}) {
    Scene s(method);
    std::vector<double> ns;
    ns.reserve(20000);
    for (int k = 0; k < 20000; ++k) {
      const core::JointState<2> m{s.plant.q(), s.plant.qd()};
      const core::DesiredSample<2> d = s.traj.sample(s.t);
      const auto t0 = std::chrono::steady_clock::now();
      const core::Vec<2> tau = s.ctl.step(m, d, 1e-3);
      const auto t1 = std::chrono::steady_clock::now();
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
      s.plant.step(tau, 1e-3);
      s.t += 1e-3;
    }
    std::sort(ns.begin(), ns.end());
    const auto q = [&](double f) { return ns[static_cast<std::size_t>(f * static_cast<double>(ns.size() - 1))]; };
    std::printf("%-10s step over %zu closed-loop ticks: median %.0f ns, p99 %.0f ns, max %.0f ns\n",
                method == core::Method::sslbpinn ? "SS-LbPINN" : "baseline", ns.size(), q(0.5), q(0.99), ns.back());
    CHECK(ns.front() > 0.0);
  }
}

// The anchors, in the same process on the same inputs: the core's step, the core's explicit-
// Jacobian reference forms, and the literal dynamic-size step (literal_controller.hpp, the code a
// reader of the paper would write). Median and p99 of each, and the ratio to the core's step.
TEST_CASE("anchors: the core against its reference forms and the literal step", "[anchors]") {
  Scene s(core::Method::sslbpinn);
  const core::JointState<2> m{s.plant.q(), s.plant.qd()};
  const core::DesiredSample<2> d = s.traj.sample(s.t);
  const Ctl::Weights w = s.ctl.weights();
  const Ctl::WeightRates rates = s.ctl.weight_rates();
  bench::LiteralController lit(2, true, Eigen::VectorXd(core::ControllerConfig<2>{}.gains.xi));
  lit.reset(w.M, w.C, w.F);
  Ctl::NetM::Cache cache;
  (void)Ctl::NetM::forward(w.M, m.q, cache);

  // Each stepping variant advances its own object on the same input (the state moves by a few
  // 1 ms steps over the samples); the variants alternate sample by sample.
  struct Variant {
    const char* name;
    std::function<double()> run;
    std::vector<double> ns;
  };
  std::vector<Variant> variants;
  Ctl core_ss = s.ctl;
  variants.push_back({"core step (SS-LbPINN)", [&] { return core_ss.step(m, d, 1e-3)(0); }, {}});
  variants.push_back({"explicit J_M, J_C, J_F (core reference)", [&] {
                        return Ctl::NetM::weight_jacobian(w.M, m.q)(0, 0) +
                               Ctl::NetC::weight_jacobian(w.C, (Eigen::Vector4d() << m.q, m.qd).finished())(0, 0) +
                               Ctl::NetF::weight_jacobian(w.F, m.qd)(0, 0);
                      }, {}});
  variants.push_back({"explicit dJ_M/dt (core reference)",
                      [&] { return Ctl::NetM::weight_jacobian_dot(w.M, m.q, m.qd, rates.M)(0, 0); }, {}});
  variants.push_back({"literal step (dynamic size, explicit kron, J and dJ/dt)",
                      [&] { return lit.step(m.q, m.qd, d.q, d.qd, d.qdd, 1e-3)(0); }, {}});
  // The core's baseline alongside: the other method's cost on the same state.
  Scene b(core::Method::baseline);
  variants.push_back({"core step (baseline)", [&] { return b.ctl.step(m, d, 1e-3)(0); }, {}});

  double sink = 0.0;
  const int samples = 2000;
  for (int k = 0; k < samples; ++k)
    for (Variant& v : variants) {
      const auto t0 = std::chrono::steady_clock::now();
      sink += v.run();
      const auto t1 = std::chrono::steady_clock::now();
      v.ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
  const auto stat = [](std::vector<double> ns, double f) {
    std::sort(ns.begin(), ns.end());
    return ns[static_cast<std::size_t>(f * static_cast<double>(ns.size() - 1))];
  };
  const double core_step = stat(variants[0].ns, 0.5);
  std::printf("%-62s %12s %12s %10s\n", "variant (same input, alternated)", "median [ns]", "p99 [ns]", "/ core");
  for (const Variant& v : variants) {
    const double med = stat(v.ns, 0.5);
    std::printf("%-62s %12.0f %12.0f %10.1f\n", v.name, med, stat(v.ns, 0.99), med / core_step);
  }
  CHECK(std::isfinite(sink));
}
