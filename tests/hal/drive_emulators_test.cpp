// SPDX-License-Identifier: Apache-2.0
// MIT motor and ODrive axis emulators: replies, modes, zeroing, watchdogs, state machine, cyclic messages.
#include <gtest/gtest.h>

#include <array>
#include <numbers>

#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"
#include "sslbpinn/sim_hal/odrive_axis_emulator.hpp"

namespace sslbpinn::sim {
namespace {

using hal::CanFrame;
namespace mit = hal::mit;
namespace od = hal::odrive;
const hal::MitLimits& L = hal::kAk80_9Limits;
const double qp = mit::quantum(L.p_min, L.p_max, 16);
const double qt = mit::quantum(L.t_min, L.t_max, 12);
constexpr std::int64_t kMs = 1'000'000;

CanFrame command(std::uint8_t id, hal::MitCommand c) {
  CanFrame f;
  EXPECT_TRUE(mit::encode_command(id, c, L, f).ok());
  return f;
}

TEST(MitMotorEmulator, AnswersEveryFrameOnceWithTheStateBeforeIt) {
  MitMotorEmulator m({3, 0, L, 25, true});
  CanFrame reply;
  EXPECT_FALSE(m.on_frame(command(4, {}), {}, reply));  // another motor's frame
  const MotorState s{1.0, -2.0, 0.5};
  ASSERT_TRUE(m.on_frame(mit::make_special(3, mit::Special::enter_motor_mode), s, reply));
  EXPECT_TRUE(m.motor_mode());
  const hal::Decoded<hal::MitReply> r = mit::decode_reply(reply, 0, 3, L);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value.p, 1.0, qp);
  EXPECT_NEAR(r.value.t, 0.5, qt);
  EXPECT_TRUE(r.value.has_status);
  EXPECT_EQ(reply.raw.len, 8);

