// SPDX-License-Identifier: Apache-2.0
// The wording of the trajectory sources' limit refusals.
#include "trajectory_limits.hpp"

#include <cstdio>
#include <cstdlib>

#include "sslbpinn/firmware/config_error.hpp"

namespace sslbpinn::firmware::detail {

std::string position_allowed(const JointLimitsView& l) {
  return "within [position_min, position_max] = [" + format_double(l.position_min) + ", " +
         format_double(l.position_max) + "] rad";
}

std::string velocity_allowed(const JointLimitsView& l) {
  return "|qd| at most velocity_max = " + format_double(l.velocity_max) + " rad/s";
}

std::string format_short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string format_reported(double v, double lo, double hi) {
  const std::string s = format_short(v);
  const double back = std::strtod(s.c_str(), nullptr);
  const bool value_within = v >= lo && v <= hi, shown_within = back >= lo && back <= hi;
  return value_within == shown_within ? s : format_double(v);
}

std::string joint_list(std::span<const JointLimitsView> limits) {
  std::string names;
  for (const JointLimitsView& l : limits) names += (names.empty() ? "" : ", ") + l.name;
  return std::to_string(limits.size()) + " (" + names + ")";
}

}  // namespace sslbpinn::firmware::detail
