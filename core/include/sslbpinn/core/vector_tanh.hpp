// SPDX-License-Identifier: Apache-2.0
// Element-wise tanh on fixed-size Eigen arrays, vectorized through Eigen's packet exp.
#pragma once

#include <Eigen/Core>

namespace sslbpinn::core {

// Eigen 3.4 has no vectorized double tanh; exp is vectorized, so tanh(z) = 1 - 2/(exp(2z)+1)
// runs on full SIMD lanes. It saturates correctly (exp -> inf gives 1, exp -> 0 gives -1) and its
// absolute error stays at a few ulp of 1, which is what the network products need.
template <typename Derived>
[[nodiscard]] inline auto fast_tanh(const Eigen::ArrayBase<Derived>& z) noexcept {
  return 1.0 - 2.0 / ((2.0 * z).exp() + 1.0);
}

enum class TanhKind {
  fast,  // packet exp form above
  exact  // std::tanh per element, the reference
};

template <TanhKind Kind, typename In, typename Out>
inline void apply_tanh(const Eigen::MatrixBase<In>& z, Eigen::MatrixBase<Out> const& h) noexcept {
  auto& out = const_cast<Eigen::MatrixBase<Out>&>(h);
  if constexpr (Kind == TanhKind::fast) {
    out = fast_tanh(z.array()).matrix();
  } else {
    out = z.array().tanh().matrix();
  }
}

}  // namespace sslbpinn::core
