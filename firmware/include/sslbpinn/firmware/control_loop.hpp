// SPDX-License-Identifier: Apache-2.0
// The one closed loop: read every joint's feedback -> controller step -> safety -> write every
// command -> record the tick, for N = 1..8 joints over hal::JointActuators.
//
// ControlLoop is the interface the programs see; make_control_loop picks, once at start, the
// compile-time instantiation for the configuration's number of joints. sslbpinn-fw runs it on the
// real clock (CAN drives or the in-process arm); sslbpinn-sim on a virtual clock. They differ in
// the actuators, the clock and where the tick records go (TickSink).
//
// Deadlines are absolute. A tick that ends after the next deadline is an overrun: it is counted,
// and the next deadline is the next period boundary after now (no burst of catch-up ticks). One
// tick allocates nothing, throws nothing and blocks only in the actuators' read, up to its deadline.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/firmware/loop_stats.hpp"
#include "sslbpinn/firmware/run_metrics.hpp"
#include "sslbpinn/firmware/safety_supervisor.hpp"
#include "sslbpinn/firmware/setpoint.hpp"
#include "sslbpinn/firmware/telemetry_ring.hpp"
#include "sslbpinn/firmware/weights_file.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"

namespace sslbpinn::firmware {

// One tick, as the telemetry, the CSV and the run metrics see it. Per-joint values fill the first
// `joints` entries.
struct TickRecord {
  std::int64_t tick = 0;
  double t = 0.0, dt = 0.0;
  int joints = 0;
  // q, qd: the feedback the controller used; e = q - q_d of it.
  JointValues q{}, qd{}, q_d{}, qd_d{}, qdd_d{}, e{}, r{}, tau{};
  std::array<double, 4> theta{};  // |theta_M|, |theta_C|, |theta_F|, |theta_G| used at the tick
  double etilde = 0.0, skew = 0.0;
  // With the simulated arm only: the run metrics' norms at the plant's true state (run_metrics.hpp;
  // e there is the true tracking error, tau the controller's output).
  bool has_truth = false;
  RmsValues truth{};
  SupervisorState state = SupervisorState::init;
  std::uint32_t stale_mask = 0;  // joints without fresh feedback
  bool stepped = false;          // the controller ran on this tick
  bool approach = false;         // the set-point is in an approach (the loop's, or the stream's own)
};

// |v| over the first `joints` entries (the norms of the CSV, the status line and rms_e).
[[nodiscard]] inline double joint_norm(const JointValues& v, int joints) noexcept {
  double s = 0.0;
  for (int j = 0; j < joints; ++j) s += v[static_cast<std::size_t>(j)] * v[static_cast<std::size_t>(j)];
  return std::sqrt(s);
}

using TickRing = TelemetryRing<TickRecord, 8192>;
using EventRing = TelemetryRing<Transition, 64>;

// Where the loop hands each tick's record, on the loop's thread: never blocks or allocates.
class TickSink {
 public:
  virtual ~TickSink() = default;
  virtual void record(const TickRecord& r) noexcept = 0;

 protected:
  TickSink() = default;
  TickSink(const TickSink&) = default;
  TickSink& operator=(const TickSink&) = default;
};

// Requests from signal handlers and other threads (lock-free flags).
struct LoopRequests {
  std::atomic<bool> stop{false};      // a terminating signal (SIGINT, SIGTERM, SIGHUP, ...)
  std::atomic<int> signal{0};         // which one, for the log
  std::atomic<bool> reenable{false};  // SIGUSR1 in on_safe_stop = "hold"; counts only in safe-stop
};

// The controller's counts over the run (core::Controller counters).
struct ControllerCounts {
  long projection_hits = 0;       // ticks x networks on which the projection was active
  long projection_clips = 0;      // ... on which the Euler step was pulled back to theta_bar
  long loop_not_contracting = 0;  // ticks on which the algebraic-loop iteration may diverge
};

class ControlLoop {
 public:
  virtual ~ControlLoop() = default;
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  [[nodiscard]] virtual int joints() const noexcept = 0;
  // Weights in the weights-file layout (M, C, F and, with gravity_net, G).
  virtual void set_weights(const WeightSet& w) = 0;
  [[nodiscard]] virtual WeightSet weights() const = 0;
  [[nodiscard]] virtual WeightCounts weight_counts() const noexcept = 0;
  // |theta_M|, |theta_C|, |theta_F|, |theta_G| (0 without gravity_net) of the current weights.
  [[nodiscard]] virtual std::array<double, 4> theta_norms() const noexcept = 0;
  [[nodiscard]] virtual ControllerCounts controller_counts() const noexcept = 0;

