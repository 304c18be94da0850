// SPDX-License-Identifier: Apache-2.0
// CanArm against the sim_hal drive emulators: mixed protocols on one bus, an arm on two buses read
// within one deadline (virtual buses, buses with file descriptors, and both), latched faults,
// validation, counters and the receive filter per bus.
#include <gtest/gtest.h>

#include <linux/can/error.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include "drive_plant.hpp"
#include "seqpacket_bus.hpp"
#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::hal {
namespace {

using sim::MitEmulatorConfig;
using sim::OdriveEmulatorConfig;
using testing::DrivePlant;
using testing::kMs;
using testing::L;
using testing::qp;
using testing::qt;
using testing::qv;


CanArmJoint joint(const char* name, std::size_t bus, MotorProtocol p, std::uint32_t id, double sign = 1.0,
                  double gear = 1.0, double offset = 0.0) {
  CanArmJoint j;
  j.name = joint_name(name);
  j.bus = bus;
  j.protocol = p;
  j.mapping = JointMapping{id, sign, gear, offset, std::numeric_limits<double>::infinity(), L};
  return j;
}

BusName bus_name(const char* text) {
  BusName n{};
  std::snprintf(n.data(), n.size(), "%s", text);
  return n;
}

std::map<std::string, std::uint64_t> counter_map(const CanArm& arm) {
  std::map<std::string, std::uint64_t> m;
  for (const auto& [k, v] : arm.counter_list()) m[k] = v;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Mixed protocols on one bus: shoulder = MIT motor 1; elbow = ODrive node 3 (-1, gear 2, offset
// 0.5 rad); wrist = MIT motor 2 (-1, gear 2, offset 0.5 rad, DLC-8 replies).

CanArmConfig mixed_config() {
  CanArmConfig c;
  c.joint_count = 3;
  c.buses[0].name = bus_name("can0");
  c.joints[0] = joint("shoulder", 0, MotorProtocol::mit, 1);
  c.joints[1] = joint("elbow", 0, MotorProtocol::odrive, 3, -1.0, 2.0, 0.5);
  c.joints[2] = joint("wrist", 0, MotorProtocol::mit, 2, -1.0, 2.0, 0.5);
  return c;
}

class MixedBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::array<canid_t, CanArm::kMaxReplyIds> ids{};
    const std::size_t n = CanArm::expected_reply_ids(config_, 0, ids);
    // The host ID once, then node 3's heartbeat (3 << 5 | 1) and encoder estimates (3 << 5 | 9).
    ASSERT_EQ(n, 3U);
    EXPECT_EQ(ids[0], 0x000U);
    EXPECT_EQ(ids[1], 0x061U);
    EXPECT_EQ(ids[2], 0x069U);
    EXPECT_EQ(CanArm::expected_reply_ids(config_, 1, ids), 0U);
    ASSERT_TRUE(link_.host().set_filter(std::span(ids.data(), n)));
    plant_.add_mit(MitEmulatorConfig{1, 0, L, 25, false});
    plant_.add_odrive(OdriveEmulatorConfig{3, 5 * kMs, 1 * kMs, 0, 20.0});
    plant_.add_mit(MitEmulatorConfig{2, 0, L, 25, true});
    CanBus* buses[] = {&link_.host()};
    Result<CanArm> a = CanArm::create(buses, config_);
    ASSERT_TRUE(a.ok()) << a.error().message;
    arm_.emplace(std::move(a).value());
  }

  void enable() {
    plant_.start();
    const ActuatorStatus s = arm_->enable(monotonic_now_ns() + 500 * kMs);
    plant_.stop();
    ASSERT_TRUE(s.ok()) << s.what();
    plant_.clear_log();
    sim_time_ = monotonic_now_ns();
  }

  // The ODrive axis runs on a simulated 1 ms clock, so exactly one estimate is due per tick.
  ActuatorStatus tick(std::int64_t wait_ns = 2 * kMs) {
    (void)arm_->write();
    sim_time_ += kMs;
    plant_.pump(sim_time_);
    return arm_->read_until(monotonic_now_ns() + wait_ns);
  }

  CanArmConfig config_ = mixed_config();
  sim::VirtualCanLink link_{64};
  DrivePlant plant_{link_.device()};
  std::optional<CanArm> arm_;
  std::int64_t sim_time_{0};
};

TEST_F(MixedBusTest, OneGroupPerProtocolInTheOrderOfTheirFirstJoint) {
  ASSERT_EQ(arm_->group_count(), 2U);
  EXPECT_EQ(arm_->group(0).name(), "mit");
  EXPECT_EQ(arm_->group(1).name(), "odrive");
  EXPECT_EQ(arm_->place(0).group, 0U);
  EXPECT_EQ(arm_->place(1).group, 1U);
  EXPECT_EQ(arm_->place(1).local, 0U);
  EXPECT_EQ(arm_->place(2).group, 0U);
  EXPECT_EQ(arm_->place(2).local, 1U);
  EXPECT_EQ(arm_->joint_count(), 3U);
  EXPECT_EQ(arm_->name(), "can");
}

TEST_F(MixedBusTest, EnableRunsEachProtocolsSequenceOnTheSharedBus) {
  plant_.start();
  const ActuatorStatus s = arm_->enable(monotonic_now_ns() + 500 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_TRUE(arm_->enabled());
  EXPECT_TRUE(plant_.mit(0).motor_mode());
  EXPECT_TRUE(plant_.mit(1).motor_mode());
  EXPECT_EQ(plant_.odrive(0).axis_state(), odrive::kAxisStateClosedLoop);
  EXPECT_EQ(plant_.odrive(0).control_mode(), odrive::kControlModeTorque);
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 5U);
  EXPECT_EQ(log[0], mit::make_special(1, mit::Special::enter_motor_mode));
  EXPECT_EQ(log[1], mit::make_special(2, mit::Special::enter_motor_mode));
  EXPECT_EQ(log[2], odrive::encode_clear_errors(3));
  EXPECT_EQ(log[3], odrive::encode_set_controller_mode(3, 1, 1));
  EXPECT_EQ(log[4], odrive::encode_set_axis_state(3, 8));
  // Neither group took the other's frames for foreign ones.
  EXPECT_EQ(arm_->counters().wrong_id, 0U);
  EXPECT_EQ(arm_->counters().unknown_motor, 0U);
  EXPECT_EQ(arm_->counters().malformed, 0U);
}

TEST_F(MixedBusTest, TickMapsEveryJointToItsDriveBothWays) {
  enable();
  plant_.state(0) = {1.0, 2.0, 3.0};
  plant_.state(1) = {1.0, -3.0, 0.0};
  plant_.state(2) = {1.5, -4.0, 1.0};
  const double tau[3] = {2.0, 6.0, 3.0};
  ASSERT_TRUE(arm_->command_torque(tau).ok());
  const std::uint64_t sent_before = arm_->counters().commands_sent;
  const ActuatorStatus s = tick();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_EQ(arm_->counters().commands_sent, sent_before + 3U);

  // Motor side: shoulder 2.0; elbow -1 * 6 / 2 = -3 (exact in float); wrist -1 * 3 / 2 = -1.5.
  EXPECT_NEAR(plant_.mit(0).command().t, 2.0, qt);
  EXPECT_EQ(plant_.odrive(0).input_torque(), -3.0F);
  EXPECT_NEAR(plant_.mit(1).command().t, -1.5, qt);

  // Joint side: elbow p = -(1 - 0.5) / 2, v = -(-3) / 2, torque = the command, -1 * -3 * 2 = 6;
  // wrist p = -(1.5 - 0.5) / 2, v = 2, t = -1 * 1 * 2.
  EXPECT_NEAR(arm_->feedback(0).position, 1.0, qp);
  EXPECT_NEAR(arm_->feedback(0).velocity, 2.0, qv);
  EXPECT_NEAR(arm_->feedback(0).torque, 3.0, qt);
  EXPECT_NEAR(arm_->feedback(1).position, -0.25, 1e-6);
  EXPECT_NEAR(arm_->feedback(1).velocity, 1.5, 1e-6);
  EXPECT_DOUBLE_EQ(arm_->feedback(1).torque, 6.0);
  EXPECT_NEAR(arm_->feedback(2).position, -0.5, qp / 2);
  EXPECT_NEAR(arm_->feedback(2).velocity, 2.0, qv / 2);
  EXPECT_NEAR(arm_->feedback(2).torque, -2.0, 2 * qt);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_TRUE(arm_->feedback(j).fresh) << j;
  EXPECT_FALSE(arm_->feedback(3).fresh);  // beyond the arm: an empty reading
  EXPECT_EQ(arm_->stale_mask(), 0U);
  EXPECT_EQ(arm_->counters().wrong_id + arm_->counters().unknown_motor + arm_->counters().malformed, 0U);
}

TEST_F(MixedBusTest, EachFrameIsCountedOnceByTheGroupWhoseIdentifierItCarries) {
  enable();
  link_.host().clear_filter();
  sim::VirtualCanBus& dev = link_.device();
  ASSERT_EQ(dev.send(CanFrame::classic(0x123, {1, 2, 3})), SendStatus::ok);  // nobody's
  ASSERT_EQ(dev.send(CanFrame::classic(0, {0x09, 0x80, 0x00, 0x80, 0x08, 0x00})), SendStatus::ok);  // motor 9
  ASSERT_EQ(dev.send(odrive::encode_set_input_torque(3, 1.0F)), SendStatus::ok);  // node 3, not a reply
  ASSERT_EQ(dev.send(CanFrame::classic(0x069, {1, 2})), SendStatus::ok);          // node 3 estimates, DLC 2
  (void)arm_->read_until(monotonic_now_ns());
  EXPECT_EQ(arm_->counters().wrong_id, 2U);
  EXPECT_EQ(arm_->counters().unknown_motor, 1U);
  EXPECT_EQ(arm_->counters().malformed, 1U);
  EXPECT_EQ(arm_->group(0).counters().unknown_motor, 1U);  // the MIT group: the host ID is its
  EXPECT_EQ(arm_->group(1).counters().malformed, 1U);      // the ODrive group: node 3 is its
}

TEST_F(MixedBusTest, ASilentAxisIsStaleAmongAnsweringMotors) {
  enable();
  ASSERT_TRUE(tick().ok());
  plant_.mute(1, true);
  const ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what().rfind("elbow (joint 1, node 3): no reply before the deadline (1 of 3 missing)", 0), 0U)
      << s.what();
  EXPECT_EQ(arm_->stale_mask(), 0b010U);
  EXPECT_EQ(arm_->counters().missing_replies, 1U);
}

