// SPDX-License-Identifier: Apache-2.0
// Quintic segments and the shortest one within velocity and acceleration limits.
#include "sslbpinn/firmware/setpoint.hpp"

#include <algorithm>
#include <cmath>

namespace sslbpinn::firmware {

QuinticSegment::QuinticSegment(int joints, const Setpoint& from, const Setpoint& to, double duration) noexcept
    : joints_(joints), duration_(std::max(0.0, duration)), from_(from), to_(to) {
  const double T = duration_;
  for (int j = 0; j < joints_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    std::array<double, 6>& c = c_[u];
    const double h = to.q[u] - from.q[u], v0 = from.qd[u], v1 = to.qd[u], a0 = from.qdd[u], a1 = to.qdd[u];
    c = {from.q[u], v0, 0.5 * a0, 0.0, 0.0, 0.0};
    if (T <= 0.0) continue;
    const double T2 = T * T, T3 = T2 * T;
    c[3] = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3);
    c[4] = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T3 * T);
    c[5] = (12.0 * h - 6.0 * (v1 + v0) * T + (a1 - a0) * T2) / (2.0 * T3 * T2);
  }
}

void QuinticSegment::sample(double s, Setpoint& out) const noexcept {
  const bool before = !(s > 0.0);  // NaN too
  if (before || s >= duration_) {
    const Setpoint& e = before ? from_ : to_;
    for (int j = 0; j < joints_; ++j) {
      const auto u = static_cast<std::size_t>(j);
      out.q[u] = e.q[u];
      out.qd[u] = e.qd[u];
      out.qdd[u] = e.qdd[u];
    }
    return;
  }
  for (int j = 0; j < joints_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const std::array<double, 6>& c = c_[u];
    out.q[u] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    out.qd[u] = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
    out.qdd[u] = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
  }
}

namespace {

// Every joint's |qd| and |qdd| within its bound, sampled at 200 points (the quintic's extrema are
// smooth: 200 points find them to well under the 1 % the search works to).
bool within(int joints, const QuinticSegment& seg, const JointValues& vmax, const JointValues& amax) noexcept {
  constexpr int kSamples = 200;
  Setpoint p;
  for (int i = 0; i <= kSamples; ++i) {
    seg.sample(seg.duration() * i / kSamples, p);
    for (int j = 0; j < joints; ++j) {
      const auto u = static_cast<std::size_t>(j);
      if (std::abs(p.qd[u]) > vmax[u] || std::abs(p.qdd[u]) > amax[u]) return false;
    }
  }
  return true;
}

}  // namespace

double quintic_duration(int joints, const Setpoint& from, const Setpoint& to, const JointValues& velocity_max,
                        const JointValues& acceleration_max) noexcept {
  JointValues vmax{}, amax{};
  double t0 = 0.0;  // the rest-to-rest bounds: peak |qd| = 15 h / (8 T), peak |qdd| = 10 h / (sqrt(3) T^2)
  bool equal = true;
  for (int j = 0; j < joints; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const double h = std::abs(to.q[u] - from.q[u]);
    equal = equal && h == 0.0 && from.qd[u] == to.qd[u] && from.qdd[u] == to.qdd[u] && from.qd[u] == 0.0 &&
            from.qdd[u] == 0.0;
    // 1e-9 above the end states' own values: their samples must pass the check.
    vmax[u] = std::max({velocity_max[u], std::abs(from.qd[u]) * (1 + 1e-9), std::abs(to.qd[u]) * (1 + 1e-9)});
    amax[u] = std::max({acceleration_max[u], std::abs(from.qdd[u]) * (1 + 1e-9), std::abs(to.qdd[u]) * (1 + 1e-9)});
    if (vmax[u] > 0.0) t0 = std::max(t0, 15.0 * h / (8.0 * vmax[u]));
    if (amax[u] > 0.0) t0 = std::max(t0, std::sqrt(10.0 * h / (std::sqrt(3.0) * amax[u])));
  }
  if (equal) return 0.0;
  // Grow until within the limits, then bisect down to 1 %; at most ~90 checks.
  double hi = std::max(t0, 1e-3);
  double lo = 0.0;
  int grow = 0;
  while (!within(joints, QuinticSegment(joints, from, to, hi), vmax, amax)) {
    lo = hi;
    hi *= 1.5;
    if (++grow > 60) return hi;  // ~ 1e7 times the bound: the limits cannot be met; take the longest tried
  }
  while (hi - lo > 0.01 * hi) {
    const double mid = 0.5 * (lo + hi);
    if (within(joints, QuinticSegment(joints, from, to, mid), vmax, amax)) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return hi;
}

}  // namespace sslbpinn::firmware
