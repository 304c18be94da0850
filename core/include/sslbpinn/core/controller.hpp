// SPDX-License-Identifier: Apache-2.0
// The SS-LbPINN adaptive controller (and its baseline): control law, prediction error, update laws
// (docs/math.md, sections 3 and 4).
//
// One step(): tau from the current estimates, then the estimates advanced by dt (forward Euler)
// with derivatives computed at t. Everything is fixed-size and lives in the object: no heap,
// no exceptions, no virtual calls.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "sslbpinn/core/controller_config.hpp"
#include "sslbpinn/core/dense_solve.hpp"
#include "sslbpinn/core/euler_step.hpp"
#include "sslbpinn/core/projection.hpp"
#include "sslbpinn/core/tanh_net.hpp"
#include "sslbpinn/core/types.hpp"

// The narrow nets' step is flattened (see Controller::step) in optimized builds only: under a
// sanitizer's instrumentation, or at -O0, flattening multiplies the compile time for nothing.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SSLBPINN_NO_FLATTEN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || !defined(__OPTIMIZE__)
#define SSLBPINN_NO_FLATTEN 1
#endif
#if defined(SSLBPINN_NO_FLATTEN)
#define SSLBPINN_FLATTEN
#else
#define SSLBPINN_FLATTEN [[gnu::flatten]]
#endif

namespace sslbpinn::core {

template <int N, BiasNode Bias = BiasNode::appended, TanhKind Tanh = TanhKind::fast, int Width = 7,
          int Hidden = 3>
class Controller {
 public:
  static constexpr int kJoints = N;
  using NetM = TanhNet<N, N * N, Width, Hidden, Bias, Tanh>;      // q -> vec(M)
  using NetC = TanhNet<2 * N, N * N, Width, Hidden, Bias, Tanh>;  // [q; qd] -> vec(C)
  using NetF = TanhNet<N, N, Width, Hidden, Bias, Tanh>;          // qd -> F
  using NetG = TanhNet<N, N, Width, Hidden, Bias, Tanh>;          // q -> G
  using Config = ControllerConfig<N>;
  using VecN = Vec<N>;
  using VecNN = Vec<N * N>;

  struct Weights {
    typename NetM::Theta M = NetM::Theta::Zero();
    typename NetC::Theta C = NetC::Theta::Zero();
    typename NetF::Theta F = NetF::Theta::Zero();
    typename NetG::Theta G = NetG::Theta::Zero();
  };

  // Weight derivatives of one tick (projected), named after the networks.
  using WeightRates = Weights;

  // What the last step computed, at its time t (before the states were advanced).
  struct Diagnostics {
    VecN e = VecN::Zero(), edot = VecN::Zero(), r = VecN::Zero(), tau = VecN::Zero();
    VecNN phi_M = VecNN::Zero(), phi_C = VecNN::Zero();
    VecN phi_F = VecN::Zero(), phi_G = VecN::Zero();
    VecNN dphi_M_dx_qd = VecNN::Zero();  // (dPhi_M/dx) qd
    double etilde = 0.0;                 // -Ehat (E = 0 by skew symmetry)
    double ehat_dot = 0.0;
    double skew_residual = 0.0;  // (xi^T kron xi^T)((dPhi_M/dx) qd - 2 Phi_C): what Ehat tracks
    double loop_gain = 0.0;      // Gamma_M |H_w thetadot| / |thetadot| (when monitored)
  };

  // Scratch storage of the exact_solve option (kappa_M^2 doubles, 218 KB for the paper's net M),
  // owned by the caller so that controllers that never solve do not carry it.
  struct LoopSolveWorkspace {
    std::array<double, static_cast<std::size_t>(NetM::kParams) * static_cast<std::size_t>(NetM::kParams)> a{};
  };

  struct Counters {
    ProjectionCounters M, C, F, G;
    long loop_not_contracting = 0;  // ticks on which the algebraic-loop iteration may diverge
    long loop_solve_singular = 0;   // exact_solve ticks that fell back to previous_tick
    long loop_solve_unavailable = 0;  // exact_solve ticks without a workspace (previous_tick used)
    long ticks = 0;
  };

  explicit Controller(const Config& config = Config{}) noexcept { configure(config); }

