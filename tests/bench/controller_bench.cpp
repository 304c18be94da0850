// Benchmarks: one controller step (both methods), the network pieces, one plant RK4 step.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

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
