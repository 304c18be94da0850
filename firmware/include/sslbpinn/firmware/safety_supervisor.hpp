// SPDX-License-Identifier: Apache-2.0
// The safety supervisor: a pure state machine init -> enabling -> running -> safe-stop -> fault.
//
// check() runs once per tick on the measured state, the command and the bus; the first violation
// moves running to safe-stop (zero torque, then the loop disables the motors) and records the
// reason with the numbers behind it. Leaving safe-stop needs an explicit request_reenable().
// Allocation-free and noexcept, so it runs inside the real-time tick.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"

namespace sslbpinn::firmware {

enum class SupervisorState : std::uint8_t { init, enabling, running, safe_stop, fault };

enum class StopReason : std::uint8_t {
  none,
  stale_feedback,  // a joint without fresh feedback for more than stale_ticks ticks
  not_finite,      // NaN or infinity in q, qd or tau
  torque_limit,
  velocity_limit,
  position_limit,
  bus_off,
  error_passive,
  overrun_budget,  // more late ticks than the budget within one window
  signal,          // SIGINT or SIGTERM
  shutdown,        // end of --duration
  enable_failed,   // the drives did not confirm torque control
  disable_failed,  // the drives did not confirm the stop (-> fault)
  actuator_fault,  // the driver reported a stuck TX queue
  drive_fault,     // a drive reported an error code or left closed-loop control
  stall,           // the loop woke more than stall_periods periods late
  feedback_saturated,  // a position or velocity reading at the end of its field's range
  frozen_feedback,     // readings identical for more than frozen_ticks ticks under torque
  position_jump,       // q moved more between two readings than velocity_max allows
  tracking_error,      // |q - q_d| beyond a joint's tracking_error_max
};

[[nodiscard]] std::string_view to_string(SupervisorState s) noexcept;
// The text used in logs and in the stats JSON ("stale feedback", "torque limit", ...).
[[nodiscard]] std::string_view to_string(StopReason r) noexcept;

// Most late ticks one overrun window can count (sizes the sliding window's ring).
inline constexpr int kMaxOverrunBudget = 10000;

// A joint's name as messages give it (the configuration's [[joints]] name; empty: "joint <index>").
using JointLabel = std::array<char, 32>;

template <std::size_t N>
struct SafetyLimitsT {
  int stale_ticks = 3;
  int overrun_budget = 50;  // 0..kMaxOverrunBudget
  std::int64_t overrun_window_ticks = 1000;
  std::int64_t stall_periods = 20;  // more whole periods missed before a tick: stall
  int frozen_ticks = 100;           // 0 = no frozen-feedback check
  double frozen_torque = 0.05;      // ... counted only while |tau| >= this fraction of torque_max
  double jump_margin = 0.01;        // [rad] allowed beyond velocity_max * elapsed between readings
  std::array<double, N> torque_max{}, velocity_max{}, position_min{}, position_max{};
  std::array<double, N> tracking_error_max{};  // [rad]; 0 = no check
  std::array<JointLabel, N> names{};
};

// One tick's inputs.
template <std::size_t N>
struct SafetyInputT {
  std::array<double, N> q{}, qd{}, tau{};
  std::array<double, N> q_d{};        // the set-point (tracking error)
  std::uint32_t stale_mask = 0;       // bit j: joint j had no fresh feedback this tick
  std::uint32_t saturated_mask = 0;   // bit j: joint j's reading is at the end of its range
  hal::BusState bus = hal::BusState::error_active;
  bool late = false;                  // this tick started after its deadline had passed by a period
  std::int64_t missed_periods = 0;    // whole periods missed before this tick (0 on time)
  double elapsed = 0.0;               // [s] since the previous tick, unclamped
  hal::ActuatorStatus fault{};        // not ok: a drive fault or a stuck queue, from the driver
  bool stop_signal = false;           // a terminating signal seen
  int signal_number = 0;              // which one (0: unknown)
  bool shutdown = false;              // the run's duration is over
};

// A state change with its reason; `detail` holds the numbers (fixed-size text, no allocation).
struct Transition {
  std::int64_t tick = 0;
  SupervisorState from = SupervisorState::init, to = SupervisorState::init;
  StopReason reason = StopReason::none;
  int joint = -1;
  std::array<char, 160> detail{};
  [[nodiscard]] std::string_view text() const noexcept;
};

// N joints (1 to hal::kMaxJoints); the definitions are compiled once for each N (safety_supervisor.cpp).
// What any supervisor says of itself, whatever its number of joints.
class SupervisorStatus {
 public:
  [[nodiscard]] SupervisorState state() const noexcept { return state_; }
  // Why the last safe-stop happened (kept when a failed disable then makes it a fault).
  [[nodiscard]] StopReason reason() const noexcept { return reason_; }
  [[nodiscard]] const Transition& last_transition() const noexcept { return last_; }
  [[nodiscard]] std::uint64_t transitions() const noexcept { return transitions_; }
  // True only in running: the loop sends the controller's torque; otherwise zero.
  [[nodiscard]] bool torque_allowed() const noexcept { return state_ == SupervisorState::running; }

