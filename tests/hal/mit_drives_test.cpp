// SPDX-License-Identifier: Apache-2.0
// MitDrives over the virtual bus: frames, mapping, staleness, anomalies, and how messages name joints.
#include <gtest/gtest.h>

#include <linux/can/error.h>

#include <cmath>
#include <limits>
#include <string>

#include "drive_plant.hpp"
#include "sslbpinn/hal/mit_drives.hpp"

namespace sslbpinn::hal {
namespace {

using sim::MitEmulatorConfig;
using sim::VirtualCanLink;
using testing::DrivePlant;
using testing::kMs;
using testing::L;
using testing::qp;
using testing::qt;
using testing::qv;


// joint 0 "hip" -> motor 1 (+1, gear 1, no offset); joint 1 "knee" -> motor 2 (-1, gear 2, offset 0.5 rad).
DriveGroupConfig two_joint_config() {
  DriveGroupConfig c;
  c.joint_count = 2;
  c.joints[0] = JointMapping{1, 1.0, 1.0, 0.0, std::numeric_limits<double>::infinity(), L};
  c.joints[1] = JointMapping{2, -1.0, 2.0, 0.5, std::numeric_limits<double>::infinity(), L};
  c.names[0] = joint_name("hip");
  c.names[1] = joint_name("knee");
  return c;
}

class MitDriverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::array<canid_t, 4> ids{};
    const std::size_t n = MitDrives::expected_reply_ids(config_, ids);
    ASSERT_EQ(n, 1U);
    EXPECT_EQ(ids[0], 0U);
    ASSERT_TRUE(link_.host().set_filter(std::span(ids.data(), n)));
    plant_.add_mit(MitEmulatorConfig{1, 0, L, 25, false});
    plant_.add_mit(MitEmulatorConfig{2, 0, L, 25, true});
    Result<MitDrives> d = MitDrives::create(link_.host(), config_);
    ASSERT_TRUE(d.ok()) << d.error().message;
    driver_.emplace(std::move(d).value());
  }

  void enable() {
    plant_.start();
    const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 200 * kMs);
    plant_.stop();
    ASSERT_TRUE(s.ok()) << s.what();
    plant_.clear_log();
  }

  ActuatorStatus tick(std::int64_t wait_ns = 2 * kMs) {
    (void)driver_->write();
    plant_.pump(monotonic_now_ns());
    return driver_->read_until(monotonic_now_ns() + wait_ns);
  }

  DriveGroupConfig config_ = two_joint_config();
  VirtualCanLink link_{64};
  DrivePlant plant_{link_.device()};
  std::optional<MitDrives> driver_;
};

TEST_F(MitDriverTest, EnableSendsEnterMotorModeToEachMotorAndConfirmsByReply) {
  plant_.start();
  const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 200 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_TRUE(driver_->enabled());
  EXPECT_TRUE(plant_.mit(0).motor_mode());
  EXPECT_TRUE(plant_.mit(1).motor_mode());
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 2U);
  EXPECT_EQ(log[0], mit::make_special(1, mit::Special::enter_motor_mode));
  EXPECT_EQ(log[1], mit::make_special(2, mit::Special::enter_motor_mode));
  EXPECT_EQ(log[1].raw.data[7], 0xFC);
  EXPECT_EQ(driver_->counters().replies, 2U);
}

TEST_F(MitDriverTest, EnableFailsNamingTheMotorThatDidNotAnswer) {
  plant_.mute(1, true);
  plant_.start();
  const std::int64_t t0 = monotonic_now_ns();
  const ActuatorStatus s = driver_->enable(t0 + 20 * kMs);
  const std::int64_t waited = monotonic_now_ns() - t0;
  plant_.stop();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "knee (joint 1, motor id 2): no reply to enter motor mode before the deadline");
  EXPECT_FALSE(driver_->enabled());
  EXPECT_GE(waited, 20 * kMs);
  EXPECT_LT(waited, 200 * kMs);
}

