// SPDX-License-Identifier: Apache-2.0
// Reproduces the golden vectors of one controller tick and of a 1 s closed loop.
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"
#include "sslbpinn/core/trajectory.hpp"

namespace {

using nlohmann::json;
using namespace sslbpinn;
using Ctl = core::Controller<2>;

json load() {
  std::ifstream f(std::string(SSLBPINN_TEST_DATA_DIR) + "/one_tick_seed0.json");
  EXPECT_TRUE(f.good());
  return json::parse(f);
}

template <typename V>
V vec(const json& j) {
  V v;
  EXPECT_EQ(static_cast<Eigen::Index>(j.size()), v.size());
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  return v;
}

template <typename M>
M mat(const json& j) {
  M m;
  EXPECT_EQ(static_cast<Eigen::Index>(j.size()), m.rows());
  for (std::size_t r = 0; r < j.size(); ++r)
    for (std::size_t c = 0; c < j[r].size(); ++c)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = j[r][c].get<double>();
  return m;
}

// Max-norm relative error ||a - b||_inf / ||b||_inf.
template <typename A, typename B>
double rel(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

constexpr double kTol = 1e-12;

core::ControllerConfig<2> config_from(const json& c) {
  core::ControllerConfig<2> cfg;
  cfg.method = c["method"] == "baseline" ? core::Method::baseline : core::Method::sslbpinn;
  const json& g = c["gains"];
  cfg.gains.alpha = g["alpha"];
  cfg.gains.k1 = g["k1"];
  cfg.gains.k2 = g["k2"];
  cfg.gains.k3 = g["k3"];
  cfg.gains.k4 = g["k4"];
  cfg.gains.gamma_M = g["GM"];
  cfg.gains.gamma_C = g["GC"];
  cfg.gains.gamma_F = g["GF"];
  cfg.gains.gamma1 = g["g1"];
  cfg.gains.gamma2 = g["g2"];
  cfg.gains.gamma3 = g["g3"];
  cfg.gains.gamma4 = g["g4"];
  cfg.gains.xi = vec<core::Vec<2>>(g["xi"]);
  const double bar = c["theta_bar"];
  const double margin = c["proj_eps"];
  for (core::ProjectionBound* b : {&cfg.bound_M, &cfg.bound_C, &cfg.bound_F, &cfg.bound_G}) *b = {bar, margin};
  EXPECT_EQ(c["bias_mode"], "append");
  EXPECT_EQ(c["mu_mode"], "broadcast");
  EXPECT_EQ(c["jdot_mode"], "prev");
  EXPECT_EQ(c["kron_norm"], "spectral");
  cfg.shadow_prediction_error = c["shadow_E"].get<bool>();
  return cfg;
}

Ctl::Weights weights_from(const json& in) {
  Ctl::Weights w;
  w.M = vec<Ctl::NetM::Theta>(in["theta_M"]);
  w.C = vec<Ctl::NetC::Theta>(in["theta_C"]);
  w.F = vec<Ctl::NetF::Theta>(in["theta_F"]);
  return w;
}

class GoldenTick : public ::testing::TestWithParam<const char*> {};

TEST_P(GoldenTick, EveryIntermediateMatches) {
  const json all = load();
  const json& in = all["inputs"];
  const json& out = all[GetParam()];
  Ctl ctl(config_from(out["config"]));
  ctl.reset(weights_from(in));
  const auto thd_prev = vec<Ctl::NetM::Theta>(in["thetadot_M_prev"]);
  ctl.set_prediction_state(in["Ehat"].get<double>(), thd_prev);

  core::JointState<2> m{vec<core::Vec<2>>(in["q"]), vec<core::Vec<2>>(in["qdot"])};
  core::DesiredSample<2> d{vec<core::Vec<2>>(in["qd"]), vec<core::Vec<2>>(in["qd_dot"]),
                           vec<core::Vec<2>>(in["qd_ddot"])};
  ctl.step(m, d, 1e-3);
  const auto& D = ctl.diagnostics();
  EXPECT_LT(rel(D.e, vec<core::Vec<2>>(out["e"])), kTol);
  EXPECT_LT(rel(D.edot, vec<core::Vec<2>>(out["edot"])), kTol);
  EXPECT_LT(rel(D.r, vec<core::Vec<2>>(out["r"])), kTol);
  EXPECT_LT(rel(D.tau, vec<core::Vec<2>>(out["tau"])), kTol);
  EXPECT_LT(rel(D.phi_M, vec<core::Vec<4>>(out["PhiM"])), kTol);
  EXPECT_LT(rel(D.phi_C, vec<core::Vec<4>>(out["PhiC"])), kTol);
  EXPECT_LT(rel(D.phi_F, vec<core::Vec<2>>(out["PhiF"])), kTol);
  EXPECT_LT(rel(D.dphi_M_dx_qd, vec<core::Vec<4>>(out["dPhiM_dx_xdot"])), kTol);
  EXPECT_LT(rel(ctl.weight_rates().M, vec<Ctl::NetM::Theta>(out["thdM"])), kTol);
  EXPECT_LT(rel(ctl.weight_rates().C, vec<Ctl::NetC::Theta>(out["thdC"])), kTol);
  EXPECT_LT(rel(ctl.weight_rates().F, vec<Ctl::NetF::Theta>(out["thdF"])), kTol);
  EXPECT_LT(rel(D.ehat_dot, out["Ehat_dot"].get<double>()), kTol);
  EXPECT_LT(rel(D.skew_residual, out["skew_resid"].get<double>()), kTol);

  // The explicit reference Jacobians.
  const Ctl::Weights w = weights_from(in);
  core::Vec<4> xC;
  xC << m.q, m.qd;
  EXPECT_LT(rel(Ctl::NetM::weight_jacobian(w.M, m.q), mat<Ctl::NetM::WeightJacobian>(out["JM"])), kTol);
  EXPECT_LT(rel(Ctl::NetC::weight_jacobian(w.C, xC), mat<Ctl::NetC::WeightJacobian>(out["JC"])), kTol);
  EXPECT_LT(rel(Ctl::NetF::weight_jacobian(w.F, m.qd), mat<Ctl::NetF::WeightJacobian>(out["JF"])), kTol);
  EXPECT_LT(rel(Ctl::NetM::weight_jacobian_dot(w.M, m.q, m.qd, thd_prev),
                mat<Ctl::NetM::WeightJacobian>(out["JdotM"])), kTol);
}

INSTANTIATE_TEST_SUITE_P(BothMethods, GoldenTick, ::testing::Values("sslbpinn", "baseline"));

TEST(GoldenClosedLoop, OneSecondNoiseFreeMatches) {
  const json all = load();
  Ctl ctl(config_from(all["sslbpinn"]["config"]));
  ctl.reset(weights_from(all["inputs"]));
  sim::RigidBodySim<sim::TwoLinkArm> plant(sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3), core::Vec<2>::Zero());
  const core::PaperTrajectory<2> traj;
  const json& rows = all["closed_loop_1000_ticks_sslbpinn_noise_free"];
  std::size_t next = 0;
  const double dt = 1e-3;
  for (int k = 0; k < 1000 && next < rows.size(); ++k) {
    const core::Vec<2> tau = ctl.step({plant.q(), plant.qd()}, traj.sample(k * dt), dt);
    plant.step(tau, dt, 1);
    const json& row = rows[next];
    if (row["tick"].get<int>() != k + 1) continue;
    ++next;
    SCOPED_TRACE("tick " + std::to_string(k + 1));
    EXPECT_LT(rel(plant.q(), vec<core::Vec<2>>(row["q"])), kTol);
    EXPECT_LT(rel(plant.qd(), vec<core::Vec<2>>(row["qdot"])), kTol);
    EXPECT_LT(rel(tau, vec<core::Vec<2>>(row["tau"])), kTol);
    EXPECT_LT(rel(ctl.ehat(), row["Ehat"].get<double>()), 1e-10);
    EXPECT_LT(rel(ctl.weights().M.norm(), row["norm_theta_M"].get<double>()), kTol);
    EXPECT_LT(rel(ctl.weights().C.norm(), row["norm_theta_C"].get<double>()), kTol);
    EXPECT_LT(rel(ctl.weights().F.norm(), row["norm_theta_F"].get<double>()), kTol);
  }
  EXPECT_EQ(next, rows.size());
}

}  // namespace