TEST_F(MixedBusTest, DisableSendsEachProtocolsDisableAndBothConfirm) {
  enable();
  plant_.start();
  const ActuatorStatus s = arm_->disable(monotonic_now_ns() + 500 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_FALSE(arm_->enabled());
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 3U);
  EXPECT_EQ(log[0], mit::make_special(1, mit::Special::exit_motor_mode));
  EXPECT_EQ(log[1], mit::make_special(2, mit::Special::exit_motor_mode));
  EXPECT_EQ(log[2], odrive::encode_set_axis_state(3, odrive::kAxisStateIdle));
  EXPECT_EQ(plant_.odrive(0).axis_state(), odrive::kAxisStateIdle);
  EXPECT_FALSE(plant_.mit(1).motor_mode());
}

TEST_F(MixedBusTest, TheLowestBadJointIsReportedAcrossGroups) {
  enable();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double tau[3] = {0.0, nan, nan};  // elbow in the ODrive group, wrist in the MIT group
  const ActuatorStatus s = arm_->command_torque(tau);
  EXPECT_EQ(s.error, ActuatorError::bad_command);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "elbow (joint 1, node 3): torque = nan is not finite; sending 0");
  EXPECT_EQ(arm_->counters().command_not_finite, 2U);
  const double two[2] = {0.0, 0.0};
  EXPECT_EQ(arm_->command_torque(two).what(), "command has 2 torques for 3 joints");
}