TEST_F(MitDriverTest, RepliesToTheEnableMakeTheFirstReadFresh) {
  enable();
  // No command since the enable: its replies are the newest feedback, and they are fresh.
  EXPECT_TRUE(driver_->read_until(monotonic_now_ns()).ok());
  EXPECT_EQ(driver_->stale_mask(), 0U);
  EXPECT_TRUE(driver_->feedback(0).fresh);
  EXPECT_TRUE(driver_->feedback(1).fresh);
  // The next read has nothing new.
  (void)driver_->read_until(monotonic_now_ns());
  EXPECT_EQ(driver_->stale_mask(), 0b11U);
  EXPECT_FALSE(driver_->feedback(0).fresh);
  EXPECT_EQ(driver_->counters().duplicate_replies, 0U);
}

TEST_F(MitDriverTest, DisableSendsExitMotorMode) {
  enable();
  plant_.start();
  const ActuatorStatus s = driver_->disable(monotonic_now_ns() + 200 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_FALSE(driver_->enabled());
  EXPECT_FALSE(plant_.mit(0).motor_mode());
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 2U);
  EXPECT_EQ(log[0], mit::make_special(1, mit::Special::exit_motor_mode));
  EXPECT_EQ(log[1], mit::make_special(2, mit::Special::exit_motor_mode));
}

TEST_F(MitDriverTest, TickMapsSignGearAndOffsetBothWays) {
  enable();
  plant_.state(0) = {1.0, 2.0, 3.0};
  plant_.state(1) = {1.5, -4.0, 1.0};
  const double tau[2] = {2.0, 3.0};
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  const ActuatorStatus s = tick();
  ASSERT_TRUE(s.ok()) << s.what();

  // Commands (motor side): joint 0: +1 * 2.0 / 1 = 2.0; joint 1: -1 * 3.0 / 2 = -1.5. Pure torque.
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 2U);
  EXPECT_EQ(log[0].raw.can_id, 1U);
  EXPECT_EQ(log[1].raw.can_id, 2U);
  EXPECT_NEAR(plant_.mit(0).command().t, 2.0, qt);
  EXPECT_NEAR(plant_.mit(1).command().t, -1.5, qt);
  EXPECT_EQ(plant_.mit(0).command().kp, 0.0);
  EXPECT_EQ(plant_.mit(0).command().kd, 0.0);
  EXPECT_EQ(plant_.mit(1).command().kp, 0.0);
  EXPECT_EQ(plant_.mit(1).command().kd, 0.0);

  // Feedback: joint 0 = motor 1 as is; joint 1: p = -(1.5 - 0.5) / 2 = -0.5, v = -(-4) / 2 = 2,
  // t = -(1.0) * 2 = -2. Tolerances: one quantum, scaled by the gear.
  const JointFeedback& f0 = driver_->feedback(0);
  const JointFeedback& f1 = driver_->feedback(1);
  EXPECT_NEAR(f0.position, 1.0, qp);
  EXPECT_NEAR(f0.velocity, 2.0, qv);
  EXPECT_NEAR(f0.torque, 3.0, qt);
  EXPECT_NEAR(f1.position, -0.5, qp / 2);
  EXPECT_NEAR(f1.velocity, 2.0, qv / 2);
  EXPECT_NEAR(f1.torque, -2.0, 2 * qt);
  EXPECT_TRUE(f0.fresh);
  EXPECT_TRUE(f1.fresh);
  EXPECT_GT(f0.rx_time_ns, 0);
  EXPECT_LE(f0.rx_time_ns, monotonic_now_ns());
  EXPECT_EQ(driver_->stale_mask(), 0U);
  EXPECT_EQ(driver_->counters().missing_replies, 0U);
  EXPECT_EQ(driver_->counters().late_replies, 0U);  // answers that came after their command
  EXPECT_EQ(driver_->saturated_mask(), 0U);
}

