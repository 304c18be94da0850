// SPDX-License-Identifier: Apache-2.0
// DriveGroup: the joints of one drive protocol on one CanBus, with the bookkeeping both protocols
// share (joint mapping, feedback, expected replies, staleness, TX drops, counters). MitDrives and
// OdriveDrives add their frames; CanArm runs several groups on several buses.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/motor_protocol.hpp"

namespace sslbpinn::hal {

// A joint's name, as messages name it: up to 31 printable ASCII characters, in a fixed array so a
// status that names a joint never allocates. Empty means unnamed: the joint is then "joint <index>".
inline constexpr std::size_t kMaxJointNameLength = 31;
using JointName = std::array<char, kMaxJointNameLength + 1>;
// `text` cut to kMaxJointNameLength characters.
[[nodiscard]] JointName joint_name(std::string_view text) noexcept;
// `name`, or "joint <index>" when it is empty.
[[nodiscard]] JointName joint_name_or_default(const JointName& name, std::size_t index) noexcept;

// A bus's name (e.g. its interface name): up to 15 printable characters without spaces, as
// IFNAMSIZ allows. Empty means unnamed: an arm names the bus by its index.
inline constexpr std::size_t kMaxBusNameLength = 15;
using BusName = std::array<char, kMaxBusNameLength + 1>;

// How one joint maps onto one drive.
//
// Convention (motor side = what the drive reports and accepts, after its own gearbox):
//   joint position = sign * (motor position - zero_offset) / gear_ratio
//   joint velocity = sign * motor velocity / gear_ratio
//   joint torque   = sign * motor torque * gear_ratio
//   motor torque command = sign * joint torque / gear_ratio
// so power is the same on both sides. zero_offset is in motor radians. gear_ratio is an external
// reduction (> 0); an AK80-9 already reports its output shaft, so it is 1 there.
struct JointMapping {
  std::uint32_t motor_id{0};  // MIT: motor CAN ID (1..255, != the host ID); ODrive: node id (0..63)
  double sign{1.0};           // +1 or -1: the joint turns with (+1) or against (-1) the motor
  double gear_ratio{1.0};
  double zero_offset{0.0};    // rad, motor side
  // Host-side bound on the motor torque command [N m] (motor side: the joint's torque_max / gear_ratio),
  // applied before the protocol's own range.
  double torque_max{std::numeric_limits<double>::infinity()};
  MitLimits mit_limits{kAk80_9Limits};  // MIT only: must match what is flashed in the drive
};

// Empty when `m` is a valid mapping for `protocol` on a bus whose MIT replies go to `host_id`;
// otherwise "<joint>.<field> = <value>: <allowed>", `joint` naming the joint ("joints[1] (elbow)").
[[nodiscard]] std::string validate_joint_mapping(const JointMapping& m, MotorProtocol protocol, canid_t host_id,
                                                 std::string_view joint);
// Empty when `name` is empty or holds up to kMaxJointNameLength printable ASCII characters; else
// what is wrong, `joint` naming the joint ("joints[1]").
[[nodiscard]] std::string validate_joint_name(const JointName& name, std::string_view joint);
// The same for a bus's name (kMaxBusNameLength, no spaces), `bus` naming the bus ("buses[1]").
[[nodiscard]] std::string validate_bus_name(const BusName& name, std::string_view bus);

// The joints of one group and how messages name them.
struct DriveGroupConfig {
  std::size_t joint_count{0};
  std::array<JointMapping, kMaxJoints> joints{};
  // Each joint's index and name in the arm it belongs to, for statuses (ActuatorStatus::joint is
  // the arm index) and messages. By default index i here, and unnamed ("joint <arm index>").
  std::array<std::size_t, kMaxJoints> arm_index{};
  std::array<JointName, kMaxJoints> names{};
  canid_t mit_host_id{0};  // MIT replies go to this ID
  // write() reports tx_queue_stuck once this many calls in a row dropped a frame.
  std::uint32_t max_consecutive_tx_drops{3};
  // Set when the arm has several buses: messages about the bus itself (bus-off, a stuck TX queue)
  // then begin with it. Empty: they name no bus.
  BusName bus_name{};

