// Backend: what the control loop reads from and writes to (the in-process plant or motors on CAN).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"

namespace sslbpinn::firmware {

// One tick's feedback in joint space.
struct BackendFeedback {
  std::array<double, 2> q{}, qd{};
  // CLOCK_MONOTONIC time each joint's values were received (0 = never): the loop turns it into an
  // age and treats feedback older than safety.feedback_max_age as stale.
  std::array<std::int64_t, 2> rx_time_ns{};
  std::uint32_t stale_mask = 0;      // bit j: joint j got no fresh feedback in this read
  std::uint32_t saturated_mask = 0;  // bit j: joint j's position or velocity reading is at the end of its range
  hal::BusState bus = hal::BusState::error_active;
  // Not ok: a fault the drives or the driver reported (drive error code or state, stuck TX
  // queue); the message names the joint, the drive and the code.
  hal::ActuatorStatus fault{};
};

// Per-tick calls (read, write) are noexcept, allocation-free and block only up to a deadline.
class Backend {
 public:
  virtual ~Backend() = default;
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  // Not per tick: block up to the deadline.
  virtual hal::ActuatorStatus enable(std::int64_t deadline_ns) noexcept = 0;
  virtual hal::ActuatorStatus disable(std::int64_t deadline_ns) noexcept = 0;
  // Collects the replies (waiting at most until deadline_ns) into `out`.
  virtual void read(std::int64_t deadline_ns, BackendFeedback& out) noexcept = 0;
  // Sends this tick's torques; dt [s] is the time since the previous tick's deadline (the
  // in-process plant follows its clock instead and holds the torque until the next write).
  virtual void write(const std::array<double, 2>& tau, double dt) noexcept = 0;
  // After a stop for a bus reason: drop whatever still waits in the interface's TX queue, so no
  // stale command reaches the motors later (a queue kept while the drives did not ACK is sent the
  // moment the bus returns). Returns what was done.
  virtual std::string flush_tx_queue() { return "nothing queued"; }
  // The backend's counters (name, value) for the exit summary and the stats JSON.
  [[nodiscard]] virtual std::vector<std::pair<std::string, std::uint64_t>> counters() const = 0;
  // "<name>.<counter>=<value>" lines.
  [[nodiscard]] std::string summary() const {
    std::string s;
    for (const auto& [k, v] : counters()) s += std::string(name()) + "." + k + "=" + std::to_string(v) + "\n";
    return s;
  }

 protected:
  Backend() = default;
  Backend(const Backend&) = default;
  Backend& operator=(const Backend&) = default;
};

}  // namespace sslbpinn::firmware