TEST_F(MitDriverTest, MissingReplyMarksJointStaleAndKeepsLastValue) {
  enable();
  plant_.state(1) = {2.5, 0.0, 0.0};
  ASSERT_TRUE(tick().ok());
  const JointFeedback before = driver_->feedback(1);
  EXPECT_NEAR(before.position, -1.0, qp);  // -(2.5 - 0.5) / 2

  plant_.mute(1, true);
  plant_.state(0) = {0.25, 0.0, 0.0};
  plant_.state(1) = {-3.0, 0.0, 0.0};
  const std::int64_t t0 = monotonic_now_ns();
  const ActuatorStatus s = tick(3 * kMs);
  const std::int64_t waited = monotonic_now_ns() - t0;
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 1);
  EXPECT_NE(s.what().find("knee (joint 1, motor id 2): no reply before the deadline (1 of 2 missing)"), std::string_view::npos)
      << s.what();
  EXPECT_GE(waited, 3 * kMs);  // waited to the deadline for the silent motor, and no longer
  EXPECT_LT(waited, 100 * kMs);
  EXPECT_EQ(driver_->stale_mask(), 0b10U);
  EXPECT_FALSE(driver_->feedback(1).fresh);
  EXPECT_EQ(driver_->feedback(1).position, before.position);
  EXPECT_EQ(driver_->feedback(1).rx_time_ns, before.rx_time_ns);
  EXPECT_TRUE(driver_->feedback(0).fresh);
  EXPECT_NEAR(driver_->feedback(0).position, 0.25, qp);
  EXPECT_EQ(driver_->counters().missing_replies, 1U);

  plant_.mute(1, false);
  ASSERT_TRUE(tick().ok());
  EXPECT_TRUE(driver_->feedback(1).fresh);
  EXPECT_NEAR(driver_->feedback(1).position, 1.75, qp);  // -(-3 - 0.5) / 2
}

TEST_F(MitDriverTest, WrongIdUnknownMotorMalformedAndDuplicateRepliesAreCounted) {
  enable();
  sim::VirtualCanBus& dev = link_.device();
  // Not in the host filter: dropped by the bus and counted there, never seen by the driver.
  ASSERT_EQ(dev.send(CanFrame::classic(0x123, {1, 2, 3})), SendStatus::ok);
  (void)driver_->read_until(monotonic_now_ns());
  EXPECT_EQ(link_.host().counters().unexpected, 1U);
  EXPECT_EQ(driver_->counters().wrong_id, 0U);

  // Without a filter the driver sees it and counts it.
  link_.host().clear_filter();
  ASSERT_EQ(dev.send(CanFrame::classic(0x123, {1, 2, 3})), SendStatus::ok);
  ASSERT_EQ(dev.send(CanFrame::classic(0, {0x09, 0x80, 0x00, 0x80, 0x08, 0x00})), SendStatus::ok);  // motor 9
  ASSERT_EQ(dev.send(CanFrame::classic(0, {0x01, 0x80, 0x00, 0x80, 0x08})), SendStatus::ok);        // DLC 5
  CanFrame remote = CanFrame::classic(0, {});
  remote.raw.can_id |= CAN_RTR_FLAG;
  ASSERT_EQ(dev.send(remote), SendStatus::ok);
  (void)driver_->read_until(monotonic_now_ns());
  EXPECT_EQ(driver_->counters().wrong_id, 1U);
  EXPECT_EQ(driver_->counters().unknown_motor, 1U);
  EXPECT_EQ(driver_->counters().malformed, 2U);
  EXPECT_EQ(driver_->counters().replies, 2U);  // only the two enable replies so far

  // A second reply for motor 1 in the same read is a duplicate; the newest value is kept.
  (void)driver_->write();
  plant_.pump(monotonic_now_ns());
  ASSERT_EQ(dev.send(mit::encode_reply(0, MitReply{1, 1.25, 0.0, 0.0, false, 0, 0}, L, false)), SendStatus::ok);
  ASSERT_TRUE(driver_->read_until(monotonic_now_ns() + 2 * kMs).ok());
  EXPECT_EQ(driver_->counters().duplicate_replies, 1U);
  EXPECT_NEAR(driver_->feedback(0).position, 1.25, qp);
}

