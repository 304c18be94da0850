// SPDX-License-Identifier: Apache-2.0
// The wording shared by the trajectory sources' refusals: the limits a point must keep, and
// computed values reported short but never so short that they read as within the limit.
#pragma once

#include <span>
#include <string>

#include "sslbpinn/firmware/trajectory.hpp"

namespace sslbpinn::firmware::detail {

[[nodiscard]] inline bool position_within(const JointLimitsView& l, double q) noexcept {
  return q >= l.position_min && q <= l.position_max;  // false for nan
}
[[nodiscard]] inline bool velocity_within(const JointLimitsView& l, double qd) noexcept {
  return qd >= -l.velocity_max && qd <= l.velocity_max;
}

// "within [position_min, position_max] = [-3.2, 3.2] rad"
[[nodiscard]] std::string position_allowed(const JointLimitsView& l);
// "|qd| at most velocity_max = 20 rad/s"
[[nodiscard]] std::string velocity_allowed(const JointLimitsView& l);
// A computed value with 6 significant digits, or all of them where 6 would read as within [lo, hi]
// while the value is not.
[[nodiscard]] std::string format_reported(double v, double lo, double hi);
// A time or other value that is not compared to a limit, 6 significant digits.
[[nodiscard]] std::string format_short(double v);
// "2 (shoulder, elbow)"
[[nodiscard]] std::string joint_list(std::span<const JointLimitsView> limits);

}  // namespace sslbpinn::firmware::detail
