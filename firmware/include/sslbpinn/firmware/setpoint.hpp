// SPDX-License-Identifier: Apache-2.0
// A set-point of every joint, and the quintic segment between two of them: the approach, the
// waypoints' segments and the stream's stops are quintics (docs/trajectories.md).
#pragma once

#include <array>
#include <limits>

#include "sslbpinn/firmware/joint_count.hpp"

namespace sslbpinn::firmware {

using JointValues = std::array<double, kMaxConfigJoints>;

// Desired position [rad], velocity [rad/s] and acceleration [rad/s^2] of every joint; the first
// `joints` entries are used.
struct Setpoint {
  JointValues q{}, qd{}, qdd{};
};

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// A quintic per joint from (q, qd, qdd) of `from` at s = 0 to those of `to` at s = duration.
class QuinticSegment {
 public:
  QuinticSegment() = default;
  QuinticSegment(int joints, const Setpoint& from, const Setpoint& to, double duration) noexcept;
  // s is clamped to [0, duration]: before and after, the end states (with their qd and qdd).
  void sample(double s, Setpoint& out) const noexcept;
  [[nodiscard]] double duration() const noexcept { return duration_; }

 private:
  int joints_ = 0;
  double duration_ = 0.0;
  Setpoint from_{}, to_{};
  std::array<std::array<double, 6>, kMaxConfigJoints> c_{};  // c0 + c1 s + ... + c5 s^5
};

// The shortest duration [s] (within 1 %) of the quintic from `from` to `to` whose |qd| and |qdd|
// stay within velocity_max[j] and acceleration_max[j] on every joint (or within the end states' own
// |qd| and |qdd| where those are larger: a trajectory that starts moving faster than the approach
// limit is still reached); 0 when the states are equal. Allocation-free and bounded in time: the
// loop plans its approach with it at an enable.
[[nodiscard]] double quintic_duration(int joints, const Setpoint& from, const Setpoint& to,
                                      const JointValues& velocity_max, const JointValues& acceleration_max) noexcept;

}  // namespace sslbpinn::firmware
