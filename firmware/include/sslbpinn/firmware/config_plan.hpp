// SPDX-License-Identifier: Apache-2.0
// What a start with a configuration would drive, and how: the text `sslbpinn-fw --check-config` prints.
#pragma once

#include <string>

#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace sslbpinn::firmware {

// The number of weights of each network the controller of `c` has (G: 0 without options.gravity_net).
[[nodiscard]] WeightCounts weight_counts(const FwConfig& c);

// The loop (rate, period, scheduling), the controller (method, net sizes, initial weights), one
// line per joint (protocol, bus, motor id, sign, gear ratio, zero offset, limits, drive ranges),
// each bus's worst-case load, the safety limits and the outputs. `source` names the file.
[[nodiscard]] std::string format_plan(const FwConfig& c, const std::string& source);

// How long a trajectory that does not end is sampled for the plan [s].
inline constexpr double kPlanHorizon = 60.0;

// The trajectory: its source and duration, each joint's range, peak |qd| and |qdd| over it (over
// the first kPlanHorizon s of one that does not end), the approach limits and, with `from` (one
// position per joint), the approach from that pose to the trajectory's start. Throws ConfigError
// for a trajectory make_trajectory refuses.
[[nodiscard]] std::string format_trajectory_plan(const FwConfig& c, const std::vector<double>& from);

}  // namespace sslbpinn::firmware
