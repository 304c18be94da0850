// SPDX-License-Identifier: Apache-2.0
// An N-link planar revolute arm from link masses and lengths: M from the link Jacobians,
// C from the Christoffel symbols of M (so Mdot - 2C is skew by construction).
#pragma once

#include <array>
#include <cmath>

#include "sslbpinn/core/types.hpp"

// GCC 12 reports the links' indices of a one-link arm as out of bounds (2^64 - 2^31) after
// unrolling the loops below; every index is in [0, N).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif

namespace sslbpinn::sim {

struct PlanarLink {
  double mass = 1.0;         // [kg]
  double length = 0.5;       // [m]
  double com = 0.25;         // distance of the centre of mass from the joint [m]
  double inertia = 0.02;     // about the centre of mass [kg m^2]
  double viscous = 1.0;      // [N m s]
  double coulomb = 0.0;      // tanh-smoothed Coulomb friction [N m], as the two-link arm's fs
};

template <int N>
class PlanarArm {
 public:
  static constexpr int kJoints = N;
  using Vec = core::Vec<N>;
  using Mat = core::Mat<N>;
  using Links = std::array<PlanarLink, static_cast<std::size_t>(N)>;

  PlanarArm() = default;
  explicit PlanarArm(const Links& links) : links_(links) {}
  [[nodiscard]] const Links& links() const noexcept { return links_; }

  // M_kj = sum_i m_i sum_{a>=k, b>=j, a,b<=i} l_a l_b cos(th_a - th_b) + sum_{i>=max(k,j)} I_i,
  // th_a = q_0 + ... + q_a, l_a = length_a for a < i and com_i for a = i.
  [[nodiscard]] Mat M(const Vec& q) const noexcept {
    const Vec th = angles(q);
    Mat m = Mat::Zero();
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = std::max(k, j); i < N; ++i) {
          double s = 0.0;
          for (int a = k; a <= i; ++a)
            for (int b = j; b <= i; ++b) s += lever(a, i) * lever(b, i) * std::cos(th(a) - th(b));
          m(k, j) += links_[static_cast<std::size_t>(i)].mass * s + links_[static_cast<std::size_t>(i)].inertia;
        }
    return m;
  }

  // dM_kj / dq_n.
  [[nodiscard]] Mat dM(const Vec& q, int n) const noexcept {
    const Vec th = angles(q);
    Mat m = Mat::Zero();
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = std::max(k, j); i < N; ++i) {
          double s = 0.0;
          for (int a = k; a <= i; ++a)
            for (int b = j; b <= i; ++b) {
              const double dth = static_cast<double>((n <= a) - (n <= b));
              if (dth != 0.0) s -= lever(a, i) * lever(b, i) * std::sin(th(a) - th(b)) * dth;
            }
          m(k, j) += links_[static_cast<std::size_t>(i)].mass * s;
        }
    return m;
  }

  [[nodiscard]] Mat M_dot(const Vec& q, const Vec& qd) const noexcept {
    Mat m = Mat::Zero();
    for (int n = 0; n < N; ++n) m += dM(q, n) * qd(n);
    return m;
  }

  // C_kj = sum_i c_ijk qd_i,  c_ijk = (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) / 2.
  [[nodiscard]] Mat C(const Vec& q, const Vec& qd) const noexcept {
    std::array<Mat, static_cast<std::size_t>(N)> d;
    for (int n = 0; n < N; ++n) d[static_cast<std::size_t>(n)] = dM(q, n);
    Mat c = Mat::Zero();
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i)
          c(k, j) += 0.5 * (d[idx(i)](k, j) + d[idx(j)](k, i) - d[idx(k)](i, j)) * qd(i);
    return c;
  }

  [[nodiscard]] Vec F(const Vec& qd) const noexcept {
    Vec f;
    for (int i = 0; i < N; ++i) {
      const PlanarLink& l = links_[idx(i)];
      f(i) = l.viscous * qd(i);
      if (l.coulomb != 0.0) f(i) += l.coulomb * std::tanh(qd(i));
    }
    return f;
  }
  [[nodiscard]] Vec G(const Vec&) const noexcept { return Vec::Zero(); }  // planar

 private:
  static constexpr std::size_t idx(int i) noexcept { return static_cast<std::size_t>(i); }
  static Vec angles(const Vec& q) noexcept {
    Vec th;
    double s = 0.0;
    for (int i = 0; i < N; ++i) th(i) = (s += q(i));
    return th;
  }
  double lever(int a, int i) const noexcept {
    return a < i ? links_[idx(a)].length : links_[idx(i)].com;
  }
  Links links_{};
};

// A three-link arm of the paper's two-link scale (M_11 of a few kg m^2, the distal link about
// 0.2 kg m^2 like p2), for the genericity checks.
inline PlanarArm<3> three_link_arm() {
  PlanarArm<3>::Links l{};
  l[0] = {6.0, 0.6, 0.3, 0.25, 5.0, 0.0};
  l[1] = {4.0, 0.5, 0.25, 0.12, 2.0, 0.0};
  l[2] = {2.5, 0.4, 0.2, 0.08, 1.0, 0.0};
  return PlanarArm<3>(l);
}

}  // namespace sslbpinn::sim

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