  // Command: the reply reports the state as it was, the torque law uses the new command.
  ASSERT_TRUE(m.on_frame(command(3, {0.0, 0.0, 10.0, 0.0, 1.0}), s, reply));
  EXPECT_NEAR(mit::decode_reply(reply, 0, 3, L).value.p, 1.0, qp);
  // tau = kp (p_des - p) + t_ff = 10 * (0 - 1) + 1 = -9 (kp quantised: 81.9 -> 81 -> 9.89..)
  const double kp = mit::to_float(mit::to_uint(10.0, 0.0, 500.0, 12), 0.0, 500.0, 12);
  EXPECT_NEAR(m.torque(s), kp * (m.command().p - 1.0) + m.command().t, 1e-12);
  EXPECT_NEAR(m.torque(s), -9.0, 0.15);
  // Saturates at the torque range.
  EXPECT_DOUBLE_EQ(m.torque({-10.0, 0.0, 0.0}), 18.0);
  // Malformed frame: ignored, no reply.
  CanFrame short_frame = command(3, {});
  short_frame.raw.len = 6;
  EXPECT_FALSE(m.on_frame(short_frame, s, reply));
  EXPECT_EQ(m.frames_ignored(), 1U);
  EXPECT_EQ(m.frames_received(), 2U);
}

TEST(MitMotorEmulator, CommandsOutsideMotorModeAreAnsweredButNotApplied) {
  MitMotorEmulator m({1, 0, L, 25, false});
  CanFrame reply;
  ASSERT_TRUE(m.on_frame(command(1, {0.0, 0.0, 0.0, 0.0, 5.0}), {}, reply));
  EXPECT_EQ(reply.raw.len, 6);
  EXPECT_EQ(m.torque({}), 0.0);
  ASSERT_TRUE(m.on_frame(mit::make_special(1, mit::Special::enter_motor_mode), {}, reply));
  EXPECT_EQ(m.torque({}), 0.0);  // entering starts from a zero command
  ASSERT_TRUE(m.on_frame(command(1, {0.0, 0.0, 0.0, 0.0, 5.0}), {}, reply));
  EXPECT_NEAR(m.torque({}), 5.0, qt);
  ASSERT_TRUE(m.on_frame(mit::make_special(1, mit::Special::exit_motor_mode), {}, reply));
  EXPECT_FALSE(m.motor_mode());
  EXPECT_EQ(m.torque({}), 0.0);
}

TEST(MitMotorEmulator, SetZeroReportsOldPositionThenMeasuresFromTheNewZero) {
  MitMotorEmulator m({1, 0, L, 25, false});
  CanFrame reply;
  ASSERT_TRUE(m.on_frame(mit::make_special(1, mit::Special::set_zero), {2.0, 0.0, 0.0}, reply));
  EXPECT_NEAR(mit::decode_reply(reply, 0, 1, L).value.p, 2.0, qp);
  EXPECT_DOUBLE_EQ(m.zero_offset(), 2.0);
  ASSERT_TRUE(m.on_frame(command(1, {}), {2.5, 0.0, 0.0}, reply));
  EXPECT_NEAR(mit::decode_reply(reply, 0, 1, L).value.p, 0.5, qp);
}

TEST(MitMotorEmulator, WatchdogZeroesTheCommandAfterTimeoutCycles) {
  MitMotorEmulator m({1, 0, L, 3, false});
  CanFrame reply;
  ASSERT_TRUE(m.on_frame(mit::make_special(1, mit::Special::enter_motor_mode), {}, reply));
  ASSERT_TRUE(m.on_frame(command(1, {0.0, 0.0, 0.0, 0.0, 4.0}), {}, reply));
  for (int i = 0; i < 3; ++i) m.step();
  EXPECT_FALSE(m.watchdog_expired());  // timeout > CAN_TIMEOUT, as in the firmware
  EXPECT_NEAR(m.torque({}), 4.0, qt);
  m.step();
  EXPECT_TRUE(m.watchdog_expired());
  EXPECT_EQ(m.torque({}), 0.0);
  EXPECT_TRUE(m.motor_mode());
  ASSERT_TRUE(m.on_frame(command(1, {0.0, 0.0, 0.0, 0.0, 2.0}), {}, reply));
  EXPECT_FALSE(m.watchdog_expired());
  EXPECT_NEAR(m.torque({}), 2.0, qt);
}

TEST(OdriveAxisEmulator, StateMachineEstopAndClearErrors) {
  OdriveAxisEmulator a({2, 100 * kMs, kMs, 0, 5.0});
  std::array<CanFrame, 2> out{};
  EXPECT_EQ(a.axis_state(), 1);
  (void)a.on_frame(od::encode_set_controller_mode(2, 1, 1), 0, {}, out);
  (void)a.on_frame(od::encode_set_axis_state(2, 8), 0, {}, out);
  EXPECT_EQ(a.axis_state(), 8);
  (void)a.on_frame(od::encode_set_input_torque(2, 7.0F), 0, {}, out);
  EXPECT_DOUBLE_EQ(a.torque(), 5.0);  // clamped to the torque limit
  (void)a.on_frame(od::encode_set_input_torque(3, 1.0F), 0, {}, out);  // other node: ignored
  EXPECT_EQ(a.input_torque(), 7.0F);
  (void)a.on_frame(od::encode_estop(2), 0, {}, out);
  EXPECT_EQ(a.axis_state(), 1);
  EXPECT_EQ(a.axis_error(), od::kErrorEstopRequested);
  EXPECT_EQ(a.torque(), 0.0);
  (void)a.on_frame(od::encode_set_axis_state(2, 8), 0, {}, out);
  EXPECT_EQ(a.axis_state(), 1);  // refused while the error is pending
  (void)a.on_frame(od::encode_clear_errors(2), 0, {}, out);
  EXPECT_EQ(a.axis_error(), 0U);
  (void)a.on_frame(od::encode_set_axis_state(2, 8), 0, {}, out);
  EXPECT_EQ(a.axis_state(), 8);
  (void)a.on_frame(od::encode_set_controller_mode(2, 3, 1), 0, {}, out);  // position control: not modelled
  EXPECT_EQ(a.torque(), 0.0);
}

TEST(OdriveAxisEmulator, CyclicHeartbeatAndEncoderEstimatesWithoutBursts) {
  OdriveAxisEmulator a({1, 100 * kMs, 10 * kMs, 0, 5.0});
  std::array<CanFrame, 2> out{};
  const MotorState s{std::numbers::pi, -2.0 * std::numbers::pi, 0.0};  // 0.5 rev, -1 rev/s
  ASSERT_EQ(a.poll(1000 * kMs, s, out), 2U);  // first poll: both
  const hal::Decoded<hal::OdriveHeartbeat> hb = od::decode_heartbeat(out[0], 1);
  ASSERT_TRUE(hb.ok());
  EXPECT_EQ(hb.value.axis_state, 1);
  const hal::Decoded<hal::OdriveEncoderEstimates> e = od::decode_encoder_estimates(out[1], 1);
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e.value.position_rad, std::numbers::pi, 1e-6);
  EXPECT_NEAR(e.value.velocity_rad_s, -2.0 * std::numbers::pi, 1e-6);
  EXPECT_EQ(a.poll(1005 * kMs, s, out), 0U);
  EXPECT_EQ(a.poll(1010 * kMs, s, out), 1U);  // encoder only
  EXPECT_EQ(out[0].id(), od::make_id(1, od::kGetEncoderEstimates));
  EXPECT_EQ(a.poll(1500 * kMs, s, out), 2U);  // 490 ms late: one of each, not a burst
  EXPECT_EQ(a.poll(1501 * kMs, s, out), 0U);
  // RTR request answered directly.
  ASSERT_EQ(a.on_frame(od::encode_get_encoder_estimates_request(1), 1502 * kMs, s, out), 1U);
  EXPECT_EQ(out[0].id(), od::make_id(1, od::kGetEncoderEstimates));
}

TEST(OdriveAxisEmulator, WatchdogDropsToIdleWhenFramesStop) {
  OdriveAxisEmulator a({0, 100 * kMs, kMs, 5 * kMs, 5.0});
  std::array<CanFrame, 2> out{};
  (void)a.poll(0, {}, out);
  (void)a.on_frame(od::encode_set_axis_state(0, 8), kMs, {}, out);
  (void)a.on_frame(od::encode_set_input_torque(0, 1.0F), 4 * kMs, {}, out);
  (void)a.poll(9 * kMs, {}, out);
  EXPECT_EQ(a.axis_state(), 8);  // fed 5 ms ago, not more
  (void)a.poll(10 * kMs, {}, out);
  EXPECT_EQ(a.axis_state(), 1);
  EXPECT_EQ(a.axis_error(), od::kErrorWatchdogTimerExpired);
}

}  // namespace
}  // namespace sslbpinn::sim
