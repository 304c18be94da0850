// SPDX-License-Identifier: Apache-2.0
// The SS-LbPINN step as a reader of the paper would first write it: dynamic-size Eigen, explicit
// Kronecker products, each weight Jacobian and its time derivative formed as a matrix
// (docs/math.md, sections 2 to 5; default options only: previous-tick algebraic loop, scalar terms
// times the vector of ones, exact sgn, induced 2-norm, no G network). The benchmark's anchor for
// what the core's fixed-size products save, and an independent check of the core in a test.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <unsupported/Eigen/KroneckerProduct>

namespace sslbpinn::bench {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// One tanh network: `hidden` layers of `width` units with an appended bias entry, linear output.
class LiteralNet {
 public:
  LiteralNet(int in, int out, int width = 7, int hidden = 3) : in_(in), out_(out), width_(width), hidden_(hidden) {}

  [[nodiscard]] int params() const {
    return (in_ + 1) * width_ + (hidden_ - 1) * (width_ + 1) * width_ + (width_ + 1) * out_;
  }

  // Evaluates the net at x and keeps every layer for the Jacobians.
  void evaluate(const VectorXd& theta, const VectorXd& x) {
    v_ = unpack(theta);
    phi_.assign(1, VectorXd(in_ + 1));
    phi_[0] << x, 1.0;
    h_.clear();
    for (int j = 0; j < hidden_; ++j) {
      const VectorXd z = v_[static_cast<std::size_t>(j)].transpose() * phi_.back();
      VectorXd h = z.array().tanh().matrix();
      h_.push_back(h);
      VectorXd p(width_ + 1);
      p << h, 1.0;
      phi_.push_back(p);
    }
    y_ = v_.back().transpose() * phi_.back();
  }
  [[nodiscard]] const VectorXd& output() const { return y_; }

  // dPhi/dtheta (out x params): block j = P_j (I kron phi_j^T), P_k = I, P_{j-1} = P_j v_j^T phi_j'.
  [[nodiscard]] MatrixXd weight_jacobian() const {
    MatrixXd J(out_, params());
    MatrixXd P = MatrixXd::Identity(out_, out_);
    int col = params();
    for (int j = hidden_; j >= 0; --j) {
      const auto ju = static_cast<std::size_t>(j);
      const MatrixXd block = P * Eigen::kroneckerProduct(MatrixXd::Identity(P.cols(), P.cols()),
                                                         MatrixXd(phi_[ju].transpose()));
      col -= static_cast<int>(block.cols());
      J.middleCols(col, block.cols()) = block;
      if (j > 0) P = P * v_[ju].transpose() * activation_jacobian(j);
    }
    return J;
  }

  // dPhi/dx (out x in): P_{-1} without the bias column.
  [[nodiscard]] MatrixXd input_jacobian() const {
    MatrixXd P = MatrixXd::Identity(out_, out_);
    for (int j = hidden_; j > 0; --j) P = P * v_[static_cast<std::size_t>(j)].transpose() * activation_jacobian(j);
    return (P * v_[0].transpose()).leftCols(in_);
  }

