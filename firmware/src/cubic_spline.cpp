// SPDX-License-Identifier: Apache-2.0
// Cubic splines: the rest-to-rest spline with two free knots, the periodic spline, and the
// extreme values of a piece.
#include "cubic_spline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sslbpinn::firmware {
namespace {

// Solves the tridiagonal system lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i]
// (lower[0] and upper[n-1] unused) in place of rhs. Without pivoting: both splines' systems are
// diagonally dominant.
void solve_tridiagonal(std::vector<double> lower, std::vector<double> diag, std::vector<double> upper,
                       std::vector<double>& rhs) {
  const std::size_t n = diag.size();
  for (std::size_t i = 1; i < n; ++i) {
    const double w = lower[i] / diag[i - 1];
    diag[i] -= w * upper[i - 1];
    rhs[i] -= w * rhs[i - 1];
  }
  rhs[n - 1] /= diag[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) rhs[i] = (rhs[i] - upper[i] * rhs[i + 1]) / diag[i];
}

// The pieces of the spline with knot values y and second derivatives m at the knots x.
std::vector<CubicPiece> pieces_from_second_derivatives(std::span<const double> x, std::span<const double> y,
                                                       std::span<const double> m) {
  std::vector<CubicPiece> p(x.size() - 1);
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double h = x[k + 1] - x[k];
    p[k].a = y[k];
    p[k].b = (y[k + 1] - y[k]) / h - h * (2.0 * m[k] + m[k + 1]) / 6.0;
    p[k].c = 0.5 * m[k];
    p[k].d = (m[k + 1] - m[k]) / (6.0 * h);
  }
  return p;
}

}  // namespace

std::vector<double> rest_to_rest_knots(std::span<const double> x) {
  if (x.size() < 2) throw std::invalid_argument("rest_to_rest_knots: at least two rows");
  const std::size_t n = x.size() - 1;
  std::vector<double> k;
  k.reserve(x.size() + 2);
  k.push_back(x[0]);
  if (n == 1) {
    const double T = x[1] - x[0];
    k.push_back(x[0] + T / 3.0);
    k.push_back(x[0] + 2.0 * T / 3.0);
  } else {
    k.push_back(0.5 * (x[0] + x[1]));
    for (std::size_t i = 1; i < n; ++i) k.push_back(x[i]);
    k.push_back(0.5 * (x[n - 1] + x[n]));
  }
  k.push_back(x[n]);
  return k;
}

std::vector<CubicPiece> rest_to_rest_pieces(std::span<const double> knots, std::span<const double> y) {
  if (y.size() < 2 || knots.size() != y.size() + 2)
    throw std::invalid_argument("rest_to_rest_pieces: the knots of rest_to_rest_knots for the rows' values");
  const std::size_t m = knots.size() - 1;  // intervals; unknowns M_1 .. M_{m-1}, M_0 = M_m = 0
  std::vector<double> h(m);
  for (std::size_t k = 0; k < m; ++k) h[k] = knots[k + 1] - knots[k];
  // Knot values y_k = alpha_k + beta_k M_k: the rows' values are known (beta = 0); the free knots'
  // follow from the end velocities (zero) and accelerations (zero):
  //   qd(x_0) = 0: y_1 = y_0 + h_0^2 M_1 / 6,   qd(x_m) = 0: y_{m-1} = y_m + h_{m-1}^2 M_{m-1} / 6.
  std::vector<double> alpha(m + 1), beta(m + 1, 0.0);
  const std::size_t rows = y.size();
  alpha[0] = y[0];
  for (std::size_t i = 1; i + 1 < rows; ++i) alpha[i + 1] = y[i];  // row i > 0 is knot i + 1
  alpha[m] = y[rows - 1];
  alpha[1] = y[0];
  beta[1] = h[0] * h[0] / 6.0;
  alpha[m - 1] = y[rows - 1];
  beta[m - 1] = h[m - 1] * h[m - 1] / 6.0;
  // C2 at knot k: h_{k-1} M_{k-1} + 2 (h_{k-1} + h_k) M_k + h_k M_{k+1}
  //             = 6 ((y_{k+1} - y_k) / h_k - (y_k - y_{k-1}) / h_{k-1}), the free y's substituted.
  const std::size_t n = m - 1;
  std::vector<double> lower(n), diag(n), upper(n), rhs(n);
  for (std::size_t k = 1; k < m; ++k) {
    const double cp = 1.0 / h[k], cm = 1.0 / h[k - 1], c0 = -(cp + cm);
    lower[k - 1] = h[k - 1] - 6.0 * cm * beta[k - 1];
    diag[k - 1] = 2.0 * (h[k - 1] + h[k]) - 6.0 * c0 * beta[k];
    upper[k - 1] = h[k] - 6.0 * cp * beta[k + 1];
    rhs[k - 1] = 6.0 * (cp * alpha[k + 1] + c0 * alpha[k] + cm * alpha[k - 1]);
  }
  solve_tridiagonal(std::move(lower), std::move(diag), std::move(upper), rhs);
  std::vector<double> M(m + 1, 0.0), value(m + 1);
  for (std::size_t k = 1; k < m; ++k) M[k] = rhs[k - 1];
  for (std::size_t k = 0; k <= m; ++k) value[k] = beta[k] == 0.0 ? alpha[k] : alpha[k] + beta[k] * M[k];
  return pieces_from_second_derivatives(knots, value, M);
}

