// SPDX-License-Identifier: Apache-2.0
// Desired trajectories: a small interface and the paper's reference trajectory.
#pragma once

#include <cmath>
#include <numbers>

#include "sslbpinn/core/types.hpp"

namespace sslbpinn::core {

// A user supplies another trajectory by implementing sample(t) with analytic derivatives.
template <int N>
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  [[nodiscard]] virtual DesiredSample<N> sample(double t) const noexcept = 0;
};

// q_d(t) = (1 - exp(-0.1 t)) [3 pi/8 sin(pi t / 2); ...] on every joint.
// The paper prints exp(-0.1) without t; `literal_typo` reproduces that reading (a constant
// envelope 1 - exp(-0.1)), the default is the evident intent.
template <int N>
class PaperTrajectory final : public Trajectory<N> {
 public:
  struct Options {
    double amplitude = 3.0 * std::numbers::pi / 8.0;  // [rad]
    double omega = std::numbers::pi / 2.0;            // [rad/s]
    double envelope_rate = 0.1;                       // [1/s]
    bool literal_typo = false;
  };
  PaperTrajectory() = default;
  explicit PaperTrajectory(const Options& o) : o_(o) {}

  [[nodiscard]] DesiredSample<N> sample(double t) const noexcept override {
    const double a = o_.amplitude, w = o_.omega, k = o_.envelope_rate;
    double env, denv, ddenv;
    if (o_.literal_typo) {
      env = 1.0 - std::exp(-k);
      denv = 0.0;
      ddenv = 0.0;
    } else {
      const double ex = std::exp(-k * t);
      env = 1.0 - ex;
      denv = k * ex;
      ddenv = -k * k * ex;
    }
    const double s = std::sin(w * t), c = std::cos(w * t);
    const double f = a * s, df = a * w * c, ddf = -a * w * w * s;
    DesiredSample<N> d;
    d.q.setConstant(env * f);
    d.qd.setConstant(denv * f + env * df);
    d.qdd.setConstant(ddenv * f + 2.0 * denv * df + env * ddf);
    return d;
  }

 private:
  Options o_{};
};

}  // namespace sslbpinn::core
