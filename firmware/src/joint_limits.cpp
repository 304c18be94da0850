// SPDX-License-Identifier: Apache-2.0
// Joint limits against what the MIT drives can measure and command (see joint_limits.hpp).
#include "sslbpinn/firmware/joint_limits.hpp"

#include <algorithm>
#include <cstdio>

namespace sslbpinn::firmware {
namespace {

// Six significant digits: derived bounds such as 12.5 / 9 read as 1.38889.
std::string g6(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

JointInterval through_mapping(const JointConfig& j, double motor_lo, double motor_hi, double offset) noexcept {
  const double a = j.sign * (motor_lo - offset) / j.gear_ratio;
  const double b = j.sign * (motor_hi - offset) / j.gear_ratio;
  return {std::min(a, b), std::max(a, b)};
}

}  // namespace

JointInterval measurable_position(const JointConfig& j) noexcept {
  return through_mapping(j, j.limits.p_min, j.limits.p_max, j.zero_offset);
}

JointInterval measurable_velocity(const JointConfig& j) noexcept {
  return through_mapping(j, j.limits.v_min, j.limits.v_max, 0.0);
}

double commandable_torque(const JointConfig& j) noexcept {
  return std::min(-j.limits.t_min, j.limits.t_max) * j.gear_ratio;
}

void check_joint_limits_against_drive(const FwConfig& c, const std::string& source) {
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    const JointConfig& j = c.joints[i];
    if (j.protocol != hal::MotorProtocol::mit) continue;
    const std::string key = "joints[" + std::to_string(i) + "].";
    const std::string drive = "the drive of joint \"" + j.name + "\"" +
                              (j.limits_name == "custom" ? std::string() : " (" + j.limits_name + ")");
    const std::string mapping = " through gear_ratio " + g6(j.gear_ratio) + ", sign " + g6(j.sign);

    const JointInterval p = measurable_position(j);
    const std::string position_range =
        "strictly inside what " + drive + " can measure: (" + g6(p.lo) + ", " + g6(p.hi) + ") rad (motor range [" +
        g6(j.limits.p_min) + ", " + g6(j.limits.p_max) + "] rad" + mapping + ", zero_offset " + g6(j.zero_offset) +
        " rad; a reading at either end is saturated, so a limit there never trips)";
    if (!(j.position_min > p.lo && j.position_min < p.hi))
      throw ConfigError(source, key + "position_min", format_double(j.position_min), position_range);
    if (!(j.position_max > p.lo && j.position_max < p.hi))
      throw ConfigError(source, key + "position_max", format_double(j.position_max), position_range);

    const JointInterval v = measurable_velocity(j);
    const double speed = std::min(-v.lo, v.hi);  // measurable in both directions
    if (!(j.velocity_max < speed))
      throw ConfigError(source, key + "velocity_max", format_double(j.velocity_max),
                        "below the speed " + drive + " can measure in both directions: " + g6(speed) +
                            " rad/s (motor range [" + g6(j.limits.v_min) + ", " + g6(j.limits.v_max) + "] rad/s" +
                            mapping + "; a reading at either end is saturated, so a limit there never trips)");

    const double torque = commandable_torque(j);
    if (!(j.torque_max <= torque))
      throw ConfigError(source, key + "torque_max", format_double(j.torque_max),
                        "at most the torque " + drive + " can be commanded in both directions: " + g6(torque) +
                            " N m (motor range [" + g6(j.limits.t_min) + ", " + g6(j.limits.t_max) +
                            "] N m times gear_ratio " + g6(j.gear_ratio) + "; beyond it commands are clamped)");
  }
}

}  // namespace sslbpinn::firmware
