// SPDX-License-Identifier: Apache-2.0
// Cubic splines of the csv trajectory (docs/trajectories.md): C2 interpolants of one joint's
// positions over shared knots, either at rest at both ends or periodic, and the extreme values of
// one cubic piece for the limit checks.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace sslbpinn::firmware {

// q(s) = a + b s + c s^2 + d s^3 with s = x - x_k on the piece's interval [x_k, x_k+1].
struct CubicPiece {
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
};

// The knots of the rest-to-rest spline through rows at `x` (at least two, increasing): the rows'
// knots plus two free ones, in the middle of the first and of the last interval (at a third and
// two thirds of the only interval for two rows). Row i > 0 is knot i + 1.
[[nodiscard]] std::vector<double> rest_to_rest_knots(std::span<const double> x);

// The C2 spline on `knots` (rest_to_rest_knots of the rows) through the rows' values `y` with
// velocity and acceleration zero at both ends (Biagiotti & Melchiorri, sec. 4.4: the two free
// knots' values are unknowns eliminated from the tridiagonal system of the knots' second
// derivatives, solved with the Thomas algorithm). One piece per knot interval.
[[nodiscard]] std::vector<CubicPiece> rest_to_rest_pieces(std::span<const double> knots, std::span<const double> y);

// The periodic C2 spline through (x_i, y_i) with y's last value taken as its first: q, qd and qdd
// agree at x_0 and x_n. A cyclic tridiagonal system, solved by Sherman-Morrison on Thomas.
[[nodiscard]] std::vector<CubicPiece> periodic_pieces(std::span<const double> x, std::span<const double> y);

// The interval k (0 .. knots.size() - 2) with knots[k] <= x < knots[k + 1], clamped to the first
// and the last. Binary search, allocation-free.
[[nodiscard]] std::size_t find_interval(std::span<const double> knots, double x) noexcept;

struct CubicDerivatives {
  double q = 0.0, qd = 0.0, qdd = 0.0;
};
[[nodiscard]] inline CubicDerivatives evaluate(const CubicPiece& p, double s) noexcept {
  return {p.a + s * (p.b + s * (p.c + s * p.d)), p.b + s * (2.0 * p.c + s * 3.0 * p.d), 2.0 * p.c + s * 6.0 * p.d};
}

// The extreme values of q and qd over s in [0, h], and where they are: at the ends or at the
// roots of qd (for q) and qdd (for qd), found in closed form.
// The least and largest q and qd of a segment, and where (s from its start) they are.
struct Extremes {
  double q_min, s_q_min, q_max, s_q_max;
  double qd_min, s_qd_min, qd_max, s_qd_max;
  [[nodiscard]] static Extremes at(double s, double q, double qd) noexcept { return {q, s, q, s, qd, s, qd, s}; }
  void consider(double s, double q, double qd) noexcept {
    if (q < q_min) {
      q_min = q;
      s_q_min = s;
    }
    if (q > q_max) {
      q_max = q;
      s_q_max = s;
    }
    if (qd < qd_min) {
      qd_min = qd;
      s_qd_min = s;
    }
    if (qd > qd_max) {
      qd_max = qd;
      s_qd_max = s;
    }
  }
};
[[nodiscard]] Extremes extremes(const CubicPiece& p, double h) noexcept;

}  // namespace sslbpinn::firmware
