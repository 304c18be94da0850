// SPDX-License-Identifier: Apache-2.0
// Trajectories the loop tracks: one interface, the sources of the [trajectory] table
// (trajectory_config.hpp), and the checks against the joints' limits made at load, before any
// motion (docs/trajectories.md).
//
// Sources are built once at start (they may allocate then: a file's spline); sample() is called on
// the loop's thread every tick and allocates nothing, throws nothing.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "sslbpinn/firmware/setpoint.hpp"
#include "sslbpinn/firmware/trajectory_config.hpp"

namespace sslbpinn::firmware {

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  Trajectory(const Trajectory&) = delete;
  Trajectory& operator=(const Trajectory&) = delete;

  [[nodiscard]] int joints() const noexcept { return joints_; }
  // Called at every enable with the measured pose, before the first sample (hold keeps that pose;
  // the stream starts from it). Allocation-free.
  virtual void restart(const JointValues& measured) noexcept { (void)measured; }
  // The set-point t >= 0 seconds after the trajectory's start; continuous in q, qd and qdd.
  // After duration() it stays at the last sample, at rest. Allocation-free, noexcept.
  virtual void sample(double t, Setpoint& out) noexcept = 0;
  // When it ends [s]; kNever for hold, periodic and looped trajectories and the stream.
  [[nodiscard]] virtual double duration() const noexcept = 0;
  // True while the set-point is in an approach of the source's own (the stream's way to its first
  // set-point after a start or a pause), so the records flag it like the loop's approach.
  [[nodiscard]] virtual bool approaching() const noexcept { return false; }
  // "paper", "hold", "waypoints", "csv", "multisine", "stream".
  [[nodiscard]] virtual std::string_view kind() const noexcept = 0;

 protected:
  explicit Trajectory(int joints) noexcept : joints_(joints) {}

 private:
  int joints_;
};

// The limits a trajectory must keep on every point, per joint (from [[joints]]).
struct JointLimitsView {
  std::string name;
  double position_min = -3.2, position_max = 3.2;  // [rad]
  double velocity_max = 20.0;                       // [rad/s], |qd|
};

// The trajectory for the configuration's source, built and checked against `limits` (one per
// joint; their count is N) over the whole trajectory: every row of a file and the spline between
// rows, every waypoint and segment, every point of a periodic trajectory. Throws ConfigError naming
// `source` (the configuration file), the key, the row or waypoint, the joint and the value.
// source = "stream" is built by make_stream_trajectory (setpoint_stream.hpp), not here: it throws
// std::invalid_argument (a caller's mistake, not the file's), as for a joint count outside 1..8.
[[nodiscard]] std::unique_ptr<Trajectory> make_trajectory(const TrajectoryConfig& config,
                                                          std::span<const JointLimitsView> limits,
                                                          const std::string& source);

// What --check-config prints of a trajectory, sampled over [0, min(duration, horizon)] every
// `step` and at the end; std::invalid_argument unless that end is finite and step > 0.
struct TrajectorySummary {
  std::string kind;
  double duration = kNever;
  JointValues q_min{}, q_max{}, peak_velocity{}, peak_acceleration{};
};
[[nodiscard]] TrajectorySummary summarize(Trajectory& trajectory, double horizon, double step = 1e-3);

}  // namespace sslbpinn::firmware