std::vector<CubicPiece> periodic_pieces(std::span<const double> x, std::span<const double> y) {
  if (x.size() < 2 || y.size() != x.size()) throw std::invalid_argument("periodic_pieces: at least two rows");
  const std::size_t n = x.size() - 1;  // intervals; unknowns M_1 .. M_n, M_0 = M_n
  std::vector<double> value(y.begin(), y.end());
  value[n] = value[0];
  std::vector<double> M(n + 1, 0.0);
  if (n >= 2) {
    std::vector<double> h(n);
    for (std::size_t k = 0; k < n; ++k) h[k] = x[k + 1] - x[k];
    // Row i = k - 1 for knot k = 1 .. n; knot n's neighbours across the wrap are knots n-1 and 1.
    std::vector<double> lower(n), diag(n), upper(n), rhs(n);
    for (std::size_t k = 1; k <= n; ++k) {
      const double hm = h[k - 1], hp = k < n ? h[k] : h[0];
      const double ynext = k < n ? value[k + 1] : value[1];
      lower[k - 1] = hm;
      diag[k - 1] = 2.0 * (hm + hp);
      upper[k - 1] = hp;
      rhs[k - 1] = 6.0 * ((ynext - value[k]) / hp - (value[k] - value[k - 1]) / hm);
    }
    // Sherman-Morrison: A = T + u v^T with the corners A[0][n-1] = lower[0] and A[n-1][0] =
    // upper[n-1] moved into u = (gamma, 0, .., 0, upper[n-1]), v = (1, 0, .., 0, lower[0] / gamma).
    const double corner_top = lower[0], corner_bottom = upper[n - 1];
    const double gamma = -diag[0];
    std::vector<double> d2 = diag;
    d2[0] -= gamma;
    d2[n - 1] -= corner_bottom * corner_top / gamma;
    std::vector<double> u(n, 0.0);
    u[0] = gamma;
    u[n - 1] = corner_bottom;
    std::vector<double> lo = lower, up = upper;
    lo[0] = 0.0;
    up[n - 1] = 0.0;
    solve_tridiagonal(lo, d2, up, rhs);
    solve_tridiagonal(lo, d2, up, u);
    const double fact =
        (rhs[0] + corner_top * rhs[n - 1] / gamma) / (1.0 + u[0] + corner_top * u[n - 1] / gamma);
    for (std::size_t i = 0; i < n; ++i) M[i + 1] = rhs[i] - fact * u[i];
    M[0] = M[n];
  }
  return pieces_from_second_derivatives(x, value, M);
}

std::size_t find_interval(std::span<const double> knots, double x) noexcept {
  const auto it = std::upper_bound(knots.begin(), knots.end(), x);
  const auto k = static_cast<std::size_t>(it - knots.begin());
  if (k == 0) return 0;
  return std::min(k - 1, knots.size() - 2);
}

Extremes extremes(const CubicPiece& p, double h) noexcept {
  const CubicDerivatives at0 = evaluate(p, 0.0);
  Extremes e = Extremes::at(0.0, at0.q, at0.qd);
  const auto consider = [&](double s) {
    const CubicDerivatives v = evaluate(p, s);
    e.consider(s, v.q, v.qd);
  };
  consider(h);
  const auto inside = [&](double s) {
    if (s > 0.0 && s < h) consider(s);
  };
  // Roots of qd = b + 2 c s + 3 d s^2 (the extrema of q), by the cancellation-free formula.
  const double A = 3.0 * p.d, B = 2.0 * p.c, C = p.b;
  if (A == 0.0) {
    if (B != 0.0) inside(-C / B);
  } else {
    const double disc = B * B - 4.0 * A * C;
    if (disc >= 0.0) {
      const double r = -0.5 * (B + std::copysign(std::sqrt(disc), B));
      inside(r / A);
      if (r != 0.0) inside(C / r);
    }
  }
  // The root of qdd = 2 c + 6 d s (the extremum of qd).
  if (p.d != 0.0) inside(-p.c / (3.0 * p.d));
  return e;
}

}  // namespace sslbpinn::firmware
