// SPDX-License-Identifier: Apache-2.0
// Fixed-size value types shared by the controller, the plants and the trajectories.
#pragma once

#include <Eigen/Core>

namespace sslbpinn::core {

template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int N>
using Mat = Eigen::Matrix<double, N, N>;

// Measured joint state handed to the controller each tick.
template <int N>
struct JointState {
  Vec<N> q = Vec<N>::Zero();
  Vec<N> qd = Vec<N>::Zero();
};

// Desired trajectory sample at the tick's time.
template <int N>
struct DesiredSample {
  Vec<N> q = Vec<N>::Zero();
  Vec<N> qd = Vec<N>::Zero();
  Vec<N> qdd = Vec<N>::Zero();
};

// vec(A) is column-major; these map between an n^2 vector and its n x n matrix.
template <int N, typename V>
inline auto unvec(const Eigen::MatrixBase<V>& v) noexcept {
  return Eigen::Map<const Mat<N>>(v.derived().data());
}

}  // namespace sslbpinn::core