// ---------------------------------------------------------------------------------------------
// Two buses, each with two MIT motors (ids 1 and 2 on both: ids are per bus). The buses are
// in-process (no file descriptor: waited on in slices), socket pairs (one poll), or one of each.

enum class BusKind : std::uint8_t { virtual_bus, descriptor };

struct BusPair {
  BusKind kinds[2];
  const char* name;
};

class TwoBusTest : public ::testing::TestWithParam<BusPair> {
 protected:
  void SetUp() override {
    for (std::size_t b = 0; b < 2; ++b) {
      if (GetParam().kinds[b] == BusKind::virtual_bus) {
        virtual_[b].emplace(64);
        host_[b] = &virtual_[b]->host();
        device_[b] = &virtual_[b]->device();
      } else {
        descriptor_[b].emplace();
        host_[b] = &descriptor_[b]->host();
        device_[b] = &descriptor_[b]->device();
        ASSERT_GE(host_[b]->native_handle(), 0);
      }
      plant_[b].emplace(*device_[b]);
      plant_[b]->add_mit(MitEmulatorConfig{1, 0, L, 25, false});
      plant_[b]->add_mit(MitEmulatorConfig{2, 0, L, 25, false});
    }
    config_.joint_count = 4;
    config_.bus_count = 2;
    config_.buses[0].name = bus_name("can0");
    config_.buses[1].name = bus_name("can1");
    config_.joints[0] = joint("shoulder", 0, MotorProtocol::mit, 1);
    config_.joints[1] = joint("elbow", 0, MotorProtocol::mit, 2);
    config_.joints[2] = joint("wrist", 1, MotorProtocol::mit, 1);
    config_.joints[3] = joint("hand", 1, MotorProtocol::mit, 2, -1.0);
    CanBus* buses[] = {host_[0], host_[1]};
    Result<CanArm> a = CanArm::create(buses, config_);
    ASSERT_TRUE(a.ok()) << a.error().message;
    arm_.emplace(std::move(a).value());

    plant_[0]->start();
    plant_[1]->start();
    const ActuatorStatus s = arm_->enable(monotonic_now_ns() + 500 * kMs);
    plant_[0]->stop();
    plant_[1]->stop();
    ASSERT_TRUE(s.ok()) << s.what();
    ASSERT_TRUE(arm_->read_until(monotonic_now_ns()).ok());  // the enable's replies
  }

  std::optional<sim::VirtualCanLink> virtual_[2];
  std::optional<testing::SeqpacketLink> descriptor_[2];
  CanBus* host_[2] = {nullptr, nullptr};
  CanBus* device_[2] = {nullptr, nullptr};
  std::optional<DrivePlant> plant_[2];
  CanArmConfig config_;
  std::optional<CanArm> arm_;
};