  DriveGroupConfig() noexcept;
};

// Per-tick use:  read_until(deadline) ; command_torque(tau) ; write().
// While disabled, write() sends zero torque so feedback keeps flowing and drive watchdogs stay fed.
// Drive faults while enabled make read_until return drive_fault, naming the joint, the drive and the
// code, on every read until disable() or the next enable(); enable() itself fails on them.
//
// The blocking calls are each three steps, public for a caller that runs several groups within one
// deadline (CanArm): begin_enable / begin_disable / begin_read send what the step sends (nothing, for
// a read) and return at once; collect() takes in every pending frame without blocking and says
// whether everything the step waits for has arrived; between collect() calls the caller waits on
// the bus until its deadline; finish_enable / finish_disable / finish_read judge what arrived.
class DriveGroup : public JointActuators {
 public:
  [[nodiscard]] std::size_t joint_count() const noexcept override { return config_.joint_count; }
  ActuatorStatus enable(std::int64_t deadline_ns) noexcept override;
  ActuatorStatus disable(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] bool enabled() const noexcept override { return enabled_; }
  ActuatorStatus command_torque(std::span<const double> tau) noexcept override;
  ActuatorStatus write() noexcept override;
  ActuatorStatus read_until(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] const JointFeedback& feedback(std::size_t joint) const noexcept override;
  [[nodiscard]] const ActuatorCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] BusState bus_state() const noexcept override { return bus_->state(); }
  [[nodiscard]] std::string flush_tx_queue() override { return bus_->flush_tx_queue(); }
  bool set_limp(bool limp) noexcept override {
    limp_ = limp;
    return true;
  }
  [[nodiscard]] bool limp() const noexcept { return limp_; }

  // Joints that did not answer in the last read (bit j = joint j of this group).
  [[nodiscard]] std::uint32_t stale_mask() const noexcept { return stale_mask_; }
  // Joints whose expected reply had not come when the last read ended (counted as missing).
  [[nodiscard]] std::uint32_t missing_mask() const noexcept { return missing_mask_; }
  // Joints whose latest reading is saturated (JointFeedback::saturated).
  [[nodiscard]] std::uint32_t saturated_mask() const noexcept;
  [[nodiscard]] const DriveGroupConfig& config() const noexcept { return config_; }

  ActuatorStatus begin_enable() noexcept;
  ActuatorStatus finish_enable() noexcept;
  // Sends every drive its frame even if one fails and returns the first failure (finish_disable
  // reports it again). The group counts as disabled from here on.
  ActuatorStatus begin_disable() noexcept;
  ActuatorStatus finish_disable() noexcept;
  void begin_read() noexcept;
  // Sets fresh and stale, counts the missing replies and returns the read's status. wait_failed:
  // waiting on the bus reported an error.
  ActuatorStatus finish_read(bool wait_failed) noexcept;
  [[nodiscard]] bool collect() noexcept;

  // The no_reply status for `joint` of this group with `missing` of `of` joints missing: how
  // finish_read words it, and how CanArm words it for a whole arm.
  [[nodiscard]] ActuatorStatus no_reply_status(std::size_t joint, int missing, std::size_t of) const noexcept;

  // Pairs this group with the group of the other protocol on the same bus: a frame this group
  // drains and does not claim but `other` does is handled by `other`, so neither reads the other's
  // frames as foreign. Both must stay at their addresses while paired.
  void share_bus(DriveGroup& other) noexcept;

 protected:
  // streamed: feedback arrives whether or not the command went out (ODrive's cyclic estimates), so
  // every joint is awaited after a write; otherwise only those whose command was sent (MIT replies).
  DriveGroup(CanBus& bus, const DriveGroupConfig& config, const char* id_label, bool streamed) noexcept;
  // The whole configuration for `protocol`: joint count, host ID (MIT), names, mappings, unique ids.
  [[nodiscard]] static std::string validate_group(const DriveGroupConfig& config, MotorProtocol protocol);