  // Changes gains and options; the adaptive states are kept.
  void configure(const Config& config) noexcept {
    cfg_ = config;
    xixi_ = vec_outer(cfg_.gains.xi, cfg_.gains.xi);
    const double ones_xi = cfg_.gains.xi.sum();
    s_ = cfg_.scalar_terms == ScalarTerms::ones_vector ? ones_xi * ones_xi : 1.0;
  }
  [[nodiscard]] const Config& config() const noexcept { return cfg_; }

  // Storage for AlgebraicLoop::exact_solve; it must outlive the controller's use of it.
  void attach_loop_solve_workspace(LoopSolveWorkspace* ws) noexcept { loop_ws_ = ws; }

  // Initial weights; resets Ehat, the previous weight rates and the counters.
  void reset(const Weights& w) noexcept {
    w_.assign(w);
    norm2_ = {w_.M.squaredNorm(), w_.C.squaredNorm(), w_.F.squaredNorm(), w_.G.squaredNorm()};
    rate_norm2_M_ = 0.0;
    rate_[0] = Padded{};
    rate_[1] = Padded{};
    cur_ = 0;
    ehat_ = 0.0;
    diag_ = Diagnostics{};
    counters_ = Counters{};
  }

  // Overrides the prediction-error state (Ehat and the previous tick's thetadot_M).
  void set_prediction_state(double ehat, const typename NetM::Theta& thetadot_M_prev) noexcept {
    ehat_ = ehat;
    rate_[cur_].M.template head<kM>() = thetadot_M_prev;
    rate_norm2_M_ = rate_[cur_].M.squaredNorm();
  }

  [[nodiscard]] Weights weights() const noexcept { return w_.unpadded(); }
  [[nodiscard]] WeightRates weight_rates() const noexcept { return rate_[cur_].unpadded(); }
  [[nodiscard]] double ehat() const noexcept { return ehat_; }
  [[nodiscard]] const Diagnostics& diagnostics() const noexcept { return diag_; }
  [[nodiscard]] const Counters& counters() const noexcept { return counters_; }

  // One tick: returns tau and advances thetahat and Ehat by dt.
  //
  // For narrow nets the tick is one flattened function: with every product inlined the compiler
  // keeps Eigen's small fixed-size products in registers (out of line they cost half the tick).
  // Wider nets are bound by arithmetic, and flattening them only multiplies the compile time.
  const VecN& step(const JointState<N>& m, const DesiredSample<N>& d, double dt) noexcept {
    if constexpr (Width <= 8) {
      return step_flattened(m, d, dt);
    } else {
      return step_body(m, d, dt);
    }
  }

 private:
  SSLBPINN_FLATTEN const VecN& step_flattened(const JointState<N>& m, const DesiredSample<N>& d,
                                              double dt) noexcept {
    return step_body(m, d, dt);
  }