TEST_F(MitDriverTest, DriveErrorCodeWhileEnabledIsADriveFaultUntilTheDisable) {
  enable();
  ASSERT_TRUE(tick().ok());
  plant_.mit(1).set_error_code(0x05);
  ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "knee (joint 1, motor id 2): drive reports error code 0x05");
  EXPECT_EQ(driver_->feedback(1).drive_error, 0x05U);
  EXPECT_EQ(driver_->feedback(0).drive_error, 0U);  // DLC 6 motor has no error byte
  EXPECT_TRUE(driver_->feedback(1).fresh);          // the reading itself is kept
  EXPECT_EQ(driver_->counters().drive_faults, 1U);
  // The drive clearing its code does not clear the fault: it stays until the disable.
  plant_.mit(1).set_error_code(0);
  s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.what(), "knee (joint 1, motor id 2): drive reports error code 0x05");
  EXPECT_EQ(driver_->counters().drive_faults, 1U);
  plant_.start();
  ASSERT_TRUE(driver_->disable(monotonic_now_ns() + 200 * kMs).ok());
  plant_.stop();
  // Disabled, a code is counted but is no fault of a running joint.
  plant_.mit(1).set_error_code(0x07);
  EXPECT_TRUE(tick().ok());
  EXPECT_EQ(driver_->counters().drive_faults, 2U);
}

TEST_F(MitDriverTest, EnableFailsOnAnErrorCodeInTheReplyToEnterMotorMode) {
  plant_.mit(1).set_error_code(0x03);
  plant_.start();
  ActuatorStatus s = driver_->enable(monotonic_now_ns() + 200 * kMs);
  plant_.stop();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "knee (joint 1, motor id 2): drive reports error code 0x03 in its reply to enter motor mode");
  EXPECT_FALSE(driver_->enabled());
  // Cleared in the drive: the next enable goes through and the ticks run.
  plant_.mit(1).set_error_code(0);
  plant_.start();
  s = driver_->enable(monotonic_now_ns() + 200 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_TRUE(driver_->enabled());
  EXPECT_TRUE(tick().ok());
}

TEST_F(MitDriverTest, ReadingsAtTheEndCodeOfPositionOrVelocityAreSaturated) {
  enable();
  // Motor 1 beyond p_max = 12.5 (code 0xFFFF); motor 2 below v_min = -50 (code 0).
  plant_.state(0) = {20.0, 0.0, 0.0};
  plant_.state(1) = {1.0, -60.0, 0.0};
  ASSERT_TRUE(tick().ok());
  EXPECT_TRUE(driver_->feedback(0).saturated);
  EXPECT_TRUE(driver_->feedback(1).saturated);
  EXPECT_EQ(driver_->saturated_mask(), 0b11U);
  EXPECT_DOUBLE_EQ(driver_->feedback(0).position, 12.5);  // the bound, not the 20 rad
  // One code inside each end is a value: p = 12.49 -> 65508, v = -49.9 -> code 4.
  plant_.state(0) = {12.49, 0.0, 0.0};
  plant_.state(1) = {-12.49, -49.9, 0.0};
  ASSERT_TRUE(tick().ok());
  EXPECT_EQ(driver_->saturated_mask(), 0U);
  // p code 0 and v code 0xFFF as well.
  plant_.state(0) = {-13.0, 0.0, 0.0};
  plant_.state(1) = {1.0, 55.0, 0.0};
  ASSERT_TRUE(tick().ok());
  EXPECT_EQ(driver_->saturated_mask(), 0b11U);
  // A missing reply keeps the last reading, and with it its saturation.
  plant_.mute(1, true);
  plant_.state(0) = {0.0, 0.0, 0.0};
  EXPECT_EQ(tick().error, ActuatorError::no_reply);
  EXPECT_EQ(driver_->saturated_mask(), 0b10U);
}