  // d/dt of weight_jacobian() along (xdot, thetadot): the same recursion carried in forward mode.
  [[nodiscard]] MatrixXd weight_jacobian_dot(const VectorXd& xdot, const VectorXd& thetadot) const {
    const std::vector<MatrixXd> vd = unpack(thetadot);
    // Tangents of every layer's input phi_j and of its activation Jacobian phi_j'.
    std::vector<VectorXd> dphi(1, VectorXd::Zero(in_ + 1));
    dphi[0].head(in_) = xdot;
    std::vector<MatrixXd> dact(static_cast<std::size_t>(hidden_) + 1);
    for (int j = 0; j < hidden_; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      const VectorXd dz = vd[ju].transpose() * phi_[ju] + v_[ju].transpose() * dphi[ju];
      const VectorXd& h = h_[ju];
      const VectorXd d1 = (1.0 - h.array().square()).matrix();
      VectorXd dp = VectorXd::Zero(width_ + 1);
      dp.head(width_) = d1.cwiseProduct(dz);
      dphi.push_back(dp);
      MatrixXd da = MatrixXd::Zero(width_ + 1, width_);
      da.topRows(width_).diagonal() = (-2.0 * h.array() * d1.array() * dz.array()).matrix();
      dact[ju + 1] = da;
    }
    MatrixXd J(out_, params());
    MatrixXd P = MatrixXd::Identity(out_, out_), dP = MatrixXd::Zero(out_, out_);
    int col = params();
    for (int j = hidden_; j >= 0; --j) {
      const auto ju = static_cast<std::size_t>(j);
      const MatrixXd I = MatrixXd::Identity(P.cols(), P.cols());
      const MatrixXd block = dP * Eigen::kroneckerProduct(I, MatrixXd(phi_[ju].transpose())) +
                             P * Eigen::kroneckerProduct(I, MatrixXd(dphi[ju].transpose()));
      col -= static_cast<int>(block.cols());
      J.middleCols(col, block.cols()) = block;
      if (j > 0) {
        const MatrixXd A = activation_jacobian(j);
        dP = dP * v_[ju].transpose() * A + P * vd[ju].transpose() * A + P * v_[ju].transpose() * dact[ju];
        P = P * v_[ju].transpose() * A;
      }
    }
    return J;
  }

 private:
  // phi_j' = d phi_j / d z_j: diag(1 - h^2) over a zero row for the bias entry.
  [[nodiscard]] MatrixXd activation_jacobian(int j) const {
    MatrixXd a = MatrixXd::Zero(width_ + 1, width_);
    a.topRows(width_).diagonal() = (1.0 - h_[static_cast<std::size_t>(j) - 1].array().square()).matrix();
    return a;
  }

  // theta = [vec(v_0); ...; vec(v_k)], each matrix column-major.
  [[nodiscard]] std::vector<MatrixXd> unpack(const VectorXd& theta) const {
    std::vector<MatrixXd> v;
    int at = 0;
    for (int j = 0; j <= hidden_; ++j) {
      const int rows = j == 0 ? in_ + 1 : width_ + 1;
      const int cols = j == hidden_ ? out_ : width_;
      v.emplace_back(Eigen::Map<const MatrixXd>(theta.data() + at, rows, cols));
      at += rows * cols;
    }
    return v;
  }

  int in_, out_, width_, hidden_;
  std::vector<MatrixXd> v_;
  std::vector<VectorXd> phi_, h_;
  VectorXd y_;
};

struct LiteralGains {
  double alpha = 3.8, k1 = 15.1, k2 = 0.5, k3 = 0.5, k4 = 0.3;
  double gamma_M = 1.1, gamma_C = 11.5, gamma_F = 9.0;
  double gamma1 = 186.1, gamma2 = 1.2, gamma3 = 6.5, gamma4 = 2.7;
  double theta_bar = 50.0, margin = 0.05;
};

// The controller for n joints; `sslbpinn` false is the baseline (Ehat still integrated, not fed back).
class LiteralController {
 public:
  LiteralController(int n, bool sslbpinn, const VectorXd& xi, const LiteralGains& g = {})
      : n_(n), ss_(sslbpinn), xi_(xi), g_(g), M_(n, n * n), C_(2 * n, n * n), F_(n, n) {}

  [[nodiscard]] int params_M() const { return M_.params(); }
  [[nodiscard]] int params_C() const { return C_.params(); }
  [[nodiscard]] int params_F() const { return F_.params(); }

  void reset(const VectorXd& theta_M, const VectorXd& theta_C, const VectorXd& theta_F) {
    th_M_ = theta_M;
    th_C_ = theta_C;
    th_F_ = theta_F;
    thd_M_prev_ = VectorXd::Zero(theta_M.size());
    ehat_ = 0.0;
  }

