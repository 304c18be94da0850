// SPDX-License-Identifier: Apache-2.0
// CanArm: the JointActuators of a whole arm on CAN: joints on one or several buses, each with its
// own drive protocol, run as one MitDrives or OdriveDrives group per bus and protocol.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/drive_group.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"
#include "sslbpinn/hal/motor_protocol.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

inline constexpr std::size_t kMaxBuses = kMaxJoints;

struct CanArmJoint {
  JointName name{};  // empty: "joint <index>"
  std::size_t bus{0};  // index into the buses given to CanArm::create
  MotorProtocol protocol{MotorProtocol::mit};
  JointMapping mapping{};
};

struct CanArmBus {
  // Names the bus in messages and prefixes its counters when the arm has several buses
  // (empty: "<index>").
  BusName name{};
  canid_t mit_host_id{0};  // the MIT drives of this bus reply to this ID
};

struct CanArmConfig {
  std::size_t joint_count{0};
  std::array<CanArmJoint, kMaxJoints> joints{};
  std::size_t bus_count{1};
  std::array<CanArmBus, kMaxBuses> buses{};
  // write() reports tx_queue_stuck once a bus dropped a frame on this many writes in a row.
  std::uint32_t max_consecutive_tx_drops{3};
};

// Joint j of the arm is joint `local` of group `group` (CanArm::group).
struct JointPlace {
  std::size_t group{0};
  std::size_t local{0};
};

// Per-tick use:  read_until(deadline) ; command_torque(tau) ; write(), as for every JointActuators.
//
// read_until starts a read on every group, then collects from all buses until every expected reply
// has arrived or the one deadline has passed, waiting for any bus to become readable: in one
// poll(2) when every bus has a file descriptor (CanBus::native_handle), otherwise on each bus in
// turn for at most 100 us at a time, never past the deadline.
//
// Faults latch: tx_queue_stuck and bus_off from write(), drive_fault from read_until, are reported
// by every read_until (and the first one by enable) until an enable succeeds while every bus is
// error-active; an enable whose drives answer on a bus that is not error-active fails with the
// bus state and the latched fault.
class CanArm final : public JointActuators {
 public:
  // `buses[i]` is bus i of the configuration; every bus must outlive the arm. Errors name the
  // joint (index and name) or the bus, the field, the value and the allowed range.
  [[nodiscard]] static Result<CanArm> create(std::span<CanBus* const> buses, const CanArmConfig& config);
  [[nodiscard]] static std::string validate(const CanArmConfig& config);

  // The identifiers the drives on bus `bus` send, for that bus's receive filter: the host ID when
  // it has MIT drives, then heartbeat and encoder estimates of each ODrive axis. Returns how many
  // were written (0 for a bus index the configuration does not have).
  [[nodiscard]] static std::size_t expected_reply_ids(const CanArmConfig& config, std::size_t bus,
                                                      std::span<canid_t> out) noexcept;
  static constexpr std::size_t kMaxReplyIds = 2 * kMaxJoints;

  CanArm(CanArm&&) noexcept = default;
  CanArm& operator=(CanArm&&) noexcept = default;
  CanArm(const CanArm&) = delete;
  CanArm& operator=(const CanArm&) = delete;
  ~CanArm() override = default;

  [[nodiscard]] std::string_view name() const noexcept override { return "can"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return config_.joint_count; }
  ActuatorStatus enable(std::int64_t deadline_ns) noexcept override;
  ActuatorStatus disable(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] bool enabled() const noexcept override;
  ActuatorStatus command_torque(std::span<const double> tau) noexcept override;
  ActuatorStatus write() noexcept override;
  ActuatorStatus read_until(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] const JointFeedback& feedback(std::size_t joint) const noexcept override;
  // The groups' counters summed.
  [[nodiscard]] const ActuatorCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] BusState bus_state() const noexcept override;
  // Every bus's flush; with several buses "<name>: <what was done>" joined by "; ".
  [[nodiscard]] std::string flush_tx_queue() override;
  bool set_limp(bool limp) noexcept override;
  // The summed driver counters, then each bus's (bus_error_frames ... unexpected_frames), named
  // "<bus name>.<counter>" when there are several buses.
  [[nodiscard]] CounterList counter_list() const override;

  // Joints that got no fresh feedback in the last read, and joints whose latest reading is
  // saturated (bit j = arm joint j).
  [[nodiscard]] std::uint32_t stale_mask() const noexcept;
  [[nodiscard]] std::uint32_t saturated_mask() const noexcept;
  // The configuration, every joint and bus named (the defaults filled in).
  [[nodiscard]] const CanArmConfig& config() const noexcept { return config_; }
  // The groups, one per bus and protocol in the order of their first joint, and where each joint is.
  [[nodiscard]] std::size_t group_count() const noexcept { return groups_.size(); }
  [[nodiscard]] const DriveGroup& group(std::size_t index) const noexcept { return *groups_[index]; }
  [[nodiscard]] JointPlace place(std::size_t joint) const noexcept { return places_[joint]; }

 private:
  CanArm(std::span<CanBus* const> buses, const CanArmConfig& config) noexcept;

  ActuatorStatus enable_groups(std::int64_t deadline_ns) noexcept;
  // Collects on every group until all are done or the deadline; returns the buses (bit b) whose
  // wait failed.
  std::uint32_t collect_until(std::int64_t deadline_ns) noexcept;
  WaitStatus wait_any(std::int64_t deadline_ns, std::uint32_t& failed) noexcept;
  WaitStatus poll_all(std::int64_t deadline_ns, std::uint32_t& failed) noexcept;
  void sum_counters() noexcept;

  CanArmConfig config_;
  std::array<CanBus*, kMaxBuses> buses_{};
  std::array<int, kMaxBuses> fds_{};
  bool poll_fds_{false};  // several buses, every one with a file descriptor
  // Heap-held so the groups stay where share_bus pointed them when the arm moves.
  std::vector<std::unique_ptr<DriveGroup>> groups_;
  std::array<std::size_t, kMaxJoints> group_bus_{};
  std::array<JointPlace, kMaxJoints> places_{};
  ActuatorStatus fault_{};  // latched, see the class comment
  ActuatorCounters counters_{};
};

}  // namespace sslbpinn::hal
