// SPDX-License-Identifier: Apache-2.0
// Integrates an arm's dynamics M qdd + C qd + F + G = tau by RK4 with zero-order-hold torque.
#pragma once

#include <Eigen/Cholesky>

#include "sslbpinn/core/types.hpp"

namespace sslbpinn::sim {

// Plant: any arm with kJoints and M, C, F, G (TwoLinkArm, PlanarArm<N>).
template <typename Plant>
class RigidBodySim {
 public:
  static constexpr int N = Plant::kJoints;
  using Vec = core::Vec<N>;
  using Mat = core::Mat<N>;

  explicit RigidBodySim(const Plant& plant, const Vec& q0 = Vec::Zero(), const Vec& qd0 = Vec::Zero())
      : plant_(plant), q_(q0), qd_(qd0) {}

  [[nodiscard]] const Plant& plant() const noexcept { return plant_; }
  [[nodiscard]] const Vec& q() const noexcept { return q_; }
  [[nodiscard]] const Vec& qd() const noexcept { return qd_; }
  void set_state(const Vec& q, const Vec& qd) noexcept {
    q_ = q;
    qd_ = qd;
  }

  // qdd = M(q)^{-1} (tau - C(q, qd) qd - F(qd) - G(q)); M is symmetric positive definite.
  [[nodiscard]] Vec acceleration(const Vec& q, const Vec& qd, const Vec& tau) const noexcept {
    const Mat m = plant_.M(q);
    const Vec rhs = tau - plant_.C(q, qd) * qd - plant_.F(qd) - plant_.G(q);
    return m.llt().solve(rhs);
  }

  // Advances the state by dt with tau held, in `substeps` RK4 steps.
  void step(const Vec& tau, double dt, int substeps = 1) noexcept {
    const double h = dt / substeps;
    for (int s = 0; s < substeps; ++s) {
      const Vec k1q = qd_, k1v = acceleration(q_, qd_, tau);
      const Vec k2q = qd_ + 0.5 * h * k1v, k2v = acceleration(q_ + 0.5 * h * k1q, k2q, tau);
      const Vec k3q = qd_ + 0.5 * h * k2v, k3v = acceleration(q_ + 0.5 * h * k2q, k3q, tau);
      const Vec k4q = qd_ + h * k3v, k4v = acceleration(q_ + h * k3q, k4q, tau);
      q_ += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
      qd_ += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
  }

 private:
  Plant plant_;
  Vec q_, qd_;
};

}  // namespace sslbpinn::sim
