// SPDX-License-Identifier: Apache-2.0
// theta += dt * thetadot with |theta|^2 and |thetadot|^2 from the same pass over the vectors.
//
// Eigen evaluates the step and each norm as separate passes; on the controller's weight vectors
// (about 500 doubles per tick) those passes cost more than the sums themselves. The loop below
// runs on Eigen's SIMD packets of the target (AVX-512, AVX, SSE, NEON or scalar), with four
// accumulators per sum to keep the adds' latency out of the way.
#pragma once

#include <Eigen/Core>

namespace sslbpinn::core {

struct EulerNorms {
  double theta2 = 0.0;     // |theta|^2 after the step
  double thetadot2 = 0.0;  // |thetadot|^2
};

// The vectors' size must be a whole number of packets (the controller pads its weight vectors to
// multiples of 8 doubles); other sizes fall back to Eigen's passes.
template <typename Th, typename Rate>
inline EulerNorms euler_step(Eigen::MatrixBase<Th>& theta, const Eigen::MatrixBase<Rate>& thetadot, double dt) noexcept {
  namespace ei = Eigen::internal;
  using Packet = typename ei::packet_traits<double>::type;
  constexpr int PS = ei::packet_traits<double>::size;
  constexpr int kSize = Th::SizeAtCompileTime;
  static_assert(kSize == Rate::SizeAtCompileTime && kSize > 0);
  if constexpr (kSize % PS != 0) {
    theta += dt * thetadot;
    return {theta.squaredNorm(), thetadot.squaredNorm()};
  } else {
    double* w = theta.derived().data();
    const double* r = thetadot.derived().data();
    const Packet h = ei::pset1<Packet>(dt);
    Packet sw[4], sr[4];
    for (int a = 0; a < 4; ++a) sw[a] = sr[a] = ei::pset1<Packet>(0.0);
    const auto lane = [&](int i, int a) {
      const Packet rp = ei::ploadu<Packet>(r + i);
      const Packet wp = ei::pmadd(h, rp, ei::ploadu<Packet>(w + i));
      ei::pstoreu(w + i, wp);
      sw[a] = ei::pmadd(wp, wp, sw[a]);
      sr[a] = ei::pmadd(rp, rp, sr[a]);
    };
    constexpr int kBlocked = kSize / (4 * PS) * (4 * PS);
    for (int i = 0; i < kBlocked; i += 4 * PS)
      for (int a = 0; a < 4; ++a) lane(i + a * PS, a);
    for (int i = kBlocked; i < kSize; i += PS) lane(i, 0);
    return {ei::predux(ei::padd(ei::padd(sw[0], sw[1]), ei::padd(sw[2], sw[3]))),
            ei::predux(ei::padd(ei::padd(sr[0], sr[1]), ei::padd(sr[2], sr[3])))};
  }
}

}  // namespace sslbpinn::core
