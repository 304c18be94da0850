// SPDX-License-Identifier: Apache-2.0
// OdriveDrives over the virtual bus: enable/disable sequences, mapping, staleness, faults.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>

#include "drive_plant.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/odrive_drives.hpp"

namespace sslbpinn::hal {
namespace {

using sim::OdriveEmulatorConfig;
using testing::DrivePlant;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kPi = std::numbers::pi;

// joint 0 "hip" -> node 0 (+1, gear 1); joint 1 "knee" -> node 5 (-1, gear 3, offset 0.2 rad).
DriveGroupConfig odrive_config() {
  DriveGroupConfig c;
  c.joint_count = 2;
  c.names[0] = joint_name("hip");
  c.names[1] = joint_name("knee");
  c.joints[0].motor_id = 0;
  c.joints[1] = JointMapping{5, -1.0, 3.0, 0.2, 8.0, kAk80_9Limits};
  return c;
}

class OdriveDriverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::array<canid_t, 2 * kMaxJoints> ids{};
    const std::size_t n = OdriveDrives::expected_reply_ids(config_, ids);
    // node 0: 0x001, 0x009; node 5: 5 << 5 = 0xA0 -> 0x0A1, 0x0A9
    ASSERT_EQ(n, 4U);
    EXPECT_EQ(ids[0], 0x001U);
    EXPECT_EQ(ids[1], 0x009U);
    EXPECT_EQ(ids[2], 0x0A1U);
    EXPECT_EQ(ids[3], 0x0A9U);
    ASSERT_TRUE(link_.host().set_filter(std::span(ids.data(), n)));
    plant_.add_odrive(OdriveEmulatorConfig{0, 5 * kMs, 1 * kMs, 0, 20.0});
    plant_.add_odrive(OdriveEmulatorConfig{5, 5 * kMs, 1 * kMs, 0, 20.0});
    Result<OdriveDrives> d = OdriveDrives::create(link_.host(), config_);
    ASSERT_TRUE(d.ok()) << d.error().message;
    driver_.emplace(std::move(d).value());
  }

  void enable() {
    plant_.start();
    const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 500 * kMs);
    plant_.stop();
    ASSERT_TRUE(s.ok()) << s.what();
    plant_.clear_log();
    sim_time_ = monotonic_now_ns();
  }

  // One tick with the axes on a simulated 1 ms clock, so exactly one estimate per axis is due.
  ActuatorStatus tick(std::int64_t wait_ns = 2 * kMs) {
    (void)driver_->write();
    sim_time_ += kMs;
    plant_.pump(sim_time_);
    return driver_->read_until(monotonic_now_ns() + wait_ns);
  }

  DriveGroupConfig config_ = odrive_config();
  sim::VirtualCanLink link_{64};
  DrivePlant plant_{link_.device()};
  std::optional<OdriveDrives> driver_;
  std::int64_t sim_time_{0};
};

// Clear_Errors, then torque control (passthrough), and only then the closed-loop request: an axis
// entering closed loop before its mode is set runs the mode it has saved.
TEST_F(OdriveDriverTest, EnableSendsClearErrorsThenTorqueModeThenClosedLoop) {
  plant_.odrive(1).raise_error(0x20);  // a stale fault that Clear_Errors must clear first
  plant_.start();
  const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 500 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_TRUE(driver_->enabled());
  EXPECT_EQ(driver_->axis_state(0), 8);
  EXPECT_EQ(driver_->axis_state(1), 8);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(plant_.odrive(i).axis_state(), 8);
    EXPECT_EQ(plant_.odrive(i).axis_error(), 0U);
    EXPECT_EQ(plant_.odrive(i).control_mode(), 1U);
    EXPECT_EQ(plant_.odrive(i).input_mode(), 1U);
  }
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 6U);
  EXPECT_EQ(log[0], odrive::encode_clear_errors(0));
  EXPECT_EQ(log[1], odrive::encode_clear_errors(5));
  EXPECT_EQ(log[2], odrive::encode_set_controller_mode(0, 1, 1));
  EXPECT_EQ(log[3], odrive::encode_set_controller_mode(5, 1, 1));
  EXPECT_EQ(log[4], odrive::encode_set_axis_state(0, 8));
  EXPECT_EQ(log[5], odrive::encode_set_axis_state(5, 8));
  EXPECT_EQ(log[3].raw.can_id, 0x0ABU);  // 5 << 5 | 0x0B
  EXPECT_EQ(log[5].raw.can_id, 0x0A7U);  // 5 << 5 | 0x07
}