TEST_F(MitDriverTest, ADriveOneTickBehindIsStaleEveryTickNotFresh) {
  enable();
  ASSERT_TRUE(tick().ok());
  sim::VirtualCanBus& dev = link_.device();
  // Motor 2 answers each command only after the host's read of it has ended: its reply to the
  // previous command arrives just before the next command goes out.
  plant_.mute(1, true);
  EXPECT_EQ(tick(kMs / 2).error, ActuatorError::no_reply);  // the first lagging command
  for (int k = 0; k < 5; ++k) {
    const double p = 0.5 + 0.25 * k;  // motor side; joint 1 = -(p - 0.5) / 2
    ASSERT_EQ(dev.send(mit::encode_reply(0, MitReply{2, p, 0.0, 0.0, true, 0, 0}, L, true)), SendStatus::ok);
    const ActuatorStatus s = tick(kMs / 2);
    EXPECT_EQ(s.error, ActuatorError::no_reply) << k;
    EXPECT_EQ(s.joint, 1) << k;
    EXPECT_EQ(driver_->stale_mask(), 0b10U) << k;
    EXPECT_FALSE(driver_->feedback(1).fresh) << k;
    EXPECT_TRUE(driver_->feedback(0).fresh) << k;
    // The late reply's values are the joint's latest feedback.
    EXPECT_NEAR(driver_->feedback(1).position, -(p - 0.5) / 2.0, qp) << k;
  }
  EXPECT_EQ(driver_->counters().late_replies, 5U);
  EXPECT_EQ(driver_->counters().missing_replies, 6U);
  EXPECT_EQ(driver_->counters().duplicate_replies, 0U);
  // Back in step: the answer comes after its command and is fresh again.
  plant_.mute(1, false);
  ASSERT_TRUE(tick().ok());
  EXPECT_EQ(driver_->stale_mask(), 0U);
  EXPECT_EQ(driver_->counters().late_replies, 5U);
}

TEST_F(MitDriverTest, ErrorFramesOfEveryClassNeverReachTheDriverAsReplies) {
  enable();
  link_.host().clear_filter();
  // Payloads that would decode as a reply from motor 1 to host ID 0.
  const std::uint8_t reply_like[8] = {0x01, 0x80, 0x00, 0x80, 0x08, 0x00, 0x00, 0x05};
  const canid_t classes[] = {CAN_ERR_PROT | CAN_ERR_BUSERROR, CAN_ERR_TRX, CAN_ERR_LOSTARB, CAN_ERR_ACK,
                             CAN_ERR_CRTL, CAN_ERR_TX_TIMEOUT, 0U};
  const std::uint64_t replies = driver_->counters().replies;
  for (const canid_t cls : classes) link_.host().inject_error_frame(make_error_frame(cls, reply_like));
  (void)driver_->read_until(monotonic_now_ns());
  EXPECT_EQ(driver_->counters().replies, replies);
  EXPECT_EQ(driver_->counters().malformed + driver_->counters().wrong_id + driver_->counters().unknown_motor, 0U);
  EXPECT_EQ(driver_->counters().drive_faults, 0U);
  const CanCounters c = link_.host().counters();
  EXPECT_EQ(c.error_frames, 7U);
  EXPECT_EQ(c.protocol_errors, 1U);
  EXPECT_EQ(c.bus_errors, 1U);
  EXPECT_EQ(c.transceiver_errors, 1U);
  EXPECT_EQ(c.lost_arbitration, 1U);
  EXPECT_EQ(c.ack_errors, 1U);
  EXPECT_EQ(c.tx_timeouts, 1U);
  EXPECT_EQ(link_.host().state(), BusState::error_active);
}

TEST_F(MitDriverTest, CommandsAreClampedAndNonFiniteTorqueBecomesZero) {
  enable();
  const double tau[2] = {100.0, std::numeric_limits<double>::quiet_NaN()};
  const ActuatorStatus s = driver_->command_torque(tau);
  EXPECT_EQ(s.error, ActuatorError::bad_command);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "knee (joint 1, motor id 2): torque = nan is not finite; sending 0");
  EXPECT_EQ(driver_->counters().command_clamped, 1U);
  EXPECT_EQ(driver_->counters().command_not_finite, 1U);
  ASSERT_TRUE(tick().ok());
  // 100 N m clamps to t_max = 18 -> integer 4095 held at 4094 -> 4094 * 36 / 4095 - 18.
  EXPECT_NEAR(plant_.mit(0).command().t, 4094.0 * 36.0 / 4095.0 - 18.0, 1e-12);
  EXPECT_NEAR(plant_.mit(1).command().t, 0.0, qt);

  const double three[3] = {0.0, 0.0, 0.0};
  const ActuatorStatus wrong = driver_->command_torque(three);
  EXPECT_EQ(wrong.error, ActuatorError::bad_command);
  EXPECT_EQ(wrong.what(), "command has 3 torques for 2 joints");
}

