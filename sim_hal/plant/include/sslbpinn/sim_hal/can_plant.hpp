// CanPlant: the simulated two-link arm as its drives appear on a CAN bus (MIT motors or ODrive
// axes around RigidBodySim<TwoLinkArm>), with lock-step or real-time integration and fault injection.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "sslbpinn/core/types.hpp"
#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/motor_protocol.hpp"
#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"
#include "sslbpinn/sim_hal/odrive_axis_emulator.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace sslbpinn::sim {

// Joint j is driven by motor (MIT) or axis (ODrive) motor_ids[j], direction +1, gear 1, offset 0.
struct CanPlantConfig {
  static constexpr std::size_t kJoints = 2;

  hal::MotorProtocol protocol{hal::MotorProtocol::mit};
  std::array<std::uint32_t, kJoints> motor_ids{1, 2};
  canid_t host_id{0};  // MIT replies go here
  // MIT: the ranges flashed in the drives (t_min/t_max are also the torque limits). ODrive: only
  // t_max is used, as the axis torque limit.
  hal::MitLimits limits{hal::kAk80_9Limits};
  bool mit_reply_dlc8{false};
  // Lock step: plant time advances one period per command round (every joint got its torque
  // command); the replies of the round report the state after integrating. Otherwise the plant
  // integrates on the caller's clock and MIT drives answer at once with the state before the command.
  bool lockstep{false};
  double rate_hz{1000.0};
  std::optional<double> snr_db{};  // measurement noise on q and qd (per signal), off when empty
  std::uint64_t seed{0};
  core::Vec<2> q0{0.4, -0.3};
  std::uint32_t watchdog_ms{25};  // MIT CAN_TIMEOUT and ODrive watchdog_timeout; 0 = off
  // Faults. Times are plant time in seconds (rounds / rate in lock step); negative = off.
  std::uint32_t drop_every{0};   // drop every Nth reply (MIT command replies, ODrive estimates)
  std::int64_t delay_ns{0};      // hold every outgoing frame this long ...
  double delay_from_s{0.0};      // ... from this plant time on
  double stop_after_s{-1.0};     // send nothing any more from this plant time on
  double error_frame_at_s{-1.0}; // send one bus-off error frame at this plant time
  // A fault inside the drive of joint drive_fault_joint from this plant time on: an MIT drive
  // reports drive_fault_code in the error byte of its replies (needs mit_reply_dlc8; 1..255), an
  // ODrive axis raises it as axis_error bits and drops to idle, as the firmware does.
  double drive_fault_at_s{-1.0};
  std::size_t drive_fault_joint{0};
  std::uint32_t drive_fault_code{0};
  // ODrive lock step only: while no torque command arrived for idle_quiet_ns, heartbeats and
  // estimates go out every idle_period_ns (caller's clock) so the host can enable the axes; a frame
  // that changes an axis' state or error is answered at once with its heartbeat.
  std::int64_t idle_period_ns{10'000'000};
  std::int64_t idle_quiet_ns{50'000'000};
};

// Empty when the configuration is usable; otherwise names the field, value and allowed range.
[[nodiscard]] std::string validate(const CanPlantConfig& config);

struct CanPlantStats {
  std::uint64_t frames_in{0};      // data frames received from the bus
  std::uint64_t frames_ignored{0}; // received but addressed to no drive of this plant
  std::uint64_t frames_out{0};     // frames handed to the bus successfully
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
};

// A pure object on the caller's clock: service(now) handles what arrived and what is due; it never
// blocks, throws or allocates. Not thread-safe.
class CanPlant {
 public:
  static constexpr std::size_t kJoints = CanPlantConfig::kJoints;

  // Precondition: validate(config) is empty.
  CanPlant(hal::CanBus& bus, const CanPlantConfig& config);

  void service(std::int64_t now_ns) noexcept;
  // The latest time service() must run again (next step, held frame or cyclic frame).
  [[nodiscard]] std::int64_t next_deadline_ns(std::int64_t now_ns) const noexcept;

  [[nodiscard]] double time_s() const noexcept { return static_cast<double>(plant_time_ns_) * 1e-9; }
  [[nodiscard]] const core::Vec<2>& q() const noexcept { return sim_.q(); }
  [[nodiscard]] const core::Vec<2>& qd() const noexcept { return sim_.qd(); }
  [[nodiscard]] const core::Vec<2>& last_torque() const noexcept { return tau_; }
  [[nodiscard]] const CanPlantStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const CanPlantConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const MitMotorEmulator& mit(std::size_t j) const noexcept { return mit_[j]; }
  [[nodiscard]] const OdriveAxisEmulator& odrive(std::size_t j) const noexcept { return odrive_[j]; }
  // The summary printed at exit, key=value lines.
  [[nodiscard]] std::string summary() const;

 private:
  struct Held {
    std::int64_t due_ns{0};
    hal::CanFrame frame;
  };
  static constexpr std::size_t kHeldCapacity = 512;

  void handle(const hal::CanFrame& f, std::int64_t now_ns) noexcept;
  void handle_mit(const hal::CanFrame& f, std::int64_t now_ns) noexcept;
  void handle_odrive(const hal::CanFrame& f, std::int64_t now_ns) noexcept;
  void integrate() noexcept;  // one period with the drives' torques
  void finish_round(std::int64_t now_ns) noexcept;
  void advance_realtime(std::int64_t now_ns) noexcept;
  void idle_feedback(std::int64_t now_ns) noexcept;
  void timed_faults(std::int64_t now_ns) noexcept;
  void poll_odrive(std::int64_t now_ns) noexcept;
  void emit(const hal::CanFrame& f, std::int64_t now_ns, bool is_reply) noexcept;
  void flush_held(std::int64_t now_ns) noexcept;
  void send_now(const hal::CanFrame& f) noexcept;
  [[nodiscard]] MotorState motor_state(std::size_t j) const noexcept;
  [[nodiscard]] hal::CanFrame mit_reply(std::size_t j) const noexcept;
  void measure() noexcept;

  hal::CanBus* bus_;
  CanPlantConfig cfg_;
  std::int64_t period_ns_;
  RigidBodySim<TwoLinkArm> sim_;
  std::optional<MeasurementNoise<2>> noise_;
  core::Vec<2> q_meas_, qd_meas_;
  core::Vec<2> tau_ = core::Vec<2>::Zero();
  std::array<MitMotorEmulator, kJoints> mit_;
  std::array<OdriveAxisEmulator, kJoints> odrive_;
  std::array<bool, kJoints> pending_{};
  std::array<bool, kJoints> watchdog_was_expired_{};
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
