// SPDX-License-Identifier: Apache-2.0
// ODrive CAN Simple 0.6 codec: hand-derived IDs and little-endian bytes, decoding and rejects.
#include "sslbpinn/hal/odrive_codec.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <numbers>
#include <vector>

namespace sslbpinn::hal {
namespace {

std::vector<std::uint8_t> payload(const CanFrame& f) { return {f.raw.data, f.raw.data + f.raw.len}; }
using V = std::vector<std::uint8_t>;

TEST(OdriveCodec, IdsAreNodeShiftedFiveOrCommand) {
  // node 3, cmd 0x00E: 3 << 5 = 0x060, | 0x0E = 0x06E
  EXPECT_EQ(odrive::make_id(3, odrive::kSetInputTorque), 0x06EU);
  // node 63 heartbeat: 63 << 5 = 0x7E0 | 0x001 = 0x7E1 (largest standard ID used)
  EXPECT_EQ(odrive::make_id(63, odrive::kHeartbeat), 0x7E1U);
  EXPECT_EQ(odrive::node_of(0x06E), 3U);
  EXPECT_EQ(odrive::cmd_of(0x06E), 0x0EU);
}

TEST(OdriveCodec, SetInputTorqueGoldenBytes) {
  // 1.0f = 0x3F800000 -> little-endian 00 00 80 3F
  CanFrame f = odrive::encode_set_input_torque(3, 1.0F);
  EXPECT_EQ(f.raw.can_id, 0x06EU);
  EXPECT_EQ(payload(f), (V{0x00, 0x00, 0x80, 0x3F}));
  // -2.5f: sign 1, 2.5 = 1.25 * 2^1 -> exponent 127 + 1 = 0x80, mantissa .25 = 0x200000
  // -> 1 10000000 0100...0 = 0xC0200000 -> 00 00 20 C0
  f = odrive::encode_set_input_torque(3, -2.5F);
  EXPECT_EQ(payload(f), (V{0x00, 0x00, 0x20, 0xC0}));
  const Decoded<float> d = odrive::decode_set_input_torque(f, 3);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value, -2.5F);
}

TEST(OdriveCodec, AxisStateModeEstopClearErrorsGoldenBytes) {
  // node 1 Set_Axis_State: 1 << 5 | 0x07 = 0x027; 8 -> 08 00 00 00 (u32 LE)
  CanFrame f = odrive::encode_set_axis_state(1, odrive::kAxisStateClosedLoop);
  EXPECT_EQ(f.raw.can_id, 0x027U);
  EXPECT_EQ(payload(f), (V{0x08, 0x00, 0x00, 0x00}));
  f = odrive::encode_set_axis_state(1, odrive::kAxisStateIdle);
  EXPECT_EQ(payload(f), (V{0x01, 0x00, 0x00, 0x00}));
  // node 2 Set_Controller_Mode: 2 << 5 | 0x0B = 0x04B; (1, 1) -> 01 00 00 00 01 00 00 00
  f = odrive::encode_set_controller_mode(2, 1, 1);
  EXPECT_EQ(f.raw.can_id, 0x04BU);
  EXPECT_EQ(payload(f), (V{0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00}));
  // node 2 Estop: 0x040 | 0x002 = 0x042, no payload
  f = odrive::encode_estop(2);
  EXPECT_EQ(f.raw.can_id, 0x042U);
  EXPECT_EQ(f.raw.len, 0);
  // node 2 Clear_Errors: 0x040 | 0x018 = 0x058, identify byte 00
  f = odrive::encode_clear_errors(2);
  EXPECT_EQ(f.raw.can_id, 0x058U);
  EXPECT_EQ(payload(f), (V{0x00}));
  // node 2 Get_Encoder_Estimates request: 0x040 | 0x009 = 0x049 with the RTR flag
  f = odrive::encode_get_encoder_estimates_request(2);
  EXPECT_EQ(f.raw.can_id, 0x049U | CAN_RTR_FLAG);
}

TEST(OdriveCodec, HeartbeatGoldenDecode) {
  // node 3 heartbeat: 0x060 | 0x001 = 0x061; axis_error = 0x02000000 (ESTOP_REQUESTED) LE = 00 00 00 02,
  // axis_state = 08 @4, procedure_result 00, trajectory_done 01
  const CanFrame f = CanFrame::classic(0x061, {0x00, 0x00, 0x00, 0x02, 0x08, 0x00, 0x01, 0x00});
  const Decoded<OdriveHeartbeat> d = odrive::decode_heartbeat(f, 3);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value.axis_error, odrive::kErrorEstopRequested);
  EXPECT_EQ(d.value.axis_state, 8);
  EXPECT_EQ(d.value.trajectory_done, 1);
  EXPECT_EQ(odrive::encode_heartbeat(3, d.value), f);
}

