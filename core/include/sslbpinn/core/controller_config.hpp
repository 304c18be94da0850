// SPDX-License-Identifier: Apache-2.0
// Gains and named options of the SS-LbPINN controller, with their validation (docs/math.md).
#pragma once

#include <cmath>

#include "sslbpinn/core/projection.hpp"
#include "sslbpinn/core/types.hpp"

namespace sslbpinn::core {

enum class Method {
  sslbpinn,  // update laws with the skew-symmetric prediction error
  baseline   // Lb-PINN without the prediction-error terms (same tau, gains, weights)
};

// How d/dt Phi'_M, which depends on the thetadot_M it helps compute, is evaluated.
enum class AlgebraicLoop {
  previous_tick,  // use last tick's thetadot_M (default; one step of the fixed point)
  fixed_point,    // iterate thetadot_M = f(thetadot_M) a fixed number of times
  exact_solve     // solve (I - Gamma_M H_w) thetadot_M = b (H_w the w-weighted Hessian)
};

// The paper adds scalar terms to an n^2 vector inside (xi^T kron xi^T)(...).
enum class ScalarTerms {
  ones_vector,  // read as times the vector of ones: factor s = (1^T xi)^2 (default)
  scalar        // s = 1
};

enum class SignFunction {
  exact,  // sgn(0) = 0, as the paper defines it (default)
  smooth  // tanh(x / sign_epsilon), against chatter on hardware
};

// Norm of the regressors (v^T kron I_n) in the sliding gains k3, k4.
enum class RegressorNorm {
  induced_2,  // = |v| (default)
  frobenius   // = sqrt(n) |v|
};

// The gains that are one number whatever the number of joints.
struct ScalarGains {
  double alpha = 3.8;
  double k1 = 15.1, k2 = 0.5, k3 = 0.5, k4 = 0.3;
  double gamma_M = 1.1, gamma_C = 11.5, gamma_F = 9.0, gamma_G = 9.0;  // Gamma_i = gamma_i I
  double gamma1 = 186.1, gamma2 = 1.2, gamma3 = 6.5, gamma4 = 2.7;     // prediction-error filter
};

template <int N>
struct Gains : ScalarGains {
  Vec<N> xi = Vec<N>::Constant(kDefaultXi);
  static constexpr double kDefaultXi = 0.4;
};

// Everything of the configuration but the per-joint gains.
struct ControllerOptions {
  Method method = Method::sslbpinn;
  ProjectionBound bound_M{}, bound_C{}, bound_F{}, bound_G{};
  AlgebraicLoop algebraic_loop = AlgebraicLoop::previous_tick;
  int fixed_point_iterations = 3;
  ScalarTerms scalar_terms = ScalarTerms::ones_vector;
  SignFunction sign = SignFunction::exact;
  double sign_epsilon = 0.01;
  RegressorNorm regressor_norm = RegressorNorm::induced_2;
  bool gravity_net = false;  // planar arm: no G network
  // The baseline still integrates Ehat (without feeding it back) so Etilde can be compared.
  bool shadow_prediction_error = true;
  // SS-LbPINN only: off keeps the full SS-LbPINN evaluation path but zeroes the Etilde seed,
  // which must reproduce the baseline bit for bit (a test of the two code paths).
  bool prediction_error_feedback = true;
  // previous_tick only: estimate the loop gain Gamma_M |H_w thetadot| / |thetadot| each tick
  // (one extra Hessian-vector product) and count ticks on which it is >= 1.
  bool monitor_loop_gain = true;
  // Not in the paper: sigma-modification (leakage), thetadot_i -= sigma Gamma_i thetahat_i before
  // the projection. 0 (default) is the paper's law. The paper's laws let the weights drift to the
  // projection bound over long runs (docs/math.md, section 7); a small sigma bounds the drift at
  // the price of a bias toward zero weights.
  double sigma_modification = 0.0;
};

template <int N>
struct ControllerConfig : ControllerOptions {
  Gains<N> gains{};
};

// The first invalid field found, with its value and what is allowed; field == nullptr if none.
struct ConfigIssue {
  const char* field = nullptr;
  double value = 0.0;
  const char* allowed = nullptr;
  [[nodiscard]] explicit operator bool() const noexcept { return field != nullptr; }
};

// Upper bounds of the gains and bounds validate accepts: orders of magnitude beyond any tuning,
// low enough that tau and the update laws stay finite (gains multiply each other and |theta|).
inline constexpr double kMaxGain = 1e6;        // alpha, k1..k4, gamma_*, gamma1..gamma4
inline constexpr double kMaxThetaBar = 1e6;    // projection.theta_bar_*
inline constexpr double kMaxXi = 1e3;          // gains.xi entries (their square enters s)
inline constexpr double kMaxSignEpsilon = 1e3; // options.sign_epsilon
inline constexpr double kMaxSigma = 1e3;       // options.sigma_modification

// Everything but the per-joint gains (xi).
[[nodiscard]] inline ConfigIssue validate(const ControllerOptions& c, const ScalarGains& g) noexcept {
  // Written so that NaN fails every comparison.
  const auto positive = [](const char* f, double v, double max, const char* allowed) -> ConfigIssue {
    if (!(v > 0.0 && v <= max)) return {f, v, allowed};
    return {};
  };
  const auto nonnegative = [](const char* f, double v) -> ConfigIssue {
    if (!(v >= 0.0 && v <= kMaxGain)) return {f, v, "a number in [0, 1e6]"};
    return {};
  };
  const char* const gain = "a number in (0, 1e6]";
  const ConfigIssue checks[] = {
      positive("gains.alpha", g.alpha, kMaxGain, gain), positive("gains.k1", g.k1, kMaxGain, gain),
      nonnegative("gains.k2", g.k2), nonnegative("gains.k3", g.k3), nonnegative("gains.k4", g.k4),
      nonnegative("gains.gamma_M", g.gamma_M), nonnegative("gains.gamma_C", g.gamma_C),
      nonnegative("gains.gamma_F", g.gamma_F), nonnegative("gains.gamma_G", g.gamma_G),
      nonnegative("gains.gamma1", g.gamma1), nonnegative("gains.gamma2", g.gamma2),
      nonnegative("gains.gamma3", g.gamma3), nonnegative("gains.gamma4", g.gamma4),
      positive("projection.theta_bar_M", c.bound_M.theta_bar, kMaxThetaBar, gain),
      positive("projection.theta_bar_C", c.bound_C.theta_bar, kMaxThetaBar, gain),
      positive("projection.theta_bar_F", c.bound_F.theta_bar, kMaxThetaBar, gain),
      positive("projection.theta_bar_G", c.bound_G.theta_bar, kMaxThetaBar, gain),
      positive("options.sign_epsilon", c.sign_epsilon, kMaxSignEpsilon, "a number in (0, 1e3]")};
  if (!(c.sigma_modification >= 0.0 && c.sigma_modification <= kMaxSigma))
    return {"options.sigma_modification", c.sigma_modification, "a number in [0, 1e3] (0 = the paper's laws)"};
  for (const ConfigIssue& i : checks)
    if (i) return i;
  const ProjectionBound* bounds[] = {&c.bound_M, &c.bound_C, &c.bound_F, &c.bound_G};
  for (const ProjectionBound* b : bounds)
    if (!(b->margin > 0.0 && b->margin < 1.0))
      return {"projection.margin", b->margin, "a number in (0, 1)"};
  if (c.fixed_point_iterations < 1 || c.fixed_point_iterations > 100)
    return {"options.fixed_point_iterations", static_cast<double>(c.fixed_point_iterations),
            "an integer in [1, 100]"};
  return {};
}

// One entry of gains.xi.
[[nodiscard]] inline ConfigIssue validate_xi(double xi) noexcept {
  if (!(xi > 0.0 && xi <= kMaxXi)) return {"gains.xi", xi, "numbers in (0, 1e3]"};
  return {};
}

template <int N>
[[nodiscard]] inline ConfigIssue validate(const ControllerConfig<N>& c) noexcept {
  if (const ConfigIssue i = validate(static_cast<const ControllerOptions&>(c), c.gains)) return i;
  for (int i = 0; i < N; ++i)
    if (const ConfigIssue x = validate_xi(c.gains.xi(i))) return x;
  return {};
}

}  // namespace sslbpinn::core