TEST_F(MitDriverTest, HostTorqueLimitIsAppliedOnTheMotorSide) {
  config_.joints[1].torque_max = 1.0;  // motor side: joint torque 3 -> motor -1.5 -> clamp -1.0
  Result<MitDrives> d = MitDrives::create(link_.host(), config_);
  ASSERT_TRUE(d.ok());
  driver_.emplace(std::move(d).value());
  enable();
  const double tau[2] = {0.5, 3.0};
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  ASSERT_TRUE(tick().ok());
  EXPECT_NEAR(plant_.mit(1).command().t, -1.0, qt);
  EXPECT_EQ(driver_->counters().command_clamped, 1U);
}

TEST_F(MitDriverTest, WhileDisabledWriteSendsZeroTorque) {
  const double tau[2] = {5.0, 5.0};
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  ASSERT_TRUE(tick().ok());
  const Decoded<MitCommand> c = mit::decode_command(plant_.log().at(0), 1, L);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c.value.t, 0.0, qt);
  EXPECT_TRUE(driver_->feedback(0).fresh);  // feedback flows while disabled
}

// Limp: motor mode as usual, then every command kp = kd = t = 0 whatever torque is asked for, and
// the replies keep coming.
TEST_F(MitDriverTest, LimpCommandsZeroGainsAndTorque) {
  ASSERT_TRUE(driver_->set_limp(true));
  plant_.start();
  const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 200 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_TRUE(plant_.mit(0).motor_mode());
  plant_.clear_log();
  const double tau[2] = {5.0, -3.0};
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  ASSERT_TRUE(tick().ok());
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 2U);
  for (std::size_t j = 0; j < 2; ++j) {
    const Decoded<MitCommand> c = mit::decode_command(log[j], static_cast<std::uint32_t>(j + 1), L);
    ASSERT_TRUE(c.ok());
    EXPECT_NEAR(c.value.t, 0.0, qt);
    EXPECT_EQ(c.value.kp, 0.0);
    EXPECT_EQ(c.value.kd, 0.0);
    EXPECT_TRUE(driver_->feedback(j).fresh);
  }
  ASSERT_TRUE(driver_->set_limp(false));
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  ASSERT_TRUE(tick().ok());
  const Decoded<MitCommand> c = mit::decode_command(plant_.log().at(2), 1, L);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c.value.t, 5.0, qt);  // and torque again once limp is off
}

TEST_F(MitDriverTest, FullTxQueueIsCountedAndReportedStuckAfterThreeWritesInARow) {
  enable();
  link_.host().fail_next_sends(6, SendStatus::queue_full);
  ActuatorStatus s = driver_->write();
  EXPECT_EQ(s.error, ActuatorError::tx_queue_full);
  EXPECT_EQ(s.joint, 0);
  EXPECT_EQ(s.what(), "hip (joint 0, motor id 1): TX queue full, frame 0x001 dropped");
  EXPECT_EQ(driver_->write().error, ActuatorError::tx_queue_full);
  s = driver_->write();
  EXPECT_EQ(s.error, ActuatorError::tx_queue_stuck);
  EXPECT_EQ(s.what(), "TX queue full on 3 writes in a row (limit 3): the drives are not acknowledging");
  EXPECT_EQ(driver_->counters().tx_queue_full, 6U);
  EXPECT_EQ(link_.host().counters().tx_dropped, 6U);
  EXPECT_TRUE(driver_->write().ok());  // the queue drains: no retry of old frames, fresh ones go out
  EXPECT_EQ(link_.device().pending(), 2U);
}

TEST_F(MitDriverTest, AnEnableStartsTheCountOfTxDropsInARowAgain) {
  enable();
  link_.host().fail_next_sends(6, SendStatus::queue_full);
  (void)driver_->write();
  (void)driver_->write();
  EXPECT_EQ(driver_->write().error, ActuatorError::tx_queue_stuck);
  enable();  // the queue drained, the drives answer again
  // One dropped frame after the enable is one drop, not the fourth write of the old run.
  link_.host().fail_next_sends(1, SendStatus::queue_full);
  EXPECT_EQ(driver_->write().error, ActuatorError::tx_queue_full);
}