// Limp (calibration by hand): Clear_Errors and idle, never closed loop; the enable is confirmed by
// idle heartbeats and an estimate of each axis, the estimates keep coming, and whatever torque is
// asked for, zero goes out. An axis that enters closed loop while limp is a fault.
TEST_F(OdriveDriverTest, LimpEnablesIdleWithEstimatesAndSendsZeroTorque) {
  ASSERT_TRUE(driver_->set_limp(true));
  plant_.start();
  const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 500 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  EXPECT_TRUE(driver_->enabled());
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 4U);
  EXPECT_EQ(log[0], odrive::encode_clear_errors(0));
  EXPECT_EQ(log[1], odrive::encode_clear_errors(5));
  EXPECT_EQ(log[2], odrive::encode_set_axis_state(0, 1));
  EXPECT_EQ(log[3], odrive::encode_set_axis_state(5, 1));
  for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(plant_.odrive(i).axis_state(), 1);
  plant_.clear_log();
  sim_time_ = monotonic_now_ns();

  plant_.state(1) = {1.1, 0.3, 0.0};
  const double tau[2] = {1.5, 6.0};
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  const ActuatorStatus t = tick();
  ASSERT_TRUE(t.ok()) << t.what();
  EXPECT_EQ(plant_.odrive(0).input_torque(), 0.0F);
  EXPECT_EQ(plant_.odrive(1).input_torque(), 0.0F);
  EXPECT_DOUBLE_EQ(plant_.odrive(1).torque(), 0.0);  // idle: no torque whatever the input
  EXPECT_TRUE(driver_->feedback(1).fresh);
  EXPECT_NEAR(driver_->feedback(1).position, -(1.1 - 0.2) / 3.0, 1e-6);  // sign, gear and offset applied

  // Closed loop is not what a limp enable asked for (someone else sent Set_Axis_State).
  ASSERT_EQ(link_.device().send(odrive::encode_heartbeat(0, OdriveHeartbeat{0, 8, 0, 0})), SendStatus::ok);
  const ActuatorStatus f = tick();
  EXPECT_EQ(f.error, ActuatorError::drive_fault);
  EXPECT_EQ(f.what(), "hip (joint 0, node 0): axis_error 0x00000000, axis state 8 (closed loop) while running");
}

TEST_F(OdriveDriverTest, EnableReportsAnAxisWithoutHeartbeat) {
  plant_.mute(1, true);
  plant_.start();
  const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 30 * kMs);
  plant_.stop();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 1);
  EXPECT_NE(s.what().find("knee (joint 1, node 5): no heartbeat after Set_Axis_State(closed loop)"), std::string_view::npos)
      << s.what();
  EXPECT_FALSE(driver_->enabled());
}

