// SPDX-License-Identifier: Apache-2.0
// Smooth projection of an update onto the ball |theta| <= theta_bar (Krstic et al. 1995, App. E;
// docs/math.md, section 5).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace sslbpinn::core {

struct ProjectionBound {
  double theta_bar = 50.0;  // radius of the admissible ball
  double margin = 0.05;     // the operator is the identity inside (1 - margin) theta_bar
};

struct ProjectionCounters {
  long active = 0;   // ticks on which the operator changed the update
  long clipped = 0;  // ticks on which the Euler step crossed theta_bar and was pulled back
};

// proj(tau) = tau - min(1, P) (theta^T tau / |theta|^2) theta when P(theta) > 0 and theta^T tau > 0,
// with P = (|theta|^2 - theta_0^2) / (theta_bar^2 - theta_0^2), theta_0 = (1 - margin) theta_bar.
// Returns whether it was active. In continuous time theta^T proj <= 0 on the boundary.
template <typename Th, typename Tau>
inline bool project_update(const Eigen::MatrixBase<Th>& theta, Eigen::MatrixBase<Tau>& tau,
                           const ProjectionBound& b) noexcept {
  const double n2 = theta.squaredNorm();
  const double t0 = (1.0 - b.margin) * b.theta_bar;
  const double p = (n2 - t0 * t0) / (b.theta_bar * b.theta_bar - t0 * t0);
  const double dot = theta.dot(tau);
  if (p <= 0.0 || dot <= 0.0) return false;
  tau -= (std::min(1.0, p) * dot / n2) * theta;
  return true;
}

// The same with |theta|^2 known (n2): the dot product is formed only where the operator can act.
template <typename Th, typename Tau>
inline bool project_update(const Eigen::MatrixBase<Th>& theta, double n2, Eigen::MatrixBase<Tau>& tau,
                           const ProjectionBound& b) noexcept {
  const double t0 = (1.0 - b.margin) * b.theta_bar;
  const double p = (n2 - t0 * t0) / (b.theta_bar * b.theta_bar - t0 * t0);
  if (p <= 0.0) return false;
  const double dot = theta.dot(tau);
  if (dot <= 0.0) return false;
  tau -= (std::min(1.0, p) * dot / n2) * theta;
  return true;
}

// A discrete-time step can creep past the bound: pull theta back radially. Returns whether it did.
template <typename Th>
inline bool clip_to_ball(Eigen::MatrixBase<Th>& theta, const ProjectionBound& b) noexcept {
  const double n = theta.norm();
  if (n <= b.theta_bar) return false;
  theta *= b.theta_bar / n;
  return true;
}

// The same with |theta|^2 known (n2), which it updates when it clips.
template <typename Th>
inline bool clip_to_ball(Eigen::MatrixBase<Th>& theta, double& n2, const ProjectionBound& b) noexcept {
  const double n = std::sqrt(n2);
  if (n <= b.theta_bar) return false;
  theta *= b.theta_bar / n;
  n2 = theta.squaredNorm();
  return true;
}

}  // namespace sslbpinn::core
