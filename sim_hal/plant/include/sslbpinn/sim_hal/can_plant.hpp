// SPDX-License-Identifier: Apache-2.0
// CanPlant: a simulated arm of 1..8 joints as its drives appear on one or more CAN buses (each
// joint an MIT motor or an ODrive axis around RigidBodySim<ArmModel<N>>), with lock-step or
// real-time integration and fault injection.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/motor_protocol.hpp"
#include "sslbpinn/sim_hal/arm_model.hpp"
#include "sslbpinn/sim_hal/arm_simulation.hpp"
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"
#include "sslbpinn/sim_hal/odrive_axis_emulator.hpp"

namespace sslbpinn::sim {

// One drive: direction +1, gear 1, offset 0 between it and its joint.
struct CanPlantJoint {
  std::optional<hal::MotorProtocol> protocol{};  // empty: CanPlantConfig::protocol
  // MIT motor id (1..255, != the bus' host id) or ODrive node id (0..63); unique on its bus.
  std::uint32_t motor_id{1};
  std::size_t bus{0};  // index into the buses the plant is constructed with
  // MIT: the ranges flashed in the drive (t_min/t_max are also its torque limits). ODrive: only
  // t_max is used, as the axis torque limit. Empty: CanPlantConfig::limits.
  std::optional<hal::MitLimits> limits{};
  double q0{0.0};  // initial angle [rad]
};

struct CanPlantConfig {
  static constexpr std::size_t kMaxJoints = hal::kMaxJoints;
  static constexpr std::size_t kMaxBuses = hal::kMaxJoints;

  // joints[0 .. joint_count) are simulated. The defaults are motor ids 1..8 on bus 0 and the
  // paper's start q0 = (0.4, -0.3) for the first two joints.
  std::size_t joint_count{2};
  std::array<CanPlantJoint, kMaxJoints> joints{default_joints()};
  ArmModelConfig model{};  // the paper's two-link arm unless set; its joint count must be joint_count
  hal::MotorProtocol protocol{hal::MotorProtocol::mit};  // of every joint that names none
  hal::MitLimits limits{hal::kAk80_9Limits};             // of every joint that names none
  std::size_t bus_count{1};
  std::array<canid_t, kMaxBuses> host_ids{};  // per bus: MIT replies go here
  bool mit_reply_dlc8{false};
  // Lock step: plant time advances one period per command round (every joint on every bus got its
  // torque command); the replies of the round report the state after integrating. Otherwise the
  // plant integrates on the caller's clock and MIT drives answer at once with the state before the command.
  bool lockstep{false};
  double rate_hz{1000.0};
  std::optional<double> snr_db{};  // measurement noise on q and qd (per signal), off when empty
  std::uint64_t seed{0};
  std::uint32_t watchdog_ms{25};  // MIT CAN_TIMEOUT and ODrive watchdog_timeout; 0 = off
  // Faults. Times are plant time in seconds (rounds / rate in lock step); negative = off.
  std::uint32_t drop_every{0};   // drop every Nth reply (MIT command replies, ODrive estimates), over all buses
  std::int64_t delay_ns{0};      // hold every outgoing frame this long ...
  double delay_from_s{0.0};      // ... from this plant time on
  double stop_after_s{-1.0};     // send nothing any more from this plant time on
  double error_frame_at_s{-1.0}; // send one bus-off error frame at this plant time ...
  std::size_t error_frame_bus{0};  // ... on this bus only (the others stay up)
  // A fault inside the drive of joint drive_fault_joint from this plant time on: an MIT drive
  // reports drive_fault_code in the error byte of its replies (needs mit_reply_dlc8; 1..255), an
  // ODrive axis raises it as axis_error bits and drops to idle, as the firmware does.
  double drive_fault_at_s{-1.0};
  std::size_t drive_fault_joint{0};
  std::uint32_t drive_fault_code{0};
  // ODrive joints in lock step only: while no torque command arrived for idle_quiet_ns, heartbeats
  // and estimates go out every idle_period_ns (caller's clock) so the host can enable the axes; a
  // frame that changes an axis' state or error is answered at once with its heartbeat.
  std::int64_t idle_period_ns{10'000'000};
  std::int64_t idle_quiet_ns{50'000'000};

  [[nodiscard]] hal::MotorProtocol protocol_of(std::size_t j) const noexcept {
    return joints[j].protocol.value_or(protocol);
  }
  [[nodiscard]] const hal::MitLimits& limits_of(std::size_t j) const noexcept {
    return joints[j].limits ? *joints[j].limits : limits;
  }