  VectorXd step(const VectorXd& q, const VectorXd& qd, const VectorXd& q_d, const VectorXd& qd_d,
                const VectorXd& qdd_d, double dt) {
    const MatrixXd I = MatrixXd::Identity(n_, n_);
    const VectorXd e = q - q_d, edot = qd - qd_d, r = edot + g_.alpha * e;
    const VectorXd a_C = qd_d - g_.alpha * e, a_M = qdd_d - g_.alpha * edot;
    const MatrixXd Q_C = Eigen::kroneckerProduct(MatrixXd(a_C.transpose()), I);
    const MatrixXd Q_M = Eigen::kroneckerProduct(MatrixXd(a_M.transpose()), I);
    VectorXd x_C(2 * n_);
    x_C << q, qd;
    M_.evaluate(th_M_, q);
    C_.evaluate(th_C_, x_C);
    F_.evaluate(th_F_, qd);

    const double sliding = g_.k2 + g_.k3 * a_C.norm() + g_.k4 * a_M.norm();
    const VectorXd tau = Q_C * C_.output() + F_.output() + Q_M * M_.output() - g_.k1 * r - e -
                         sliding * r.unaryExpr([](double v) { return sgn(v); });

    const double etilde = -ehat_;
    const VectorXd xixi = Eigen::kroneckerProduct(xi_, xi_);
    const VectorXd w = ss_ ? VectorXd(xixi * etilde) : VectorXd::Zero(n_ * n_);
    const MatrixXd J_M = M_.weight_jacobian(), J_C = C_.weight_jacobian(), J_F = F_.weight_jacobian();
    VectorXd thd_M, thd_C;
    if (ss_) {
      const MatrixXd dJ_M = M_.weight_jacobian_dot(qd, thd_M_prev_);
      thd_M = g_.gamma_M * (dJ_M.transpose() * w - J_M.transpose() * Q_M.transpose() * r);
      thd_C = g_.gamma_C * (-2.0 * J_C.transpose() * w - J_C.transpose() * Q_C.transpose() * r);
    } else {
      thd_M = -g_.gamma_M * J_M.transpose() * Q_M.transpose() * r;
      thd_C = -g_.gamma_C * J_C.transpose() * Q_C.transpose() * r;
    }
    VectorXd thd_F = -g_.gamma_F * J_F.transpose() * r;
    project(th_M_, thd_M);
    project(th_C_, thd_C);
    project(th_F_, thd_F);

    const double s = xi_.sum() * xi_.sum();
    const double skew = xixi.dot(M_.input_jacobian() * qd - 2.0 * C_.output());
    const double ehat_dot =
        skew + s * (g_.gamma1 * etilde + (g_.gamma2 + g_.gamma3 + g_.gamma4 * qd.norm()) * sgn(etilde));

    th_M_ += dt * thd_M;
    th_C_ += dt * thd_C;
    th_F_ += dt * thd_F;
    clip(th_M_);
    clip(th_C_);
    clip(th_F_);
    ehat_ += dt * ehat_dot;
    thd_M_prev_ = thd_M;
    return tau;
  }

  [[nodiscard]] const VectorXd& theta_M() const { return th_M_; }
  [[nodiscard]] const VectorXd& theta_C() const { return th_C_; }
  [[nodiscard]] const VectorXd& theta_F() const { return th_F_; }
  [[nodiscard]] double ehat() const { return ehat_; }

 private:
  static double sgn(double v) { return static_cast<double>((v > 0.0) - (v < 0.0)); }
  void project(const VectorXd& theta, VectorXd& u) const {
    const double t0 = (1.0 - g_.margin) * g_.theta_bar;
    const double p = (theta.squaredNorm() - t0 * t0) / (g_.theta_bar * g_.theta_bar - t0 * t0);
    const double dot = theta.dot(u);
    if (p > 0.0 && dot > 0.0) u -= std::min(1.0, p) * dot / theta.squaredNorm() * theta;
  }
  void clip(VectorXd& theta) const {
    const double nrm = theta.norm();
    if (nrm > g_.theta_bar) theta *= g_.theta_bar / nrm;
  }

  int n_;
  bool ss_;
  VectorXd xi_;
  LiteralGains g_;
  LiteralNet M_, C_, F_;
  VectorXd th_M_, th_C_, th_F_, thd_M_prev_;
  double ehat_ = 0.0;
};

}  // namespace sslbpinn::bench