TEST(OdriveDriverEnable, NeedsAnEncoderEstimateBesidesTheClosedLoopHeartbeat) {
  // Estimates every 10 s: the axes go into closed loop, but no state arrives before the deadline.
  sim::VirtualCanLink link{64};
  DrivePlant plant{link.device()};
  plant.add_odrive(OdriveEmulatorConfig{0, 5 * kMs, 10'000 * kMs, 0, 20.0});
  plant.add_odrive(OdriveEmulatorConfig{5, 5 * kMs, 10'000 * kMs, 0, 20.0});
  Result<OdriveDrives> d = OdriveDrives::create(link.host(), odrive_config());
  ASSERT_TRUE(d.ok()) << d.error().message;
  OdriveDrives driver = std::move(d).value();
  plant.start();
  // The first estimates go out at once; they are from before the request and do not count.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  (void)driver.read_until(monotonic_now_ns());
  ASSERT_EQ(driver.stale_mask(), 0U);
  const ActuatorStatus s = driver.enable(monotonic_now_ns() + 40 * kMs);
  plant.stop();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_NE(s.what().find("in closed loop after Set_Axis_State(closed loop), but no encoder estimate"),
            std::string_view::npos)
      << s.what();
  EXPECT_FALSE(driver.enabled());
}

TEST_F(OdriveDriverTest, EnableReportsAnAxisThatStaysIdleWithItsError) {
  // A persistent fault: Clear_Errors does not clear it, so the closed-loop request is refused and
  // heartbeats keep reporting idle with the error bits.
  plant_.set_sticky_error(1, odrive::kErrorEstopRequested);
  plant_.start();
  const ActuatorStatus s = driver_->enable(monotonic_now_ns() + 30 * kMs);
  plant_.stop();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "knee (joint 1, node 5): after Set_Axis_State(closed loop) the axis reports state 1 (want 8) "
                      "and axis_error 0x02000000");
}

TEST_F(OdriveDriverTest, DisableSendsIdleAndConfirmsByHeartbeat) {
  enable();
  plant_.start();
  const ActuatorStatus s = driver_->disable(monotonic_now_ns() + 500 * kMs);
  plant_.stop();
  ASSERT_TRUE(s.ok()) << s.what();
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 2U);
  EXPECT_EQ(log[0], odrive::encode_set_axis_state(0, 1));
  EXPECT_EQ(log[1], odrive::encode_set_axis_state(5, 1));
  EXPECT_EQ(plant_.odrive(0).axis_state(), 1);
  EXPECT_EQ(driver_->axis_state(1), 1);
}

TEST_F(OdriveDriverTest, TickSendsSetInputTorqueAndMapsEncoderEstimates) {
  enable();
  plant_.state(0) = {kPi / 2, 1.0, 0.0};  // 0.25 rev, exact in float
  plant_.state(1) = {1.0, -3.0, 0.0};
  const double tau[2] = {1.5, 6.0};
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  const ActuatorStatus s = tick();
  ASSERT_TRUE(s.ok()) << s.what();

  // Motor torques: 1.5; -1 * 6 / 3 = -2 (exact in float).
  const std::vector<CanFrame> log = plant_.log();
  ASSERT_EQ(log.size(), 2U);
  EXPECT_EQ(log[0], odrive::encode_set_input_torque(0, 1.5F));
  EXPECT_EQ(log[1].raw.can_id, 0x0AEU);  // 5 << 5 | 0x0E
  EXPECT_EQ(plant_.odrive(1).input_torque(), -2.0F);
  EXPECT_DOUBLE_EQ(plant_.odrive(1).torque(), -2.0);

  // Joint 1: p = -(1.0 - 0.2) / 3, v = -(-3) / 3 = 1, torque = commanded -1 * -2 * 3 = 6.
  // Float32 on the wire: about 1e-7 relative.
  EXPECT_DOUBLE_EQ(driver_->feedback(0).position, kPi / 2);
  EXPECT_NEAR(driver_->feedback(0).velocity, 1.0, 1e-6);
  EXPECT_NEAR(driver_->feedback(1).position, -0.8 / 3.0, 1e-6);
  EXPECT_NEAR(driver_->feedback(1).velocity, 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(driver_->feedback(1).torque, 6.0);
  EXPECT_TRUE(driver_->feedback(1).fresh);
}

TEST_F(OdriveDriverTest, TorqueBeyondHostLimitIsClamped) {
  enable();
  const double tau[2] = {0.0, 60.0};  // motor side -20, host limit 8
  ASSERT_TRUE(driver_->command_torque(tau).ok());
  ASSERT_TRUE(tick().ok());
  EXPECT_EQ(plant_.odrive(1).input_torque(), -8.0F);
  EXPECT_EQ(driver_->counters().command_clamped, 1U);
}

TEST_F(OdriveDriverTest, MissingEstimateIsStaleAndNonFiniteEstimateIsOutOfRange) {
  enable();
  plant_.state(1) = {0.5, 0.0, 0.0};
  ASSERT_TRUE(tick().ok());
  const double before = driver_->feedback(1).position;

  plant_.mute(1, true);
  const ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::no_reply);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(driver_->stale_mask(), 0b10U);
  EXPECT_EQ(driver_->feedback(1).position, before);
  EXPECT_EQ(driver_->counters().missing_replies, 1U);
  plant_.mute(1, false);

  (void)driver_->write();
  ASSERT_EQ(link_.device().send(odrive::encode_encoder_estimates(5, std::numeric_limits<float>::quiet_NaN(), 0.0F)),
            SendStatus::ok);
  sim_time_ += kMs;
  plant_.pump(sim_time_);
  EXPECT_TRUE(driver_->read_until(monotonic_now_ns() + 2 * kMs).ok());  // the real estimate still came
  EXPECT_EQ(driver_->counters().out_of_range, 1U);
  EXPECT_EQ(driver_->feedback(1).position, before);  // the NaN never reached the feedback
}

TEST_F(OdriveDriverTest, HeartbeatWithErrorWhileEnabledIsADriveFaultUntilTheDisable) {
  enable();
  ASSERT_TRUE(tick().ok());
  plant_.odrive(0).raise_error(odrive::kErrorWatchdogTimerExpired);
  sim_time_ += 10 * kMs;  // past the 5 ms heartbeat period
  ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.joint, 0);
  EXPECT_EQ(s.what(), "hip (joint 0, node 0): axis_error 0x01000000, axis state 1 (idle) while running");
  EXPECT_EQ(driver_->feedback(0).drive_error, odrive::kErrorWatchdogTimerExpired);
  EXPECT_EQ(driver_->axis_state(0), 1);
  EXPECT_GE(driver_->counters().drive_faults, 1U);
  EXPECT_EQ(driver_->stale_mask(), 0U);  // estimates keep streaming: the fault is not a missing reply
  // Reported on every read until the disable, heartbeat or not.
  s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.what(), "hip (joint 0, node 0): axis_error 0x01000000, axis state 1 (idle) while running");
  plant_.start();
  const ActuatorStatus d = driver_->disable(monotonic_now_ns() + 500 * kMs);
  plant_.stop();
  ASSERT_TRUE(d.ok()) << d.what();
  sim_time_ = monotonic_now_ns();  // the axes ran on real time meanwhile
  EXPECT_TRUE(tick().ok());  // idle with an error while disabled: counted, not a fault of a running joint
}

