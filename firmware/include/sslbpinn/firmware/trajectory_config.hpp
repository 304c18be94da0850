// SPDX-License-Identifier: Apache-2.0
// The [trajectory] table: which trajectory the arm follows and how a run reaches its start
// (docs/trajectories.md). Parsed by controller_toml.cpp, the same keys for sslbpinn-sim and
// sslbpinn-fw; built and checked against the joints' limits by trajectory.hpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sslbpinn/firmware/setpoint.hpp"

namespace sslbpinn::firmware {

enum class TrajectorySource : std::uint8_t {
  paper,      // the paper's q_d(t) = (1 - exp(-0.1 t)) 3 pi/8 sin(pi t / 2) on every joint
  hold,       // the pose measured at enable
  waypoints,  // joint-space poses with arrival times, joined by quintic segments
  csv,        // t, q_1 .. q_N rows, a C2 cubic spline through them
  multisine,  // per-joint sums of sines around a centre pose
  stream,     // set-points from another program over UDP (sslbpinn-fw only)
};

// What a csv trajectory does after its last row.
enum class AfterEnd : std::uint8_t { hold, loop };

struct Waypoint {
  double t = 0.0;           // [s] arrival time from the trajectory's start; increasing
  std::vector<double> q;    // [rad] one per joint
  std::vector<double> qd;   // [rad/s] one per joint; empty: at rest
};

// Defaults of the approach limits (per joint, where approach_velocity / approach_acceleration
// are not given).
inline constexpr double kDefaultApproachVelocity = 0.5;      // [rad/s]
inline constexpr double kDefaultApproachAcceleration = 1.0;  // [rad/s^2]

struct TrajectoryConfig {
  TrajectorySource source = TrajectorySource::paper;
  bool literal_typo = false;  // paper: the envelope 1 - exp(-0.1) as printed

  std::vector<Waypoint> waypoints;  // waypoints: at least one

  std::string file;                // csv: the file as written in the configuration
  std::filesystem::path base_dir;  // where a relative `file` is found (the configuration's directory)
  AfterEnd after_end = AfterEnd::hold;

  // multisine: q_j(t) = centre_j + sum_k amplitudes[j][k] sin(2 pi frequencies[j][k] t + phases[j][k])
  std::vector<double> centre;                    // [rad] one per joint; empty: zeros
  std::vector<std::vector<double>> amplitudes;   // [rad] one list per joint
  std::vector<std::vector<double>> frequencies;  // [Hz] same shape
  std::vector<std::vector<double>> phases;       // [rad] same shape; empty: zeros

  // The approach from the measured pose to the trajectory's first sample.
  std::vector<double> approach_velocity;      // [rad/s] one per joint; empty: the default on every joint
  std::vector<double> approach_acceleration;  // [rad/s^2] one per joint; empty: the default
  // Unset: on, except in sslbpinn-sim with source = "paper" (the paper's start, no approach).
  std::optional<bool> approach;

  // stream: where set-points arrive, and how long without one before the arm slows to a hold.
  std::string udp = "127.0.0.1:9871";
  double stream_timeout = 0.1;  // [s]
  // The least lag [s] of the playback behind the sender (an approach to the stream lasts at least
  // this): set-points delayed less than it by the network are still in time.
  double stream_delay = 0.02;
};

// The approach limits of the first `joints` joints: one value for all, one per joint, or the defaults.
inline void approach_limits(const TrajectoryConfig& c, int joints, JointValues& velocity, JointValues& acceleration) {
  const auto pick = [](const std::vector<double>& v, std::size_t j, double fallback) {
    return v.empty() ? fallback : v[v.size() == 1 ? 0 : j];
  };
  for (std::size_t j = 0; j < static_cast<std::size_t>(joints); ++j) {
    velocity[j] = pick(c.approach_velocity, j, kDefaultApproachVelocity);
    acceleration[j] = pick(c.approach_acceleration, j, kDefaultApproachAcceleration);
  }
}

}  // namespace sslbpinn::firmware