TEST_P(TwoBusTest, CollectsBothBusesWithinOneDeadline) {
  plant_[1]->state(1) = {0.75, 0.0, 0.0};
  plant_[0]->start();  // bus 0 answers at once
  ASSERT_TRUE(arm_->write().ok());
  // Bus 1 answers 3 ms later, long after bus 0.
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
    plant_[1]->pump(monotonic_now_ns());
  });
  const std::int64_t t0 = monotonic_now_ns();
  const ActuatorStatus s = arm_->read_until(t0 + 200 * kMs);
  const std::int64_t waited = monotonic_now_ns() - t0;
  late.join();
  plant_[0]->stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_EQ(arm_->stale_mask(), 0U);
  for (std::size_t j = 0; j < 4; ++j) EXPECT_TRUE(arm_->feedback(j).fresh) << j;
  EXPECT_NEAR(arm_->feedback(3).position, -0.75, qp);  // hand = -motor 2 of bus 1
  EXPECT_GE(waited, 3 * kMs);    // it waited for the late bus ...
  EXPECT_LT(waited, 100 * kMs);  // ... and returned when it answered, not at the deadline
  EXPECT_EQ(arm_->counters().missing_replies, 0U);
}

TEST_P(TwoBusTest, ASilentBusStalesOnlyItsJointsWithinTheDeadline) {
  plant_[0]->start();  // bus 1 is never served
  ASSERT_TRUE(arm_->write().ok());
  const std::int64_t t0 = monotonic_now_ns();
  // 50 ms: time enough for bus 0's plant thread to answer on a loaded machine.
  const ActuatorStatus s = arm_->read_until(t0 + 50 * kMs);
  const std::int64_t waited = monotonic_now_ns() - t0;
  plant_[0]->stop();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 2);
  // Counted over the arm: two of its four joints.
  EXPECT_EQ(s.what().rfind("wrist (joint 2, motor id 1): no reply before the deadline (2 of 4 missing)", 0), 0U)
      << s.what();
  EXPECT_EQ(arm_->stale_mask(), 0b1100U);
  EXPECT_TRUE(arm_->feedback(0).fresh);
  EXPECT_TRUE(arm_->feedback(1).fresh);
  EXPECT_EQ(arm_->counters().missing_replies, 2U);
  EXPECT_GE(waited, 50 * kMs);  // to the deadline for the silent bus
  EXPECT_LT(waited, 90 * kMs);  // and not past it by more than scheduling
}

TEST_P(TwoBusTest, CountersAreSummedOverGroupsAndNamedPerBus) {
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(arm_->write().ok());
    plant_[0]->pump(monotonic_now_ns());
    plant_[1]->pump(monotonic_now_ns());
    ASSERT_TRUE(arm_->read_until(monotonic_now_ns() + 50 * kMs).ok());
  }
  const ActuatorCounters& c = arm_->counters();
  // 4 enter motor mode, then 5 writes of 4 commands; every one answered.
  EXPECT_EQ(c.commands_sent, 24U);
  EXPECT_EQ(c.replies, 24U);
  EXPECT_EQ(c.writes, 10U);  // 5 arm writes, one per group each
  EXPECT_EQ(c.commands_sent, arm_->group(0).counters().commands_sent + arm_->group(1).counters().commands_sent);
  const std::map<std::string, std::uint64_t> m = counter_map(*arm_);
  EXPECT_EQ(m.size(), 16U + 2U * 14U);
  EXPECT_EQ(m.at("replies"), 24U);
  EXPECT_EQ(m.count("bus_off"), 0U);  // several buses: every bus counter is named by its bus
  EXPECT_EQ(m.at("can0.bus_off"), 0U);
  EXPECT_EQ(m.at("can1.unexpected_frames"), 0U);
}

TEST_P(TwoBusTest, DisableSendsToEveryBusBeforeWaitingOnAny) {
  plant_[0]->start();  // bus 1's drives are unreachable
  const std::int64_t t0 = monotonic_now_ns();
  const ActuatorStatus s = arm_->disable(t0 + 20 * kMs);
  const std::int64_t waited = monotonic_now_ns() - t0;
  plant_[0]->stop();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 2);
  EXPECT_EQ(s.what(), "wrist (joint 2, motor id 1): no reply to exit motor mode before the deadline");
  EXPECT_FALSE(plant_[0]->mit(0).motor_mode());
  EXPECT_FALSE(plant_[0]->mit(1).motor_mode());
  EXPECT_FALSE(arm_->enabled());
  EXPECT_LT(waited, 150 * kMs);  // one deadline for both buses
  // Bus 1's frames went out at once, beside bus 0's.
  plant_[1]->pump(monotonic_now_ns());
  EXPECT_FALSE(plant_[1]->mit(0).motor_mode());
  EXPECT_FALSE(plant_[1]->mit(1).motor_mode());
}