TEST_F(OdriveDriverTest, AnAxisLeavingClosedLoopWithoutAnErrorIsADriveFault) {
  enable();
  ASSERT_TRUE(tick().ok());
  // Node 5 reports idle, axis_error 0 (someone sent it Set_Axis_State(idle), or it rebooted).
  ASSERT_EQ(link_.device().send(odrive::encode_heartbeat(5, OdriveHeartbeat{0, 1, 0, 0})), SendStatus::ok);
  const ActuatorStatus s = tick();
  EXPECT_EQ(s.error, ActuatorError::drive_fault);
  EXPECT_EQ(s.joint, 1);
  EXPECT_EQ(s.what(), "knee (joint 1, node 5): axis_error 0x00000000, axis state 1 (idle) while running");
  EXPECT_EQ(driver_->counters().drive_faults, 1U);
}

TEST_F(OdriveDriverTest, AClosedLoopHeartbeatWithoutErrorIsNoFaultAndFloatsNeverSaturate) {
  enable();
  sim_time_ += 10 * kMs;  // a heartbeat (closed loop, no error) is due with this tick's estimate
  plant_.state(0) = {1e30, -1e30, 0.0};
  ASSERT_TRUE(tick().ok());
  EXPECT_EQ(driver_->axis_state(0), 8);
  EXPECT_EQ(driver_->counters().drive_faults, 0U);
  EXPECT_EQ(driver_->saturated_mask(), 0U);
  EXPECT_GT(driver_->feedback(0).position, 1e30);
}

TEST_F(OdriveDriverTest, FramesFromUnknownNodesOrCommandsAreWrongId) {
  link_.host().clear_filter();
  ASSERT_EQ(link_.device().send(odrive::encode_encoder_estimates(7, 0.0F, 0.0F)), SendStatus::ok);  // node 7
  ASSERT_EQ(link_.device().send(odrive::encode_set_input_torque(0, 1.0F)), SendStatus::ok);       // a command
  CanFrame short_hb = odrive::encode_heartbeat(0, {});
  short_hb.raw.len = 4;
  ASSERT_EQ(link_.device().send(short_hb), SendStatus::ok);
  (void)driver_->read_until(monotonic_now_ns());
  EXPECT_EQ(driver_->counters().wrong_id, 2U);
  EXPECT_EQ(driver_->counters().malformed, 1U);
}

TEST(OdriveDriverConfig, NodeIdOutOfRangeIsNamed) {
  sim::VirtualCanLink link;
  DriveGroupConfig c = odrive_config();
  c.joints[1].motor_id = 64;
  const Result<OdriveDrives> r = OdriveDrives::create(link.host(), c);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "joints[1] (knee).motor_id = 64: ODrive node id must be 0..63");
}

TEST_F(OdriveDriverTest, EstimatesStreamingDuringTheEnableAreNotDuplicates) {
  enable();
  const std::uint64_t during_enable = driver_->counters().replies;
  EXPECT_EQ(driver_->counters().duplicate_replies, 0U);
  // Several estimates per axis due in one read: all but one per axis are duplicates.
  (void)driver_->write();
  for (int i = 0; i < 3; ++i) {
    sim_time_ += kMs;
    plant_.pump(sim_time_);
  }
  (void)driver_->read_until(monotonic_now_ns() + 2 * kMs);
  const std::uint64_t in_read = driver_->counters().replies - during_enable;
  EXPECT_GE(in_read, 6U);
  EXPECT_EQ(driver_->counters().duplicate_replies, in_read - 2U);
  EXPECT_EQ(driver_->stale_mask(), 0U);
}

}  // namespace
}  // namespace sslbpinn::hal