TEST_F(MitDriverTest, BusOffStopsSendingUntilRestart) {
  enable();
  link_.host().inject_error_frame(make_bus_off_error_frame());
  EXPECT_EQ(driver_->read_until(monotonic_now_ns()).error, ActuatorError::bus_off);
  EXPECT_EQ(link_.host().state(), BusState::bus_off);
  const ActuatorStatus s = driver_->write();
  EXPECT_EQ(s.error, ActuatorError::bus_off);
  EXPECT_EQ(link_.device().pending(), 0U);  // nothing queued to be replayed later
  link_.host().inject_error_frame(make_restarted_error_frame());
  (void)driver_->read_until(monotonic_now_ns());
  EXPECT_EQ(link_.host().state(), BusState::error_active);
  EXPECT_TRUE(tick().ok());
}

TEST(MitDriverConfig, ValidationNamesFieldValueAndRange) {
  sim::VirtualCanLink link;
  DriveGroupConfig c = two_joint_config();
  c.joints[1].gear_ratio = -2.0;
  EXPECT_EQ(MitDrives::validate(c), "joints[1] (knee).gear_ratio = -2: must be finite and > 0");
  c = two_joint_config();
  c.joints[0].sign = 0.5;
  EXPECT_EQ(MitDrives::validate(c), "joints[0] (hip).sign = 0.5: must be +1 or -1");
  c = two_joint_config();
  c.joints[1].motor_id = 1;
  EXPECT_EQ(MitDrives::validate(c), "joints[1] (knee).motor_id = 1: already used by joints[0] (hip)");
  c = two_joint_config();
  c.joints[0].motor_id = 300;
  EXPECT_EQ(MitDrives::validate(c),
            "joints[0] (hip).motor_id = 300: must be 1..255 (the reply names it in one byte) and differ from mit_host_id");
  c = two_joint_config();
  c.joint_count = 9;
  EXPECT_EQ(MitDrives::validate(c), "joint_count = 9: must be 1..8");
  c = two_joint_config();
  c.joints[1].mit_limits.v_max = -60.0;
  EXPECT_EQ(MitDrives::validate(c),
            "joints[1] (knee).mit_limits: v_min = -50, v_max = -60: allowed -10000 <= v_min < v_max <= 10000 [rad/s]");
  c = two_joint_config();
  c.joints[0].torque_max = std::numeric_limits<double>::quiet_NaN();
  const Result<MitDrives> r = MitDrives::create(link.host(), c);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "joints[0] (hip).torque_max = nan: must be > 0 (inf = none)");
}


// The steps read_until is made of: collect() never blocks and says whether every reply is in.
TEST_F(MitDriverTest, ReadStepsCollectWithoutBlockingAndFinishJudgesWhatCame) {
  enable();
  ASSERT_TRUE(driver_->read_until(monotonic_now_ns()).ok());  // the enable's replies
  (void)driver_->write();
  driver_->begin_read();
  const std::int64_t t0 = monotonic_now_ns();
  EXPECT_FALSE(driver_->collect());  // nothing answered yet
  EXPECT_LT(monotonic_now_ns() - t0, 50 * kMs);
  plant_.mute(1, true);
  plant_.pump(monotonic_now_ns());
  EXPECT_FALSE(driver_->collect());  // motor 1 answered, motor 2 is silent
  const ActuatorStatus s = driver_->finish_read(false);
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(driver_->missing_mask(), 0b10U);
  EXPECT_EQ(driver_->stale_mask(), 0b10U);
  EXPECT_TRUE(driver_->feedback(0).fresh);
  EXPECT_EQ(driver_->counters().reads, 2U);
  EXPECT_EQ(driver_->counters().missing_replies, 1U);

  plant_.mute(1, false);
  (void)driver_->write();
  driver_->begin_read();
  plant_.pump(monotonic_now_ns());
  EXPECT_TRUE(driver_->collect());
  EXPECT_TRUE(driver_->finish_read(false).ok());
  EXPECT_EQ(driver_->missing_mask(), 0U);
  // A wait that failed is a bus error, ahead of anything else.
  driver_->begin_read();
  const ActuatorStatus failed = driver_->finish_read(true);
  EXPECT_EQ(failed.error, ActuatorError::bus_error);
  EXPECT_EQ(failed.what(), "waiting on the bus failed");
}