TEST(OdriveCodec, EncoderEstimatesGoldenDecodeInRadians) {
  // node 3: 0x060 | 0x009 = 0x069; pos 0.5f = 0x3F000000 -> 00 00 00 3F; vel -1.0f = 0xBF800000 -> 00 00 80 BF
  // 0.5 rev = pi rad, -1 rev/s = -2 pi rad/s
  const CanFrame f = CanFrame::classic(0x069, {0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x80, 0xBF});
  const Decoded<OdriveEncoderEstimates> d = odrive::decode_encoder_estimates(f, 3);
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(d.value.position_rad, std::numbers::pi);
  EXPECT_DOUBLE_EQ(d.value.velocity_rad_s, -2.0 * std::numbers::pi);
  EXPECT_EQ(odrive::encode_encoder_estimates(3, 0.5F, -1.0F), f);
}

TEST(OdriveCodec, RoundTripsOfEveryCommand) {
  for (std::uint32_t node : {0U, 1U, 17U, 63U}) {
    const Decoded<std::uint32_t> s = odrive::decode_set_axis_state(odrive::encode_set_axis_state(node, 8), node);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s.value, 8U);
    const Decoded<OdriveControllerMode> m =
        odrive::decode_set_controller_mode(odrive::encode_set_controller_mode(node, 1, 1), node);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(m.value.control_mode, 1U);
    EXPECT_EQ(m.value.input_mode, 1U);
    for (float t = -40.0F; t <= 40.0F; t += 0.37F) {
      const Decoded<float> d = odrive::decode_set_input_torque(odrive::encode_set_input_torque(node, t), node);
      ASSERT_TRUE(d.ok());
      EXPECT_EQ(std::bit_cast<std::uint32_t>(d.value), std::bit_cast<std::uint32_t>(t));
    }
  }
}

TEST(OdriveCodec, AxisStateNamesOfFirmware06) {
  EXPECT_EQ(odrive::axis_state_name(odrive::kAxisStateIdle), "idle");
  EXPECT_EQ(odrive::axis_state_name(odrive::kAxisStateClosedLoop), "closed loop");
  EXPECT_EQ(odrive::axis_state_name(4), "motor calibration");
  EXPECT_EQ(odrive::axis_state_name(5), "unknown");  // not used by 0.6
  EXPECT_EQ(odrive::axis_state_name(13), "encoder hall phase calibration");
  EXPECT_EQ(odrive::axis_state_name(14), "unknown");
}

TEST(OdriveCodec, MalformedFramesAreRejectedWithTheirReason) {
  const CanFrame good = odrive::encode_encoder_estimates(3, 0.25F, 0.0F);
  ASSERT_TRUE(odrive::decode_encoder_estimates(good, 3).ok());
  EXPECT_EQ(odrive::decode_encoder_estimates(good, 4).error, DecodeError::other_motor);
  EXPECT_EQ(odrive::decode_heartbeat(good, 3).error, DecodeError::wrong_id);
  CanFrame short_frame = good;
  short_frame.raw.len = 7;
  EXPECT_EQ(odrive::decode_encoder_estimates(short_frame, 3).error, DecodeError::wrong_dlc);
  CanFrame rtr = good;
  rtr.raw.can_id |= CAN_RTR_FLAG;
  EXPECT_EQ(odrive::decode_encoder_estimates(rtr, 3).error, DecodeError::wrong_format);
  CanFrame ext = good;
  ext.raw.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(odrive::decode_encoder_estimates(ext, 3).error, DecodeError::wrong_format);

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(odrive::decode_encoder_estimates(odrive::encode_encoder_estimates(3, nan, 0.0F), 3).error,
            DecodeError::not_finite);
  EXPECT_EQ(odrive::decode_encoder_estimates(odrive::encode_encoder_estimates(3, 0.0F, -inf), 3).error,
            DecodeError::not_finite);
  EXPECT_EQ(odrive::decode_set_input_torque(odrive::encode_set_input_torque(3, inf), 3).error,
            DecodeError::not_finite);

  CanFrame hb = odrive::encode_heartbeat(3, {});
  hb.raw.len = 5;
  EXPECT_EQ(odrive::decode_heartbeat(hb, 3).error, DecodeError::wrong_dlc);
  CanFrame axis = odrive::encode_set_axis_state(3, 8);
  axis.raw.len = 8;
  EXPECT_EQ(odrive::decode_set_axis_state(axis, 3).error, DecodeError::wrong_dlc);
}

}  // namespace
}  // namespace sslbpinn::hal
