// SPDX-License-Identifier: Apache-2.0
// encode_stop_frames: the frames a crash handler sends on a bus are the ones CanArm itself sends
// there for zero torque (write() while disabled) and for the disable, byte for byte and in the same
// order, per protocol, on a bus that mixes them, and per bus.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/stop_frames.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace sslbpinn::hal {
namespace {

// What CanArm puts on bus `bus` for one write() of a disabled arm, then for disable().
std::vector<CanFrame> arm_stop_frames(const CanArmConfig& c, std::size_t bus) {
  std::vector<std::unique_ptr<sim::VirtualCanLink>> links;
  std::vector<CanBus*> buses;
  for (std::size_t b = 0; b < c.bus_count; ++b) {
    links.push_back(std::make_unique<sim::VirtualCanLink>());
    buses.push_back(&links.back()->host());
  }
  Result<CanArm> a = CanArm::create(buses, c);
  EXPECT_TRUE(a.ok()) << (a.ok() ? "" : a.error().message);
  if (!a.ok()) return {};
  CanArm& arm = a.value();
  const std::vector<double> tau(c.joint_count, 5.0);  // not sent: the arm is not enabled
  (void)arm.command_torque(tau);
  (void)arm.write();
  (void)arm.disable(monotonic_now_ns());  // nobody confirms; the frames went out
  std::vector<CanFrame> out;
  std::array<ReceivedFrame, 32> rx{};
  const std::size_t n = links[bus]->device().receive(rx);
  for (std::size_t i = 0; i < n; ++i) out.push_back(rx[i].frame);
  return out;
}

void expect_same(const StopFrames& s, const std::vector<CanFrame>& expected) {
  ASSERT_EQ(s.count, expected.size());
  for (std::size_t i = 0; i < s.count; ++i) EXPECT_TRUE(s.frames[i] == expected[i]) << "frame " << i;
}

CanArmJoint joint(std::size_t bus, MotorProtocol p, std::uint32_t id, const MitLimits& limits = kAk80_9Limits) {
  CanArmJoint j;
  j.bus = bus;
  j.protocol = p;
  j.mapping = JointMapping{id, 1.0, 1.0, 0.0, 10.0, limits};
  return j;
}

TEST(StopFrames, MitZeroTorqueWithEachJointsLimitsThenExitMotorMode) {
  CanArmConfig c;
  c.joint_count = 3;
  c.joints[0] = joint(0, MotorProtocol::mit, 1);
  c.joints[1] = joint(0, MotorProtocol::mit, 7, kAk70_10Limits);
  c.joints[1].mapping = JointMapping{7, -1.0, 2.0, 0.3, 10.0, kAk70_10Limits};
  c.joints[2] = joint(0, MotorProtocol::mit, 9, MitLimits{-4.0, 4.0, -30.0, 30.0, -6.0, 10.0, 0.0, 500.0, 0.0, 5.0});
  const StopFrames s = encode_stop_frames(c, 0);
  ASSERT_EQ(s.count, 6U);
  expect_same(s, arm_stop_frames(c, 0));
  for (std::size_t j = 0; j < 3; ++j) {
    const JointMapping& m = c.joints[j].mapping;
    const auto d = mit::decode_command(s.frames[j], m.motor_id, m.mit_limits);
    ASSERT_TRUE(d.ok()) << j;
    EXPECT_NEAR(d.value.t, 0.0, mit::quantum(m.mit_limits.t_min, m.mit_limits.t_max, mit::kTorqueBits)) << j;
    EXPECT_EQ(d.value.kp, 0.0);
    EXPECT_EQ(d.value.kd, 0.0);
    EXPECT_EQ(mit::special_of(s.frames[3 + j]), mit::Special::exit_motor_mode) << j;
    EXPECT_EQ(s.frames[3 + j].id(), m.motor_id);
  }
  // The asymmetric torque range puts zero elsewhere in the 12 bits than the symmetric ones do.
  EXPECT_FALSE(s.frames[2].raw.data[6] == s.frames[0].raw.data[6] && s.frames[2].raw.data[7] == s.frames[0].raw.data[7]);
}

TEST(StopFrames, OdriveZeroInputTorqueThenIdle) {
  CanArmConfig c;
  c.joint_count = 2;
  c.joints[0] = joint(0, MotorProtocol::odrive, 0);
  c.joints[1] = joint(0, MotorProtocol::odrive, 5);
  const StopFrames s = encode_stop_frames(c, 0);
  ASSERT_EQ(s.count, 4U);
  expect_same(s, arm_stop_frames(c, 0));
  for (std::size_t j = 0; j < 2; ++j) {
    const std::uint32_t node = c.joints[j].mapping.motor_id;
    const auto t = odrive::decode_set_input_torque(s.frames[j], node);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t.value, 0.0F);
    const auto st = odrive::decode_set_axis_state(s.frames[2 + j], node);
    ASSERT_TRUE(st.ok());
    EXPECT_EQ(st.value, odrive::kAxisStateIdle);
  }
  EXPECT_EQ(s.view().size(), 4U);
}

// Bus 0: MIT 1, ODrive node 3, MIT 2 (joints 0..2); bus 1: ODrive node 0 (joint 3). Each bus gets
// its own joints' frames, MIT group first there as the arm sends them.
TEST(StopFrames, EachBusGetsItsOwnJointsInTheArmsOrder) {
  CanArmConfig c;
  c.joint_count = 4;
  c.bus_count = 2;
  c.joints[0] = joint(0, MotorProtocol::mit, 1);
  c.joints[1] = joint(0, MotorProtocol::odrive, 3);
  c.joints[2] = joint(0, MotorProtocol::mit, 2);
  c.joints[3] = joint(1, MotorProtocol::odrive, 0);
  ASSERT_EQ(CanArm::validate(c), "");
  const StopFrames s0 = encode_stop_frames(c, 0);
  ASSERT_EQ(s0.count, 6U);
  expect_same(s0, arm_stop_frames(c, 0));
  EXPECT_EQ(s0.frames[2], odrive::encode_set_input_torque(3, 0.0F));
  EXPECT_EQ(s0.frames[3], mit::make_special(1, mit::Special::exit_motor_mode));
  EXPECT_EQ(s0.frames[5], odrive::encode_set_axis_state(3, odrive::kAxisStateIdle));
  const StopFrames s1 = encode_stop_frames(c, 1);
  ASSERT_EQ(s1.count, 2U);
  expect_same(s1, arm_stop_frames(c, 1));
  EXPECT_EQ(s1.frames[0], odrive::encode_set_input_torque(0, 0.0F));
  EXPECT_EQ(encode_stop_frames(c, 2).count, 0U);
}

}  // namespace
}  // namespace sslbpinn::hal