// A group inside an arm: statuses carry the arm's joint index, messages its names, and messages
// about the bus name the bus.
TEST(MitDriverNames, StatusesCarryTheArmIndexAndMessagesTheNamesAndTheBus) {
  sim::VirtualCanLink link{64};
  DrivePlant plant{link.device()};
  plant.add_mit(MitEmulatorConfig{1, 0, L, 25, false});
  plant.add_mit(MitEmulatorConfig{2, 0, L, 25, false});
  DriveGroupConfig c = two_joint_config();
  c.arm_index = {3, 5};
  c.names[0] = joint_name("wrist");
  c.names[1] = joint_name("gripper");
  c.bus_name = {'c', 'a', 'n', '1'};  // what CanArm sets on an arm of several buses
  Result<MitDrives> d = MitDrives::create(link.host(), c);
  ASSERT_TRUE(d.ok()) << d.error().message;
  MitDrives& drives = d.value();
  plant.start();
  ASSERT_TRUE(drives.enable(monotonic_now_ns() + 200 * kMs).ok());
  plant.stop();

  plant.mute(1, true);
  (void)drives.write();
  plant.pump(monotonic_now_ns());
  ActuatorStatus s = drives.read_until(monotonic_now_ns() + kMs);
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 5);
  EXPECT_EQ(s.what().rfind("gripper (joint 5, motor id 2): no reply before the deadline (1 of 2 missing)", 0), 0U)
      << s.what();

  link.host().fail_next_sends(6, SendStatus::queue_full);
  (void)drives.write();
  (void)drives.write();
  s = drives.write();
  EXPECT_EQ(s.error, ActuatorError::tx_queue_stuck);
  EXPECT_EQ(s.joint, 3);
  EXPECT_EQ(s.what(), "can1: TX queue full on 3 writes in a row (limit 3): the drives are not acknowledging");

  link.host().inject_error_frame(make_bus_off_error_frame());
  EXPECT_EQ(drives.read_until(monotonic_now_ns()).what(), "can1: bus-off while reading feedback");
  EXPECT_EQ(drives.write().what(), "can1: bus-off: no commands sent");

  c.joints[1].motor_id = 1;
  EXPECT_EQ(MitDrives::validate(c), "joints[5] (gripper).motor_id = 1: already used by joints[3] (wrist)");
}

TEST(MitDriverNames, NamesAreUpTo31PrintableCharactersAndAnUnnamedJointIsItsIndex) {
  DriveGroupConfig c = two_joint_config();
  c.names[1] = joint_name("el\tbow");
  EXPECT_EQ(MitDrives::validate(c),
            "joints[1].name = a name with the character 0x09: must be up to 31 printable ASCII characters (it names "
            "the joint in messages; empty: \"joint <index>\")");
  c.names[1].fill('x');  // no terminator within the 32 bytes
  EXPECT_EQ(MitDrives::validate(c).rfind("joints[1].name = 32 characters or more: must be up to 31", 0), 0U);
  c.names[1] = joint_name(std::string(40, 'y'));  // cut to 31
  EXPECT_EQ(MitDrives::validate(c), "");
  EXPECT_EQ(std::string(c.names[1].data()), std::string(31, 'y'));

  // Unnamed joints are "joint <arm index>", in validation and in statuses.
  c = two_joint_config();
  c.names[0] = joint_name("");
  c.names[1] = joint_name("");
  c.arm_index = {4, 6};
  c.joints[1].motor_id = 1;
  EXPECT_EQ(MitDrives::validate(c), "joints[6] (joint 6).motor_id = 1: already used by joints[4] (joint 4)");
  c.joints[1].motor_id = 2;
  sim::VirtualCanLink link{64};
  Result<MitDrives> d = MitDrives::create(link.host(), c);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(std::string(d.value().config().names[1].data()), "joint 6");
  link.host().fail_next_sends(1, SendStatus::queue_full);
  EXPECT_EQ(d.value().write().what(), "joint 4 (joint 4, motor id 1): TX queue full, frame 0x001 dropped");
}

}  // namespace
}  // namespace sslbpinn::hal