 protected:
  SupervisorState state_ = SupervisorState::init;
  StopReason reason_ = StopReason::none;
  Transition last_{};
  std::uint64_t transitions_ = 0;
};

template <std::size_t N>
class SafetySupervisor : public SupervisorStatus {
  static_assert(N >= 1 && N <= hal::kMaxJoints);

 public:
  static constexpr std::size_t kJoints = N;
  using Limits = SafetyLimitsT<N>;
  using Input = SafetyInputT<N>;

  // An overrun budget beyond kMaxOverrunBudget is taken as kMaxOverrunBudget (the ring's size).
  explicit SafetySupervisor(const Limits& limits) noexcept;

  [[nodiscard]] const Limits& limits() const noexcept { return limits_; }

  // init -> enabling (the loop then enables the drives). False in any other state.
  bool begin_enable(std::int64_t tick) noexcept;
  // enabling -> running on success; enabling -> safe-stop (enable_failed) otherwise.
  bool enable_result(bool ok, std::int64_t tick, const char* detail) noexcept;
  // One tick in running: returns true when this tick moved to safe-stop. Also counts the stale
  // ticks and the overrun window. In other states only signals are looked at.
  bool check(const Input& in, std::int64_t tick) noexcept;
  // Stops from outside the tick (a signal while enabling, say); running/enabling -> safe-stop.
  bool stop(StopReason why, std::int64_t tick, const char* detail) noexcept;
  // After safe-stop the loop disables the drives: a failure is a fault (no way back), except after
  // a stop for stale feedback, where unreachable drives are the premise (stays in safe-stop).
  void disable_result(bool ok, std::int64_t tick, const char* detail) noexcept;
  // safe-stop -> enabling: the explicit re-enable. Refused in fault and after signal/shutdown.
  bool request_reenable(std::int64_t tick) noexcept;
  // A logged event without a state change (e.g. a re-enable request dropped while running).
  void notice(std::int64_t tick, const char* text) noexcept;

  [[nodiscard]] int stale_run(std::size_t joint) const noexcept { return stale_run_[joint]; }
  // Late ticks within the sliding window ending at the last checked tick.
  [[nodiscard]] int overruns_in_window() const noexcept { return late_count_; }

 private:
  bool check_plausible(const Input& in, std::int64_t tick) noexcept;
  bool go(SupervisorState to, StopReason why, int joint, std::int64_t tick, const char* fmt, ...) noexcept
      __attribute__((format(printf, 6, 7)));

  Limits limits_;
  std::array<int, N> stale_run_{};
  // The ticks of the most recent late ticks, oldest first from late_head_ (a sliding window).
  std::array<std::int64_t, kMaxOverrunBudget + 1> late_ticks_{};
  int late_head_ = 0, late_count_ = 0;
  // Plausibility: the previous fresh reading per joint and how long it has not changed.
  std::array<double, N> prev_q_{}, prev_qd_{}, since_prev_{};
  std::array<bool, N> have_prev_{};
  std::array<int, N> frozen_run_{};
  std::array<double, N> prev_tau_{};
};

extern template class SafetySupervisor<1>;
extern template class SafetySupervisor<2>;
extern template class SafetySupervisor<3>;
extern template class SafetySupervisor<4>;
extern template class SafetySupervisor<5>;
extern template class SafetySupervisor<6>;
extern template class SafetySupervisor<7>;
extern template class SafetySupervisor<8>;

}  // namespace sslbpinn::firmware