  const VecN& step_body(const JointState<N>& m, const DesiredSample<N>& d, double dt) noexcept {
    const Gains<N>& g = cfg_.gains;
    Diagnostics& D = diag_;
    D.e = m.q - d.q;
    D.edot = m.qd - d.qd;
    D.r = D.edot + g.alpha * D.e;
    const VecN a_C = d.qd - g.alpha * D.e;      // Q_C = a_C^T kron I
    const VecN a_M = d.qdd - g.alpha * D.edot;  // Q_M = a_M^T kron I

    const bool ss = cfg_.method == Method::sslbpinn;
    const bool filter = ss || cfg_.shadow_prediction_error;
    // The loop-gain monitor splits net M's tangent into its input and weight parts.
    const bool split = ss && cfg_.algebraic_loop == AlgebraicLoop::previous_tick && cfg_.monitor_loop_gain;
    Vec<2 * N> x_C;
    x_C << m.q, m.qd;
    forward_nets(m, x_C, split ? TangentM::split : (filter || ss) ? TangentM::input : TangentM::none);
    if (cfg_.gravity_net) {
      D.phi_G = NetG::forward(w_.G, m.q, cache_G_);
    } else {
      D.phi_G.setZero();
    }

    const double sliding = g.k2 + g.k3 * regressor_norm(a_C) + g.k4 * regressor_norm(a_M);
    D.tau.noalias() = unvec<N>(D.phi_C) * a_C + unvec<N>(D.phi_M) * a_M;
    D.tau += D.phi_G + D.phi_F - g.k1 * D.r - D.e - sliding * sign(D.r);

    // Update laws. u_* = Q_*^T r = vec(r a_*^T); w = (xi kron xi) Etilde.
    D.etilde = -ehat_;
    const VecNN u_M = vec_outer(D.r, a_M);
    const VecNN u_C = vec_outer(D.r, a_C);
    const VecNN w = (ss && cfg_.prediction_error_feedback) ? VecNN(xixi_ * D.etilde) : VecNN::Zero();

    // The reverse sweeps of nets M, C and F run layer by layer together, like the forward passes.
    // The gains scale the sweeps' seeds (J^T (Gamma u) = Gamma J^T u), not the long rates after.
    Padded& next = rate_[cur_ ^ 1];
    const VecNN seed_C = -g.gamma_C * (ss ? VecNN(2.0 * w + u_C) : u_C);
    const VecN seed_F = -g.gamma_F * D.r;
    if (split) {
      const VecNN seed_M = -g.gamma_M * u_M, seed_w = g.gamma_M * w;
      typename NetM::FusedSplit fm;
      NetM::fused_split_begin(w_.M, rate_[cur_].M, cache_M_, tangent_Mx_, tangent_H_, seed_M, seed_w, fm, next.M,
                              hv_);
      backward_nets(seed_C, seed_F, [&](int k) {
        NetM::fused_split_layer(w_.M, rate_[cur_].M, cache_M_, tangent_Mx_, tangent_H_, k, fm, next.M, hv_);
      });
      // Gamma_M H_w thetadot against thetadot: the loop gain of the previous_tick iteration.
      const double nv = std::sqrt(rate_norm2_M_);
      D.loop_gain = nv > 0.0 ? hv_.norm() / nv : 0.0;
      if (D.loop_gain >= 1.0) ++counters_.loop_not_contracting;
    } else if (ss) {
      update_M_sslbpinn(m, u_M, w);
      backward_nets(seed_C, seed_F, [](int) {});
    } else {
      const VecNN seed_M = -g.gamma_M * u_M;
      typename NetM::Backprop bm;
      NetM::backprop_begin(w_.M, cache_M_, seed_M, bm, next.M);
      backward_nets(seed_C, seed_F, [&](int k) { NetM::backprop_layer(w_.M, cache_M_, k, bm, next.M); });
      D.loop_gain = 0.0;
    }
    if (cfg_.gravity_net) {
      NetG::jacobian_transpose_times(w_.G, cache_G_, VecN(-g.gamma_G * D.r), next.G);
    } else {
      next.G.setZero();
    }
    if (cfg_.sigma_modification > 0.0) apply_leakage();
    if (!(ss && cfg_.algebraic_loop == AlgebraicLoop::fixed_point))  // already projected there
      counters_.M.active += project_update(w_.M, norm2_.M, next.M, cfg_.bound_M);
    counters_.C.active += project_update(w_.C, norm2_.C, next.C, cfg_.bound_C);
    counters_.F.active += project_update(w_.F, norm2_.F, next.F, cfg_.bound_F);
    if (cfg_.gravity_net) counters_.G.active += project_update(w_.G, norm2_.G, next.G, cfg_.bound_G);

    // Prediction-error filter: the -Phi'_M thetadot_M term of mu cancels the weight part of
    // d/dt Phi_M, leaving the input part (dPhi_M/dx) qd.
    if (filter) {
      D.dphi_M_dx_qd = tangent_Mx_.y;
      D.skew_residual = xixi_.dot(tangent_Mx_.y - 2.0 * D.phi_C);
      const double band = g.gamma2 + g.gamma3 + g.gamma4 * m.qd.norm();
      D.ehat_dot = D.skew_residual + s_ * (g.gamma1 * D.etilde + band * sign(D.etilde));
    } else {
      D.dphi_M_dx_qd.setZero();
      D.skew_residual = 0.0;
      D.ehat_dot = 0.0;
    }

    // Forward Euler, then the radial clip a discrete step needs. The new rates become the
    // previous ones by flipping the buffer index (no copy).
    // The step's squared norms serve the clip and the next tick's projection and loop gain.
    cur_ ^= 1;
    const EulerNorms nM = euler_step(w_.M, rate_[cur_].M, dt);
    norm2_.M = nM.theta2;
    rate_norm2_M_ = nM.thetadot2;
    norm2_.C = euler_step(w_.C, rate_[cur_].C, dt).theta2;
    norm2_.F = euler_step(w_.F, rate_[cur_].F, dt).theta2;
    counters_.M.clipped += clip_to_ball(w_.M, norm2_.M, cfg_.bound_M);
    counters_.C.clipped += clip_to_ball(w_.C, norm2_.C, cfg_.bound_C);
    counters_.F.clipped += clip_to_ball(w_.F, norm2_.F, cfg_.bound_F);
    if (cfg_.gravity_net) {
      norm2_.G = euler_step(w_.G, rate_[cur_].G, dt).theta2;
      counters_.G.clipped += clip_to_ball(w_.G, norm2_.G, cfg_.bound_G);
    }
    ehat_ += dt * D.ehat_dot;
    ++counters_.ticks;
    return D.tau;
  }