INSTANTIATE_TEST_SUITE_P(
    Buses, TwoBusTest,
    ::testing::Values(BusPair{{BusKind::virtual_bus, BusKind::virtual_bus}, "InProcessSlices"},
                      BusPair{{BusKind::descriptor, BusKind::descriptor}, "DescriptorsInOnePoll"},
                      BusPair{{BusKind::descriptor, BusKind::virtual_bus}, "OneWithoutADescriptor"}),
    [](const ::testing::TestParamInfo<BusPair>& i) { return std::string(i.param.name); });

// ---------------------------------------------------------------------------------------------
// Latched faults, as the loop relies on: shoulder = MIT motor 1, elbow = MIT motor 2 (DLC 8).

class LatchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_.joint_count = 2;
    config_.joints[0] = joint("shoulder", 0, MotorProtocol::mit, 1);
    config_.joints[1] = joint("elbow", 0, MotorProtocol::mit, 2);
    plant_.add_mit(MitEmulatorConfig{1, 0, L, 25, false});
    plant_.add_mit(MitEmulatorConfig{2, 0, L, 25, true});
    CanBus* buses[] = {&link_.host()};
    Result<CanArm> a = CanArm::create(buses, config_);
    ASSERT_TRUE(a.ok()) << a.error().message;
    arm_.emplace(std::move(a).value());
  }
  ActuatorStatus enable() {
    plant_.start();
    const ActuatorStatus s = arm_->enable(monotonic_now_ns() + 200 * kMs);
    plant_.stop();
    return s;
  }
  ActuatorStatus disable() {
    plant_.start();
    const ActuatorStatus s = arm_->disable(monotonic_now_ns() + 200 * kMs);
    plant_.stop();
    return s;
  }
  ActuatorStatus tick() {
    (void)arm_->write();
    plant_.pump(monotonic_now_ns());
    return arm_->read_until(monotonic_now_ns() + 2 * kMs);
  }

  CanArmConfig config_;
  sim::VirtualCanLink link_{64};
  DrivePlant plant_{link_.device()};
  std::optional<CanArm> arm_;
};

TEST_F(LatchTest, ADriveFaultIsReportedUntilASuccessfulEnableNotJustUntilTheDisable) {
  ASSERT_TRUE(enable().ok());
  ASSERT_TRUE(tick().ok());
  plant_.mit(1).set_error_code(0x05);
  const char* fault = "elbow (joint 1, motor id 2): drive reports error code 0x05";
  ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), fault);
  plant_.mit(1).set_error_code(0);
  ASSERT_TRUE(disable().ok());
  // The drives are disabled and report no error: the fault that stopped the arm is still reported.
  s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.what(), fault);
  ASSERT_TRUE(enable().ok());
  EXPECT_TRUE(tick().ok());
}

TEST_F(LatchTest, AStuckTxQueueIsReportedByEveryReadUntilTheNextEnable) {
  ASSERT_TRUE(enable().ok());
  ASSERT_TRUE(arm_->read_until(monotonic_now_ns()).ok());  // the enable's replies
  link_.host().fail_next_sends(6, SendStatus::queue_full);
  EXPECT_EQ(arm_->write().error, ActuatorError::tx_queue_full);  // one drop: counted, not latched
  // Nothing went out, so nothing is awaited: stale, not missing, and no fault.
  EXPECT_TRUE(arm_->read_until(monotonic_now_ns()).ok());
  EXPECT_EQ(arm_->stale_mask(), 0b11U);
  EXPECT_EQ(arm_->write().error, ActuatorError::tx_queue_full);
  EXPECT_EQ(arm_->write().error, ActuatorError::tx_queue_stuck);
  const char* stuck = "TX queue full on 3 writes in a row (limit 3): the drives are not acknowledging";
  for (int k = 0; k < 3; ++k) {
    const ActuatorStatus s = tick();  // the queue drained: the drives answer again
    EXPECT_EQ(s.error, ActuatorError::tx_queue_stuck) << k;
    EXPECT_EQ(s.what(), stuck) << k;
    EXPECT_EQ(arm_->stale_mask(), 0U) << k;
  }
  ASSERT_TRUE(enable().ok());
  EXPECT_TRUE(tick().ok());
  EXPECT_EQ(arm_->counters().tx_queue_full, 6U);
}