  // The per-tick command to joint j (motor side, within the joint's limits).
  [[nodiscard]] virtual CanFrame torque_frame(std::size_t j, double tau_motor) const noexcept = 0;
  // True when `frame` carries an identifier this group uses (a bus shared by two groups routes by it).
  [[nodiscard]] virtual bool claims(const CanFrame& frame) const noexcept = 0;
  // Takes one received frame in; counts what is not a valid reply of this group.
  virtual void handle(const ReceivedFrame& rx) noexcept = 0;
  // The protocol's part of begin_enable / begin_disable: the frames, and what confirms them.
  virtual ActuatorStatus send_enable() noexcept = 0;
  virtual ActuatorStatus send_disable() noexcept = 0;
  // Whether joint j confirmed the pending enable or disable, and the failure when it did not.
  [[nodiscard]] virtual bool confirmed(std::size_t j) const noexcept = 0;
  [[nodiscard]] virtual ActuatorStatus unconfirmed(std::size_t j) const noexcept = 0;
  // What may still refuse an enable whose every joint confirmed (MIT: an error code in a reply).
  [[nodiscard]] virtual ActuatorStatus check_enabled() const noexcept { return ActuatorStatus::success(); }

  // "elbow (joint 1, motor id 2)": how every message names a joint.
  struct Label {
    std::array<char, 64> text{};
    [[nodiscard]] const char* c_str() const noexcept { return text.data(); }
  };
  [[nodiscard]] Label label(std::size_t j) const noexcept;
  // The arm's index of joint j, for ActuatorStatus::joint.
  [[nodiscard]] int arm_joint(std::size_t j) const noexcept { return static_cast<int>(config_.arm_index[j]); }
  // "can1: " when the config names the bus, else "".
  [[nodiscard]] const char* bus_prefix() const noexcept { return bus_prefix_.data(); }
  [[nodiscard]] int joint_of_motor(std::uint32_t motor_id) const noexcept;
  // Narrows joint j's command range to what the drive takes (applied after torque_max).
  void limit_command(std::size_t j, double lo, double hi) noexcept;

  ActuatorStatus send_one(std::size_t j, const CanFrame& frame) noexcept;
  // One frame per joint; stops at the first failure. expect_reply: await each sent frame's answer.
  ActuatorStatus send_to_all(std::span<const CanFrame> frames, bool expect_reply) noexcept;
  // One frame per joint, every one even after a failure; returns the first failure.
  ActuatorStatus send_each(std::span<const CanFrame> frames, bool expect_reply) noexcept;
  void store_feedback(std::size_t j, double motor_p, double motor_v, double motor_t, std::int64_t rx_time_ns,
                      bool saturated) noexcept;
  void accept_feedback(std::size_t j, double motor_p, double motor_v, double motor_t, std::int64_t rx_time_ns,
                       bool saturated) noexcept;

  static constexpr std::uint32_t bit(std::size_t j) noexcept { return 1U << j; }

  DriveGroupConfig config_;
  bool enabled_{false};
  bool limp_{false};  // set_limp: enable without torque, commands zero
  std::array<double, kMaxJoints> tau_motor_{};  // next command, motor side, already limited
  std::array<JointFeedback, kMaxJoints> feedback_{};
  std::uint32_t awaiting_{0};      // joints whose reply the current step still expects
  std::uint32_t received_now_{0};  // joints with feedback since the previous read
  std::array<std::int64_t, kMaxJoints> sent_ns_{};  // when the last frame to each drive went out
  ActuatorStatus drive_fault_{};   // the first drive fault while enabled; cleared by enable/disable
  ActuatorCounters counters_{};

 private:
  enum class Step : std::uint8_t { none, reading, confirming };
  void drain() noexcept;
  // Collects until done or the deadline; true when waiting on the bus failed.
  bool wait_until(std::int64_t deadline_ns) noexcept;
  [[nodiscard]] std::uint32_t all_joints() const noexcept { return (1U << config_.joint_count) - 1U; }
  ActuatorStatus end_confirm() noexcept;

  CanBus* bus_;
  DriveGroup* peer_{nullptr};
  const char* id_label_;
  std::uint32_t streamed_mask_;  // joints awaited after every write (streamed feedback)
  std::array<double, kMaxJoints> command_lo_{};
  std::array<double, kMaxJoints> command_hi_{};
  std::array<char, 24> bus_prefix_{};
  Step step_{Step::none};
  std::uint32_t received_in_read_{0};  // joints with feedback within the current read (duplicates)
  std::uint32_t stale_mask_{0};
  std::uint32_t missing_mask_{0};
  std::uint32_t consecutive_tx_drops_{0};
  ActuatorStatus disable_failure_{};  // the first send failure of the pending disable
  std::array<ReceivedFrame, 16> rx_buf_{};
};

}  // namespace sslbpinn::hal