 private:
  static constexpr int kM = NetM::kParams;
  // Weight vectors padded with zeros to whole 8-double packets: Eigen vectorizes the long
  // vector operations (projection, Euler step, norms) at full width only for such sizes, several
  // times faster than for the nets' odd lengths (165, 179, 149).
  template <int K>
  using PaddedTheta = Eigen::Matrix<double, (K + 7) / 8 * 8, 1>;
  using ThetaM = PaddedTheta<kM>;
  struct Padded {
    ThetaM M = ThetaM::Zero();
    PaddedTheta<NetC::kParams> C = PaddedTheta<NetC::kParams>::Zero();
    PaddedTheta<NetF::kParams> F = PaddedTheta<NetF::kParams>::Zero();
    PaddedTheta<NetG::kParams> G = PaddedTheta<NetG::kParams>::Zero();
    void assign(const Weights& w) noexcept {
      M.setZero();
      C.setZero();
      F.setZero();
      G.setZero();
      M.template head<NetM::kParams>() = w.M;
      C.template head<NetC::kParams>() = w.C;
      F.template head<NetF::kParams>() = w.F;
      G.template head<NetG::kParams>() = w.G;
    }
    Weights unpadded() const noexcept {
      Weights w;
      w.M = M.template head<NetM::kParams>();
      w.C = C.template head<NetC::kParams>();
      w.F = F.template head<NetF::kParams>();
      w.G = G.template head<NetG::kParams>();
      return w;
    }
  };

  // thetadot_M = Gamma_M ((d/dt Phi'_M)^T w - Phi'_M^T u), with the chosen algebraic-loop strategy.
  void update_M_sslbpinn(const JointState<N>& m, const VecNN& u_M, const VecNN& w) noexcept {
    const double gm = cfg_.gains.gamma_M;
    Diagnostics& D = diag_;
    switch (cfg_.algebraic_loop) {
      case AlgebraicLoop::previous_tick: {  // without the monitor (step() runs the monitored sweep)
        one_step_rate(m, VecNN(gm * u_M), VecNN(gm * w));
        D.loop_gain = 0.0;
        break;
      }
      case AlgebraicLoop::fixed_point: {
        ThetaM x = rate_[cur_].M;
        double last_step = -1.0;
        bool diverging = false;
        for (int i = 0; i < cfg_.fixed_point_iterations; ++i) {
          NetM::tangent(w_.M, cache_M_, m.qd, &x, tangent_M_);
          NetM::fused_adaptation_product(w_.M, &x, cache_M_, tangent_M_, -u_M, w, rate_[cur_ ^ 1].M);
          rate_[cur_ ^ 1].M *= gm;
          if (cfg_.sigma_modification > 0.0) rate_[cur_ ^ 1].M -= (cfg_.sigma_modification * gm) * w_.M;
          const bool active = project_update(w_.M, norm2_.M, rate_[cur_ ^ 1].M, cfg_.bound_M);
          if (i + 1 == cfg_.fixed_point_iterations) counters_.M.active += active;
          const double step_norm = (rate_[cur_ ^ 1].M - x).norm();
          if (last_step >= 0.0 && step_norm > last_step) diverging = true;
          last_step = step_norm;
          x = rate_[cur_ ^ 1].M;
        }
        D.loop_gain = 0.0;
        counters_.loop_not_contracting += diverging;
        break;
      }
      case AlgebraicLoop::exact_solve: {
        // b = Gamma_M ((d/dt Phi'_M along (qd, 0))^T w - Phi'_M^T u); A = I - Gamma_M H_w.
        if (loop_ws_ == nullptr) {
          ++counters_.loop_solve_unavailable;
          one_step_rate(m, u_M, w);
          rate_[cur_ ^ 1].M *= gm;
          D.loop_gain = 0.0;
          break;
        }
        NetM::fused_adaptation_product(w_.M, nullptr, cache_M_, tangent_Mx_, -u_M, w, rate_[cur_ ^ 1].M);
        rate_[cur_ ^ 1].M *= gm;
        Eigen::Map<Eigen::Matrix<double, kM, kM>> A(loop_ws_->a.data());
        ThetaM basis = ThetaM::Zero();
        typename NetM::Theta column;
        const typename NetM::Input zero_x = NetM::Input::Zero();
        for (int j = 0; j < kM; ++j) {
          basis(j) = 1.0;
          NetM::tangent(w_.M, cache_M_, zero_x, &basis, tangent_H_);
          NetM::fused_adaptation_product(w_.M, &basis, cache_M_, tangent_H_, VecNN::Zero(), w, column);
          A.col(j) = -gm * column;
          A(j, j) += 1.0;
          basis(j) = 0.0;
        }
        ThetaM x = rate_[cur_ ^ 1].M;  // the padding stays zero: the solve touches the first kM entries only
        if (lu_solve_in_place(loop_ws_->a.data(), x.data(), kM)) {
          rate_[cur_ ^ 1].M = x;
        } else {
          ++counters_.loop_solve_singular;
          one_step_rate(m, u_M, w);
          rate_[cur_ ^ 1].M *= gm;
        }
        D.loop_gain = 0.0;
        break;
      }
    }
  }

