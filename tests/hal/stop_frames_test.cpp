// encode_stop_frames: the frames a crash handler sends are the ones MotorDriver itself sends for
// zero torque (write() while disabled) and for the disable, byte for byte, per protocol.
#include <gtest/gtest.h>

#include <vector>

#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/motor_driver.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/stop_frames.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace sslbpinn::hal {
namespace {

// What MotorDriver puts on the bus for one write() of a disabled driver, then for disable().
std::vector<CanFrame> driver_stop_frames(const MotorDriverConfig& c) {
  sim::VirtualCanLink link;
  Result<MotorDriver> d = MotorDriver::create(link.host(), c);
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  if (!d.ok()) return {};
  MotorDriver& driver = d.value();
  const std::vector<double> tau(c.joint_count, 5.0);  // not sent: the driver is not enabled
  (void)driver.command_torque(tau);
  (void)driver.write();
  (void)driver.disable(monotonic_now_ns());  // nobody confirms; the frames went out
  std::vector<CanFrame> out;
  std::array<ReceivedFrame, 32> rx{};
  const std::size_t n = link.device().receive(rx);
  for (std::size_t i = 0; i < n; ++i) out.push_back(rx[i].frame);
  return out;
}

TEST(StopFrames, MitZeroTorqueWithEachJointsLimitsThenExitMotorMode) {
  MotorDriverConfig c;
  c.protocol = MotorProtocol::mit;
  c.joint_count = 3;
  c.mit_host_id = 0;
  c.joints[0] = JointMapping{1, 1.0, 1.0, 0.0, 10.0, kAk80_9Limits};
  c.joints[1] = JointMapping{7, -1.0, 2.0, 0.3, 10.0, kAk70_10Limits};
  c.joints[2] = JointMapping{9, 1.0, 1.0, 0.0, 10.0, MitLimits{-4.0, 4.0, -30.0, 30.0, -6.0, 10.0, 0.0, 500.0, 0.0, 5.0}};
  const StopFrames s = encode_stop_frames(c);
  ASSERT_EQ(s.count, 6U);
  const std::vector<CanFrame> expected = driver_stop_frames(c);
  ASSERT_EQ(expected.size(), 6U);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_TRUE(s.frames[i] == expected[i]) << "frame " << i;
  for (std::size_t j = 0; j < 3; ++j) {
    const auto d = mit::decode_command(s.frames[j], c.joints[j].motor_id, c.joints[j].mit_limits);
    ASSERT_TRUE(d.ok()) << j;
    const MitLimits& L = c.joints[j].mit_limits;
    EXPECT_NEAR(d.value.t, 0.0, mit::quantum(L.t_min, L.t_max, mit::kTorqueBits)) << j;
    EXPECT_EQ(d.value.kp, 0.0);
    EXPECT_EQ(d.value.kd, 0.0);
    EXPECT_EQ(mit::special_of(s.frames[3 + j]), mit::Special::exit_motor_mode) << j;
    EXPECT_EQ(s.frames[3 + j].id(), c.joints[j].motor_id);
  }
  // The asymmetric torque range puts zero elsewhere in the 12 bits than the symmetric ones do.
  EXPECT_FALSE(s.frames[2].raw.data[6] == s.frames[0].raw.data[6] && s.frames[2].raw.data[7] == s.frames[0].raw.data[7]);
}

TEST(StopFrames, OdriveZeroInputTorqueThenIdle) {
  MotorDriverConfig c;
  c.protocol = MotorProtocol::odrive;
  c.joint_count = 2;
  c.joints[0].motor_id = 0;
  c.joints[1].motor_id = 5;
  const StopFrames s = encode_stop_frames(c);
  ASSERT_EQ(s.count, 4U);
  const std::vector<CanFrame> expected = driver_stop_frames(c);
  ASSERT_EQ(expected.size(), 4U);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(s.frames[i] == expected[i]) << "frame " << i;
  for (std::size_t j = 0; j < 2; ++j) {
    const std::uint32_t node = c.joints[j].motor_id;
    const auto t = odrive::decode_set_input_torque(s.frames[j], node);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t.value, 0.0F);
    const auto st = odrive::decode_set_axis_state(s.frames[2 + j], node);
    ASSERT_TRUE(st.ok());
    EXPECT_EQ(st.value, odrive::kAxisStateIdle);
  }
  EXPECT_EQ(s.view().size(), 4U);
}

}  // namespace
}  // namespace sslbpinn::hal
