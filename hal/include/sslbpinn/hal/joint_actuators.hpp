// SPDX-License-Identifier: Apache-2.0
// JointActuators interface: torque commands out, timestamped joint feedback in, enable/disable.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sslbpinn/hal/can_bus.hpp"

namespace sslbpinn::hal {

// Upper bound on joints per driver, so every per-joint table is a fixed array.
inline constexpr std::size_t kMaxJoints = 8;

// Joint-side feedback. Values are kept when a reply is missing; `fresh` says whether they were
// refreshed by the last read_until, and rx_time_ns (CLOCK_MONOTONIC) says how old they are.
struct JointFeedback {
  double position{0.0};  // rad
  double velocity{0.0};  // rad/s
  double torque{0.0};    // N m
  std::int64_t rx_time_ns{0};  // 0 = never received
  bool fresh{false};
  std::uint32_t drive_error{0};  // drive-reported error code (MIT DLC-8 error byte, ODrive axis_error)
  // The position or velocity of this reading was at the end of its field (MIT: a raw code of 0 or
  // all ones): a bound, not a measurement. ODrive floats cannot saturate.
  bool saturated{false};
};

enum class ActuatorError : std::uint8_t {
  none,
  bad_command,     // wrong number of torques, or a NaN/inf torque (replaced by zero)
  tx_queue_full,   // a frame was dropped this call (counted)
  tx_queue_stuck,  // the queue was full for the configured number of calls in a row
  bus_error,       // the bus refused frames for another reason
  bus_off,
  no_reply,        // a joint did not answer before the deadline
  drive_fault,     // the drive reported an error or an unexpected state (while enabled: latched until disable)
};

[[nodiscard]] std::string_view to_string(ActuatorError e) noexcept;

// The outcome of one call, with a human-readable reason naming the joint and the numbers.
// Fixed-size text so building a status never allocates.
struct ActuatorStatus {
  ActuatorError error{ActuatorError::none};
  std::int8_t joint{-1};  // joint concerned, -1 when not joint-specific
  std::array<char, 192> message{};

  [[nodiscard]] bool ok() const noexcept { return error == ActuatorError::none; }
  [[nodiscard]] std::string_view what() const noexcept;

  [[nodiscard]] static ActuatorStatus success() noexcept { return {}; }
  [[nodiscard]] static ActuatorStatus failure(ActuatorError error, int joint, const char* fmt, ...) noexcept
      __attribute__((format(printf, 3, 4)));
};

// Anomalies seen by an actuator driver since construction.
struct ActuatorCounters {
  std::uint64_t writes{0};
  std::uint64_t reads{0};
  std::uint64_t commands_sent{0};
  std::uint64_t tx_queue_full{0};
  std::uint64_t tx_errors{0};
  std::uint64_t replies{0};             // valid feedback frames accepted
  std::uint64_t missing_replies{0};     // joint-reads that ended stale
  std::uint64_t duplicate_replies{0};   // a second (or late) reply for a joint in one read
  // MIT: replies received before the command they would answer was sent, i.e. answers to an
  // earlier command (a drive a period behind); their values are kept, but not as fresh.
  std::uint64_t late_replies{0};
  std::uint64_t wrong_id{0};            // frames with an identifier this driver does not use
  std::uint64_t unknown_motor{0};       // MIT reply naming a motor id that is not configured
  std::uint64_t malformed{0};           // wrong DLC or frame format
  std::uint64_t out_of_range{0};        // feedback with NaN/inf values (discarded)
  std::uint64_t command_clamped{0};     // torques beyond a limit, clamped
  std::uint64_t command_not_finite{0};  // NaN/inf torques, replaced by zero
  std::uint64_t drive_faults{0};        // drive error codes or unexpected drive states seen
};

// (name, value) pairs for exit summaries and JSON; not for the tick.
using CounterList = std::vector<std::pair<std::string, std::uint64_t>>;

// Joint-space actuators: the drives of an arm on one or several buses, or a simulated arm. This is
// the interface the control loop sees. The per-tick calls are noexcept and allocation-free:
// read_until -> (controller) -> command_torque -> write.
//
// read_until's status: ok; no_reply when some joint got no fresh feedback (feedback(j).fresh says
// which; not a fault by itself); anything else is a fault that must stop the arm (a drive fault,
// bus-off, a stuck TX queue), reported on every read until the next successful enable().
class JointActuators {
 public:
  virtual ~JointActuators() = default;

  // What drives the joints, for logs ("sim", "can").
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  [[nodiscard]] virtual std::size_t joint_count() const noexcept = 0;

  // Brings every drive into torque control, waiting for confirmation until deadline_ns
  // (CLOCK_MONOTONIC). Not for the per-tick path: it blocks up to the deadline.
  virtual ActuatorStatus enable(std::int64_t deadline_ns) noexcept = 0;
  // Sends every drive to its safe idle state, waiting for confirmation until deadline_ns.
  // The driver counts as disabled afterwards whatever the outcome.
  virtual ActuatorStatus disable(std::int64_t deadline_ns) noexcept = 0;
  [[nodiscard]] virtual bool enabled() const noexcept = 0;

  // Stores joint torques [N m] for the next write(). tau.size() must equal joint_count().
  virtual ActuatorStatus command_torque(std::span<const double> tau) noexcept = 0;
  // Sends this tick's commands to every drive.
  virtual ActuatorStatus write() noexcept = 0;
  // Collects feedback until every expected reply arrived or the deadline passed.
  virtual ActuatorStatus read_until(std::int64_t deadline_ns) noexcept = 0;

  [[nodiscard]] virtual const JointFeedback& feedback(std::size_t joint) const noexcept = 0;
  [[nodiscard]] virtual const ActuatorCounters& counters() const noexcept = 0;
  // The worst state of the buses the joints are on (error_active for a simulated arm).
  [[nodiscard]] virtual BusState bus_state() const noexcept { return BusState::error_active; }

  // Limp (calibration by hand): from the next enable() on, the drives apply no torque and keep
  // reporting (MIT: motor mode, commands kp = kd = t = 0; ODrive: idle, estimates streaming), and
  // command_torque stores zero whatever it is given. False when these actuators cannot go limp.
  virtual bool set_limp(bool limp) noexcept {
    (void)limp;
    return false;
  }

  // Not for the tick: after a stop for a bus reason, drops what still waits in the interfaces' TX
  // queues, so no stale command reaches the motors when a bus returns. Returns what was done.
  [[nodiscard]] virtual std::string flush_tx_queue() { return "nothing queued"; }
  // Not for the tick: every counter, named (by default those of counters()).
  [[nodiscard]] virtual CounterList counter_list() const;

 protected:
  JointActuators() = default;
  JointActuators(const JointActuators&) = default;
  JointActuators& operator=(const JointActuators&) = default;
  JointActuators(JointActuators&&) = default;
  JointActuators& operator=(JointActuators&&) = default;
};

}  // namespace sslbpinn::hal