TEST_F(LatchTest, BusOffOnWriteLatchesUntilAnEnableOnAnErrorActiveBus) {
  ASSERT_TRUE(enable().ok());
  ASSERT_TRUE(tick().ok());
  // Read alone reports the bus while it is off, and does not latch it.
  link_.host().inject_error_frame(make_bus_off_error_frame());
  EXPECT_EQ(arm_->read_until(monotonic_now_ns()).what(), "bus-off while reading feedback");
  EXPECT_EQ(arm_->bus_state(), BusState::bus_off);
  link_.host().inject_error_frame(make_restarted_error_frame());
  EXPECT_EQ(arm_->read_until(monotonic_now_ns()).error, ActuatorError::none);

  link_.host().inject_error_frame(make_bus_off_error_frame());
  (void)arm_->read_until(monotonic_now_ns());
  EXPECT_EQ(arm_->write().what(), "bus-off: no commands sent");
  EXPECT_EQ(link_.device().pending(), 0U);
  link_.host().inject_error_frame(make_restarted_error_frame());
  link_.host().inject_error_frame(make_controller_error_frame(CAN_ERR_CRTL_TX_WARNING));
  ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::bus_off);
  EXPECT_EQ(s.what(), "bus-off: no commands sent");
  EXPECT_EQ(arm_->bus_state(), BusState::error_warning);
  // The drives answer the enable, but the bus is not back to error-active: still latched.
  s = enable();
  EXPECT_EQ(s.error, ActuatorError::bus_error);
  EXPECT_EQ(s.what(),
            "drives enabled, but the bus is error-warning, not error-active: still latched: bus-off: no commands sent");
  EXPECT_EQ(tick().what(), "bus-off: no commands sent");
  link_.host().inject_error_frame(make_controller_error_frame(CAN_ERR_CRTL_ACTIVE));
  (void)arm_->read_until(monotonic_now_ns());
  ASSERT_TRUE(enable().ok());
  EXPECT_TRUE(tick().ok());
}

TEST(CanArmLatch, OnSeveralBusesTheLatchedEnableNamesTheBus) {
  sim::VirtualCanLink links[2] = {sim::VirtualCanLink{64}, sim::VirtualCanLink{64}};
  DrivePlant p0{links[0].device()};
  DrivePlant p1{links[1].device()};
  p0.add_mit(MitEmulatorConfig{1, 0, L, 25, false});
  p1.add_mit(MitEmulatorConfig{1, 0, L, 25, false});
  CanArmConfig c;
  c.joint_count = 2;
  c.bus_count = 2;
  c.buses[0].name = bus_name("can0");
  c.buses[1].name = bus_name("can1");
  c.joints[0] = joint("shoulder", 0, MotorProtocol::mit, 1);
  c.joints[1] = joint("elbow", 1, MotorProtocol::mit, 1);
  CanBus* buses[] = {&links[0].host(), &links[1].host()};
  Result<CanArm> a = CanArm::create(buses, c);
  ASSERT_TRUE(a.ok()) << a.error().message;
  CanArm& arm = a.value();
  const auto enable = [&] {
    p0.start();
    p1.start();
    const ActuatorStatus s = arm.enable(monotonic_now_ns() + 200 * kMs);
    p0.stop();
    p1.stop();
    return s;
  };
  ASSERT_TRUE(enable().ok());
  links[1].host().inject_error_frame(make_bus_off_error_frame());
  (void)arm.read_until(monotonic_now_ns());
  EXPECT_EQ(arm.bus_state(), BusState::bus_off);  // the worst bus
  const ActuatorStatus w = arm.write();
  EXPECT_EQ(w.error, ActuatorError::bus_off);
  EXPECT_EQ(w.what(), "can1: bus-off: no commands sent");
  EXPECT_EQ(links[0].device().pending(), 1U);  // the healthy bus still got its command
  EXPECT_EQ(links[1].device().pending(), 0U);
  links[1].host().inject_error_frame(make_restarted_error_frame());
  links[1].host().inject_error_frame(make_controller_error_frame(CAN_ERR_CRTL_RX_PASSIVE));
  const ActuatorStatus s = enable();
  EXPECT_EQ(s.what(), "drives enabled, but bus can1 is error-passive, not error-active: still latched: can1: "
                      "bus-off: no commands sent");
  EXPECT_EQ(arm.flush_tx_queue(),
            "can0: in-process bus: no interface queue to flush; can1: in-process bus: no interface queue to flush");
}

// ---------------------------------------------------------------------------------------------
// Validation: bus 0 (can0) shoulder MIT 1, elbow MIT 2; bus 1 (can1) wrist MIT 1, hand ODrive 3.

CanArmConfig two_bus_config() {
  CanArmConfig c;
  c.joint_count = 4;
  c.bus_count = 2;
  c.buses[0].name = bus_name("can0");
  c.buses[1].name = bus_name("can1");
  c.joints[0] = joint("shoulder", 0, MotorProtocol::mit, 1);
  c.joints[1] = joint("elbow", 0, MotorProtocol::mit, 2);
  c.joints[2] = joint("wrist", 1, MotorProtocol::mit, 1);
  c.joints[3] = joint("hand", 1, MotorProtocol::odrive, 3);
  return c;
}

