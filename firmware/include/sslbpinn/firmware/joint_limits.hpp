// SPDX-License-Identifier: Apache-2.0
// Joint limits against the range of the drives: a limit the drive cannot measure or command can
// never trip (a reading saturates at the end of the MIT range; a command beyond it is clamped).
#pragma once

#include <string>

#include "sslbpinn/firmware/fw_config.hpp"

namespace sslbpinn::firmware {

// An interval of joint-side values, lo <= hi.
struct JointInterval {
  double lo, hi;
};

// The joint positions an MIT drive can report: [p_min, p_max] of the motor through
// joint = sign (motor - zero_offset) / gear_ratio (sign -1 swaps the ends).
[[nodiscard]] JointInterval measurable_position(const JointConfig& joint) noexcept;
// The joint velocities it can report: sign [v_min, v_max] / gear_ratio.
[[nodiscard]] JointInterval measurable_velocity(const JointConfig& joint) noexcept;
// The largest |tau| it can be commanded in both directions: min(-t_min, t_max) gear_ratio (the
// driver sends tau sign / gear_ratio and clamps it to [t_min, t_max]).
[[nodiscard]] double commandable_torque(const JointConfig& joint) noexcept;

// For MIT joints: position_min and position_max strictly inside measurable_position (the ends are
// saturated readings, so a limit there never trips), velocity_max strictly below the speed
// measurable in both directions, torque_max at most commandable_torque. ODrive joints report and
// take floats with no fixed range, so nothing is checked for them. Throws ConfigError naming the
// joint's key, the limit, the drive's range and the mapping.
void check_joint_limits_against_drive(const FwConfig& config, const std::string& source);

}  // namespace sslbpinn::firmware