  // The reverse sweeps of nets C and F (seeds u_C and u_F) and, through m_layer(k), net M's, layer
  // by layer together so that their latency chains overlap.
  template <typename MLayer>
  void backward_nets(const VecNN& u_C, const VecN& u_F, MLayer&& m_layer) noexcept {
    static_assert(NetM::kHidden == NetC::kHidden && NetM::kHidden == NetF::kHidden);
    Padded& next = rate_[cur_ ^ 1];
    typename NetC::Backprop bc;
    typename NetF::Backprop bf;
    NetC::backprop_begin(w_.C, cache_C_, u_C, bc, next.C);
    NetF::backprop_begin(w_.F, cache_F_, u_F, bf, next.F);
    for (int k = Hidden - 1; k >= 0; --k) {
      m_layer(k);
      NetC::backprop_layer(w_.C, cache_C_, k, bc, next.C);
      NetF::backprop_layer(w_.F, cache_F_, k, bf, next.F);
    }
  }

  // sigma-modification: each rate loses sigma Gamma_i thetahat_i (the padding stays zero).
  void apply_leakage() noexcept {
    const Gains<N>& g = cfg_.gains;
    const double s = cfg_.sigma_modification;
    Padded& r = rate_[cur_ ^ 1];
    if (!(cfg_.method == Method::sslbpinn && cfg_.algebraic_loop == AlgebraicLoop::fixed_point))  // done there
      r.M -= (s * g.gamma_M) * w_.M;
    r.C -= (s * g.gamma_C) * w_.C;
    r.F -= (s * g.gamma_F) * w_.F;
    if (cfg_.gravity_net) r.G -= (s * g.gamma_G) * w_.G;
  }

  // Which tangent of net M the forward pass carries along.
  enum class TangentM { none, input, split };