TEST(CanArmConfig, TheSameIdOnTwoBusesIsFineTwiceOnOneIsNot) {
  CanArmConfig c = two_bus_config();
  EXPECT_EQ(CanArm::validate(c), "");
  c.joints[1].mapping.motor_id = 1;
  EXPECT_EQ(CanArm::validate(c), "joints[1] (elbow).motor_id = 1: already used by joints[0] (shoulder) on bus 0 (can0)");
  // An MIT id and an ODrive node of the same number are different identifiers.
  c = two_bus_config();
  c.joints[3].mapping.motor_id = 1;
  EXPECT_EQ(CanArm::validate(c), "");
  c.joints[3].protocol = MotorProtocol::mit;
  EXPECT_EQ(CanArm::validate(c), "joints[3] (hand).motor_id = 1: already used by joints[2] (wrist) on bus 1 (can1)");
}

TEST(CanArmConfig, MitIdsAndTheHostIdMustLieOutsideTheOdriveNodesIdentifiers) {
  // Node 3 owns 96..127 (3 << 5 | cmd).
  CanArmConfig c = two_bus_config();
  c.joints[2].mapping.motor_id = 100;
  EXPECT_EQ(CanArm::validate(c),
            "joints[3] (hand).motor_id = 3 on bus 1 (can1): ODrive node 3 would use the CAN IDs of MIT motor id 100 "
            "(joints[2] (wrist)): the node's 32 IDs must not include it");
  c = two_bus_config();
  std::swap(c.joints[2], c.joints[3]);
  c.joints[3].mapping.motor_id = 127;
  EXPECT_EQ(CanArm::validate(c),
            "joints[3] (wrist).motor_id = 127 on bus 1 (can1): must be outside 96..127, the CAN IDs of ODrive node 3 "
            "(joints[2] (hand))");
  c.joints[3].mapping.motor_id = 128;  // node 4's first identifier, and no node 4 here
  EXPECT_EQ(CanArm::validate(c), "");
  c = two_bus_config();
  c.buses[1].mit_host_id = 100;
  EXPECT_EQ(CanArm::validate(c),
            "buses[1] (can1).mit_host_id = 100: must be outside 96..127, the CAN IDs of ODrive node 3 (joints[3] "
            "(hand))");
  // Without MIT drives on the bus the host ID is unused: node 0 may own 0..31.
  c = two_bus_config();
  c.joints[2].protocol = MotorProtocol::odrive;
  c.joints[2].mapping.motor_id = 0;
  EXPECT_EQ(CanArm::validate(c), "");
  c.joints[0].protocol = MotorProtocol::odrive;
  c.joints[0].mapping.motor_id = 0;
  EXPECT_EQ(CanArm::validate(c),
            "joints[1] (elbow).motor_id = 2 on bus 0 (can0): must be outside 0..31, the CAN IDs of ODrive node 0 "
            "(joints[0] (shoulder))");
}

TEST(CanArmConfig, ErrorsNameTheJointOrBusTheFieldTheValueAndTheRange) {
  CanArmConfig c = two_bus_config();
  c.joints[3].bus = 2;
  EXPECT_EQ(CanArm::validate(c), "joints[3] (hand).bus = 2: must be 0..1 (bus_count = 2)");
  c = two_bus_config();
  c.bus_count = 3;
  EXPECT_EQ(CanArm::validate(c), "buses[2] (2): no joint is on it (its receive filter would accept every frame)");
  c = two_bus_config();
  c.buses[1].name = bus_name("can0");
  EXPECT_EQ(CanArm::validate(c), "buses[1] (can0).name = can0: already the name of buses[0] (it prefixes the bus's counters)");
  c.buses[1].name = bus_name("can 1");
  EXPECT_EQ(CanArm::validate(c), "buses[1].name = a name with the character 0x20: must be up to 15 printable ASCII "
                                 "characters without spaces (it names the bus in messages and counters; empty: its "
                                 "index)");
  c.buses[1].name.fill('c');
  EXPECT_EQ(CanArm::validate(c).rfind("buses[1].name = 16 characters or more: must be up to 15", 0), 0U);
  c = two_bus_config();
  c.buses[0].mit_host_id = 4096;
  EXPECT_EQ(CanArm::validate(c), "buses[0] (can0).mit_host_id = 4096: must be a standard ID 0..2047");
  c = two_bus_config();
  c.joints[2].mapping.gear_ratio = 0.0;
  EXPECT_EQ(CanArm::validate(c), "joints[2] (wrist).gear_ratio = 0: must be finite and > 0");
  c = two_bus_config();
  c.buses[0].mit_host_id = 2;
  EXPECT_EQ(CanArm::validate(c), "joints[1] (elbow).motor_id = 2: must be 1..255 (the reply names it in one byte) and "
                                 "differ from mit_host_id");
  c = two_bus_config();
  c.joints[3].mapping.motor_id = 64;
  EXPECT_EQ(CanArm::validate(c), "joints[3] (hand).motor_id = 64: ODrive node id must be 0..63");
  c = two_bus_config();
  c.joints[0].protocol = static_cast<MotorProtocol>(7);
  EXPECT_EQ(CanArm::validate(c), "joints[0] (shoulder).protocol = 7: must be mit or odrive");
  c = two_bus_config();
  c.joints[1].name = joint_name("el\nbow");
  EXPECT_EQ(CanArm::validate(c).rfind("joints[1].name = a name with the character 0x0A: must be up to 31", 0), 0U);
  c = two_bus_config();
  c.joint_count = 0;
  EXPECT_EQ(CanArm::validate(c), "joint_count = 0: must be 1..8");
  c = two_bus_config();
  c.bus_count = 9;
  EXPECT_EQ(CanArm::validate(c), "bus_count = 9: must be 1..8");

  sim::VirtualCanLink link;
  CanBus* one[] = {&link.host()};
  Result<CanArm> r = CanArm::create(one, two_bus_config());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "buses: 1 given, the configuration has bus_count = 2");
  CanBus* with_null[] = {&link.host(), nullptr};
  r = CanArm::create(with_null, two_bus_config());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "buses[1] (can1): no bus given (null)");
}