  // Enables the drives (init -> enabling -> running or safe-stop). True when running.
  virtual bool enable() = 0;
  // Runs until the duration ends, a signal arrives or (on_safe_stop = "exit") a safe stop.
  virtual void run(LoopRequests& requests) = 0;

  // One tick for a loop woken at wake_ns for the deadline deadline_ns; `periods` is how many
  // periods passed since the previous tick's deadline (1 unless it overran). The controller
  // integrates at most safety.max_dt_periods periods; a tick that missed more than
  // safety.stall_periods periods (counting its own late wake-up) is a stall: it steps nothing and
  // stops. `stop_signal` is the terminating signal's number (0: none). Public for tests.
  virtual void tick(std::int64_t deadline_ns, std::int64_t wake_ns, std::int64_t periods, int stop_signal) noexcept = 0;
  // The stop actions after a tick moved to safe-stop: disable the drives, flush on bus reasons.
  virtual void finish_safe_stop() = 0;

  [[nodiscard]] virtual const SupervisorStatus& supervisor() const noexcept = 0;
  [[nodiscard]] LoopStats& stats() noexcept { return stats_; }
  [[nodiscard]] TickRing& ticks() noexcept { return ring_; }
  [[nodiscard]] EventRing& events() noexcept { return events_; }
  [[nodiscard]] virtual std::int64_t period_ns() const noexcept = 0;
  [[nodiscard]] virtual std::int64_t tick_count() const noexcept = 0;
  // Messages of the stop actions (flush result), for the log.
  [[nodiscard]] const std::string& stop_log() const noexcept { return stop_log_; }
  [[nodiscard]] virtual bool stop_pending() const noexcept = 0;

 protected:
  ControlLoop() = default;
  LoopStats stats_;
  TickRing ring_;
  EventRing events_;
  std::string stop_log_;
};

class Trajectory;

struct LoopOptions {
  // Where the records go; nullptr: the loop's ticks() ring (the firmware's telemetry).
  TickSink* sink = nullptr;
  // What the loop tracks (must outlive it); nullptr: make_trajectory of the configuration's
  // [trajectory] (a stream is built by the program that runs its receiver).
  Trajectory* trajectory = nullptr;
  // Calibration by hand (sslbpinn-fw --limp): the actuators must have been set limp
  // (JointActuators::set_limp); the controller never runs, every torque is zero, and the
  // supervisor keeps its feedback, bus and timing checks but not the position, velocity and
  // tracking limits (uncalibrated readings may lie outside them).
  bool limp = false;
};

// The loop for config.joints.size() joints. `actuators` and `clock` must outlive it. On the
// simulated arm (make_sim_actuators) the records carry the metrics at the plant's true state.
[[nodiscard]] std::unique_ptr<ControlLoop> make_control_loop(const FwConfig& config, hal::JointActuators& actuators,
                                                             hal::Clock& clock, const LoopOptions& options = {});

// The in-process simulated arm for the configuration's joints (plant, simulation.q0/qd0,
// noise with the seed noise_seed(noise_seed_of)), on `clock`.
[[nodiscard]] std::unique_ptr<hal::JointActuators> make_sim_actuators(const FwConfig& config, const hal::Clock& clock,
                                                                      std::uint64_t noise_seed_of);

// The measurement-noise engine's seed for a run seed: a splitmix64 hash, a stream independent of
// the weight draw.
[[nodiscard]] std::uint64_t noise_seed(std::uint64_t seed) noexcept;

}  // namespace sslbpinn::firmware
