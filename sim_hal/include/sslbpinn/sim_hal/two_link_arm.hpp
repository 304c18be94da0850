// SPDX-License-Identifier: Apache-2.0
// The two-link planar revolute arm of the paper's simulation, in the lab's parameter form.
#pragma once

#include <cmath>

#include "sslbpinn/core/types.hpp"

namespace sslbpinn::sim {

using core::Mat;
using core::Vec;

struct TwoLinkParameters {
  double p1 = 3.473, p2 = 0.196, p3 = 0.242;  // inertia [kg m^2]
  double fd1 = 5.3, fd2 = 1.1;                // viscous friction [N m s]
  double fs1 = 8.45, fs2 = 2.35;              // Coulomb friction, tanh-smoothed [N m]
  // Gravity for a vertical arm, G = [g1 cos q1 + g2 cos(q1 + q2); g2 cos(q1 + q2)] [N m];
  // zero for the planar arm of the paper.
  double g1 = 0.0, g2 = 0.0;
};

// M, C (Christoffel form, so Mdot - 2C is skew), F and G as the paper's model states them.
class TwoLinkArm {
 public:
  static constexpr int kJoints = 2;
  using Parameters = TwoLinkParameters;

  TwoLinkArm() = default;
  explicit TwoLinkArm(const Parameters& p) : p_(p) {}
  [[nodiscard]] const Parameters& parameters() const noexcept { return p_; }

  [[nodiscard]] Mat<2> M(const Vec<2>& q) const noexcept {
    const double c2 = std::cos(q(1));
    Mat<2> m;
    m << p_.p1 + 2.0 * p_.p3 * c2, p_.p2 + p_.p3 * c2, p_.p2 + p_.p3 * c2, p_.p2;
    return m;
  }
  [[nodiscard]] Mat<2> C(const Vec<2>& q, const Vec<2>& qd) const noexcept {
    const double s2 = std::sin(q(1));
    Mat<2> c;
    c << -p_.p3 * s2 * qd(1), -p_.p3 * s2 * (qd(0) + qd(1)), p_.p3 * s2 * qd(0), 0.0;
    return c;
  }
  [[nodiscard]] Vec<2> F(const Vec<2>& qd) const noexcept {
    return {p_.fd1 * qd(0) + p_.fs1 * std::tanh(qd(0)), p_.fd2 * qd(1) + p_.fs2 * std::tanh(qd(1))};
  }
  [[nodiscard]] Vec<2> G(const Vec<2>& q) const noexcept {
    const double c12 = std::cos(q(0) + q(1));
    return {p_.g1 * std::cos(q(0)) + p_.g2 * c12, p_.g2 * c12};
  }
  // dM/dt along qd, in closed form (for the skew-symmetry checks).
  [[nodiscard]] Mat<2> M_dot(const Vec<2>& q, const Vec<2>& qd) const noexcept {
    const double d = -p_.p3 * std::sin(q(1)) * qd(1);
    Mat<2> m;
    m << 2.0 * d, d, d, 0.0;
    return m;
  }

 private:
  Parameters p_{};
};

}  // namespace sslbpinn::sim