  [[nodiscard]] static constexpr std::array<CanPlantJoint, kMaxJoints> default_joints() noexcept {
    std::array<CanPlantJoint, kMaxJoints> j{};
    for (std::size_t i = 0; i < kMaxJoints; ++i) j[i].motor_id = static_cast<std::uint32_t>(i + 1);
    j[0].q0 = 0.4;
    j[1].q0 = -0.3;
    return j;
  }
};

// Empty when the configuration is usable; otherwise names the field, value and allowed range.
[[nodiscard]] std::string validate(const CanPlantConfig& config);

struct CanPlantBusStats {
  std::uint64_t frames_in{0};
  std::uint64_t frames_out{0};
  std::uint64_t send_failures{0};
};

struct CanPlantStats {
  std::uint64_t frames_in{0};      // data frames received from the buses
  std::uint64_t frames_ignored{0}; // received but addressed to no drive of this plant on that bus
  std::uint64_t frames_out{0};     // frames handed to a bus successfully
  std::uint64_t send_failures{0};
  std::uint64_t commands{0};       // torque commands (MIT non-special frames, ODrive Set_Input_Torque)
  std::uint64_t replies{0};        // MIT replies / ODrive encoder estimates sent
  std::uint64_t heartbeats{0};
  std::uint64_t rounds{0};         // integration steps (lock step: completed command rounds)
  std::uint64_t round_overruns{0}; // lock step: a second command for a joint inside one round
  std::uint64_t dropped{0};        // replies dropped by drop_every
  std::uint64_t delayed{0};        // frames held by delay_ns
  std::uint64_t suppressed{0};     // frames not sent after stop_after_s
  std::uint64_t error_frames{0};   // error frames sent
  std::uint64_t drive_faults{0};   // drive faults raised (drive_fault_at_s)
  std::uint64_t watchdog_expiries{0};
  std::uint64_t delay_queue_full{0};
  std::array<CanPlantBusStats, CanPlantConfig::kMaxBuses> bus{};  // [0, bus_count) in use
};

// A pure object on the caller's clock: service(now) handles what arrived on every bus and what is
// due; it never blocks, throws or allocates. Not thread-safe.
class CanPlant {
 public:
  static constexpr std::size_t kMaxJoints = CanPlantConfig::kMaxJoints;

  // Preconditions: validate(config) is empty; buses holds config.bus_count buses that outlive the
  // plant (std::invalid_argument otherwise). Allocates the simulation.
  CanPlant(std::span<hal::CanBus* const> buses, const CanPlantConfig& config);
  // A plant on one bus (config.bus_count == 1).
  CanPlant(hal::CanBus& bus, const CanPlantConfig& config);

  void service(std::int64_t now_ns) noexcept;
  // The latest time service() must run again (next step, held frame or cyclic frame).
  [[nodiscard]] std::int64_t next_deadline_ns(std::int64_t now_ns) const noexcept;

  [[nodiscard]] double time_s() const noexcept { return static_cast<double>(plant_time_ns_) * 1e-9; }
  [[nodiscard]] std::size_t joint_count() const noexcept { return n_; }
  // The true state (not the measured one), one value per joint.
  [[nodiscard]] std::span<const double> q() const noexcept { return sim_->q(); }
  [[nodiscard]] std::span<const double> qd() const noexcept { return sim_->qd(); }
  [[nodiscard]] std::span<const double> last_torque() const noexcept { return {tau_.data(), n_}; }
  [[nodiscard]] const CanPlantStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const CanPlantConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const MitMotorEmulator& mit(std::size_t j) const noexcept { return mit_[j]; }
  [[nodiscard]] const OdriveAxisEmulator& odrive(std::size_t j) const noexcept { return odrive_[j]; }
  // The summary printed at exit, key=value lines.
  [[nodiscard]] std::string summary() const;

 private:
  struct Held {
    std::int64_t due_ns{0};
    std::size_t bus{0};
    hal::CanFrame frame;
  };
  static constexpr std::size_t kHeldCapacity = 512;

  [[nodiscard]] bool is_mit(std::size_t j) const noexcept { return cfg_.protocol_of(j) == hal::MotorProtocol::mit; }
  void handle(const hal::CanFrame& f, std::size_t bus, std::int64_t now_ns) noexcept;
  void handle_mit(std::size_t j, const hal::CanFrame& f, std::int64_t now_ns) noexcept;
  void handle_odrive(std::size_t j, const hal::CanFrame& f, std::int64_t now_ns) noexcept;
  void command_arrived(std::size_t j, std::int64_t now_ns) noexcept;  // lock step: joint j's torque for this round
  void integrate() noexcept;  // one period with the drives' torques
  void finish_round(std::int64_t now_ns) noexcept;
  void advance_realtime(std::int64_t now_ns) noexcept;
  void idle_feedback(std::int64_t now_ns) noexcept;
  void timed_faults(std::int64_t now_ns) noexcept;
  void poll_odrive(std::size_t j, std::int64_t at_ns) noexcept;
  void emit(const hal::CanFrame& f, std::size_t bus, std::int64_t now_ns, bool is_reply) noexcept;
  void flush_held(std::int64_t now_ns) noexcept;
  void send_now(const hal::CanFrame& f, std::size_t bus) noexcept;
  [[nodiscard]] MotorState motor_state(std::size_t j) const noexcept;
  [[nodiscard]] hal::CanFrame mit_reply(std::size_t j) const noexcept;

  std::array<hal::CanBus*, CanPlantConfig::kMaxBuses> buses_{};
  CanPlantConfig cfg_;
  std::size_t n_;  // joints
  std::int64_t period_ns_;
  bool any_odrive_{false};
  std::unique_ptr<ArmSimulation> sim_;
  std::array<double, kMaxJoints> q_meas_{}, qd_meas_{};
  std::array<double, kMaxJoints> tau_{};
  std::array<MitMotorEmulator, kMaxJoints> mit_;
  std::array<OdriveAxisEmulator, kMaxJoints> odrive_;
  std::array<bool, kMaxJoints> pending_{};
  std::array<bool, kMaxJoints> watchdog_was_expired_{};
  std::int64_t plant_time_ns_{0};
  bool started_{false};
  std::int64_t t0_ns_{0};            // caller time of plant time 0 (real-time mode)
  std::int64_t last_torque_rx_ns_{std::numeric_limits<std::int64_t>::min() / 2};
  std::int64_t next_idle_ns_{0};
  bool error_frame_sent_{false};
  bool drive_fault_raised_{false};
  std::uint64_t reply_count_{0};
  std::array<Held, kHeldCapacity> held_{};
  std::size_t held_head_{0}, held_count_{0};
  CanPlantStats stats_{};
};

}  // namespace sslbpinn::sim