TEST(CanArmConfig, UnnamedJointsAndBusesAreNamedByTheirIndex) {
  CanArmConfig c = two_bus_config();
  c.joints[2].name = {};
  c.buses[1].name = {};
  c.joints[3].mapping.motor_id = 64;
  EXPECT_EQ(CanArm::validate(c), "joints[3] (hand).motor_id = 64: ODrive node id must be 0..63");
  c.joints[3].mapping.motor_id = 3;
  c.joints[3].protocol = MotorProtocol::mit;
  c.joints[3].mapping.motor_id = 1;
  EXPECT_EQ(CanArm::validate(c), "joints[3] (hand).motor_id = 1: already used by joints[2] (joint 2) on bus 1 (1)");
  c.joints[3].mapping.motor_id = 2;
  sim::VirtualCanLink links[2] = {sim::VirtualCanLink{64}, sim::VirtualCanLink{64}};
  CanBus* buses[] = {&links[0].host(), &links[1].host()};
  Result<CanArm> a = CanArm::create(buses, c);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_EQ(std::string(a.value().config().joints[2].name.data()), "joint 2");
  EXPECT_EQ(std::string(a.value().config().buses[1].name.data()), "1");
  EXPECT_EQ(counter_map(a.value()).count("1.bus_off"), 1U);
  links[1].host().fail_next_sends(1, SendStatus::queue_full);
  const ActuatorStatus s = a.value().write();
  EXPECT_EQ(s.joint, 2);
  EXPECT_EQ(s.what(), "joint 2 (joint 2, motor id 1): TX queue full, frame 0x001 dropped");
}

TEST(CanArmReplyIds, EachBusListsItsOwnDrives) {
  const CanArmConfig c = two_bus_config();
  std::array<canid_t, CanArm::kMaxReplyIds> ids{};
  ASSERT_EQ(CanArm::expected_reply_ids(c, 0, ids), 1U);
  EXPECT_EQ(ids[0], 0U);
  ASSERT_EQ(CanArm::expected_reply_ids(c, 1, ids), 3U);
  EXPECT_EQ(ids[0], 0U);
  EXPECT_EQ(ids[1], 0x061U);
  EXPECT_EQ(ids[2], 0x069U);
  // An ODrive joint ahead of the MIT joints: the host ID still comes first, and a short span is
  // filled as far as it goes.
  CanArmConfig d = two_bus_config();
  std::swap(d.joints[2], d.joints[3]);
  std::array<canid_t, 2> two{};
  ASSERT_EQ(CanArm::expected_reply_ids(d, 1, two), 2U);
  EXPECT_EQ(two[0], 0U);
  EXPECT_EQ(two[1], 0x061U);
}

TEST(CanArmCounters, OneBusListsTheBusCountersUnprefixed) {
  sim::VirtualCanLink link;
  CanArmConfig c;
  c.joint_count = 1;
  c.joints[0] = joint("shoulder", 0, MotorProtocol::mit, 1);
  CanBus* buses[] = {&link.host()};
  Result<CanArm> a = CanArm::create(buses, c);
  ASSERT_TRUE(a.ok()) << a.error().message;
  link.host().inject_error_frame(make_error_frame(CAN_ERR_ACK));
  link.host().inject_error_frame(make_error_frame(CAN_ERR_ACK));
  (void)a.value().read_until(monotonic_now_ns());
  const std::map<std::string, std::uint64_t> m = counter_map(a.value());
  EXPECT_EQ(m.size(), 16U + 14U);
  EXPECT_EQ(m.at("ack_errors"), 2U);
  EXPECT_EQ(m.at("bus_error_frames"), 2U);
  EXPECT_EQ(m.at("reads"), 1U);
  EXPECT_EQ(a.value().flush_tx_queue(), "in-process bus: no interface queue to flush");
}

}  // namespace
}  // namespace sslbpinn::hal
