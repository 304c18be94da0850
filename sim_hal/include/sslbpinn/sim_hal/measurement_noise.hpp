// SPDX-License-Identifier: Apache-2.0
// White Gaussian measurement noise at a signal-to-noise ratio, per signal (MATLAB awgn 'measured').
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "sslbpinn/core/types.hpp"

namespace sslbpinn::sim {

// The noise variance of each signal is mean(x^2) / 10^(snr/10), the mean taken over the run so
// far (a streaming estimate of awgn's whole-run power; it settles within the first second).
template <int N>
class MeasurementNoise {
 public:
  using Vec = core::Vec<N>;

  MeasurementNoise(double snr_db, std::uint64_t seed) : ratio_(std::pow(10.0, -snr_db / 10.0)), rng_(seed) {}

  // Returns x plus noise; `channel` selects the running power estimate (0: q, 1: qd, ...).
  Vec apply(const Vec& x, int channel) {
    Power& p = power_[channel];
    p.sum_sq += x.array().square().matrix();
    p.count += 1.0;
    Vec out;
    for (int i = 0; i < N; ++i) {
      const double sd = std::sqrt(ratio_ * p.sum_sq(i) / p.count);
      out(i) = x(i) + sd * normal_(rng_);
    }
    return out;
  }

 private:
  struct Power {
    Vec sum_sq = Vec::Zero();
    double count = 0.0;
  };
  double ratio_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Power power_[4]{};
};

}  // namespace sslbpinn::sim