  // The M, C and F networks advanced layer by layer together (same hidden shapes): the three
  // tanh evaluations of a layer are independent, so their latency chains overlap. Net M's tangent
  // (along (qd, 0), and with the monitor along (0, last tick's thetadot_M) apart) runs beside them
  // in the tanh latency.
  void forward_nets(const JointState<N>& m, const Vec<2 * N>& x_C, TangentM tangent) noexcept {
    static_assert(NetM::kPhi == NetC::kPhi && NetM::kPhi == NetF::kPhi);
    cache_M_.x_aug << m.q, 1.0;
    cache_C_.x_aug << x_C, 1.0;
    cache_F_.x_aug << m.qd, 1.0;
    Eigen::Matrix<double, NetM::kPhi, 3> z, h;
    for (int j = 0; j < Hidden; ++j) {
      z.col(0) = NetM::pre_activation(w_.M, cache_M_, j);
      z.col(1) = NetC::pre_activation(w_.C, cache_C_, j);
      z.col(2) = NetF::pre_activation(w_.F, cache_F_, j);
      apply_tanh<Tanh>(z, h);
      NetM::store_activation(h.col(0), cache_M_, j);
      NetC::store_activation(h.col(1), cache_C_, j);
      NetF::store_activation(h.col(2), cache_F_, j);
      if (tangent == TangentM::split) {
        NetM::tangent_split_layer(w_.M, cache_M_, m.qd, rate_[cur_].M, tangent_Mx_, tangent_H_, j);
      } else if (tangent == TangentM::input) {
        NetM::tangent_layer(w_.M, cache_M_, m.qd, nullptr, tangent_Mx_, j);
      }
    }
    diag_.phi_M = NetM::output(w_.M, cache_M_);
    diag_.phi_C = NetC::output(w_.C, cache_C_);
    diag_.phi_F = NetF::output(w_.F, cache_F_);
    if (tangent == TangentM::split) {
      NetM::tangent_split_output(w_.M, cache_M_, rate_[cur_].M, tangent_Mx_, tangent_H_);
    } else if (tangent == TangentM::input) {
      NetM::tangent_output(w_.M, cache_M_, nullptr, tangent_Mx_);
    }
  }

  // rate_[cur_ ^ 1].M = (d/dt Phi'_M along (qd, last tick's thetadot_M))^T w - Phi'_M^T u, unscaled.
  void one_step_rate(const JointState<N>& m, const VecNN& u_M, const VecNN& w) noexcept {
    NetM::tangent(w_.M, cache_M_, m.qd, &rate_[cur_].M, tangent_M_);
    NetM::fused_adaptation_product(w_.M, &rate_[cur_].M, cache_M_, tangent_M_, -u_M, w, rate_[cur_ ^ 1].M);
  }

  double regressor_norm(const VecN& a) const noexcept {
    const double n = a.norm();
    return cfg_.regressor_norm == RegressorNorm::induced_2 ? n : std::sqrt(static_cast<double>(N)) * n;
  }

  double sign(double x) const noexcept {
    if (cfg_.sign == SignFunction::smooth) return std::tanh(x / cfg_.sign_epsilon);
    return static_cast<double>((x > 0.0) - (x < 0.0));
  }
  VecN sign(const VecN& x) const noexcept {
    VecN s;
    for (int i = 0; i < N; ++i) s(i) = sign(x(i));
    return s;
  }

  // vec(a b^T) = b kron a.
  static VecNN vec_outer(const VecN& a, const VecN& b) noexcept {
    VecNN v;
    for (int j = 0; j < N; ++j) v.template segment<N>(j * N) = a * b(j);
    return v;
  }

  Config cfg_{};
  Padded w_{};
  // Double buffer of weight derivatives: rate_[cur_] is the last tick's (the algebraic loop's
  // previous value), rate_[cur_ ^ 1] the one being computed.
  Padded rate_[2]{};
  // |thetahat_i|^2, kept from the last clip for the projection.
  struct SquaredNorms {
    double M = 0.0, C = 0.0, F = 0.0, G = 0.0;
  } norm2_{};
  double rate_norm2_M_ = 0.0;  // |rate_[cur_].M|^2, for the loop gain
  int cur_ = 0;
  double ehat_ = 0.0;
  double s_ = 1.0;
  VecNN xixi_ = VecNN::Zero();
  Diagnostics diag_{};
  Counters counters_{};
  typename NetM::Cache cache_M_{};
  typename NetC::Cache cache_C_{};
  typename NetF::Cache cache_F_{};
  typename NetG::Cache cache_G_{};
  typename NetM::Tangent tangent_M_{}, tangent_Mx_{}, tangent_H_{};
  ThetaM hv_ = ThetaM::Zero();
  LoopSolveWorkspace* loop_ws_ = nullptr;  // exact_solve only
};

// The paper's controller on a two-link arm.
using PaperController = Controller<2>;

}  // namespace sslbpinn::core
