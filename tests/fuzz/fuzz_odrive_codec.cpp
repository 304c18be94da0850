// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the ODrive CAN Simple codec (hal/src/odrive_codec.cpp).
//
// Properties:
//   - every decoder classifies any frame in the documented order (format, command ID, node,
//     DLC, finiteness) and accepts only what it should;
//   - an accepted encoder estimate or torque is finite, whatever the 8 bytes were (NaN and
//     infinities are refused as not_finite), and positions/velocities are turns * 2 pi exactly;
//   - every encoder round-trips bit for bit through its decoder, for every node id 0..63;
//   - the little-endian helpers are inverse to each other.
#include <fuzzer/FuzzedDataProvider.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "fuzz_check.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"

namespace hal = sslbpinn::hal;
namespace od = sslbpinn::hal::odrive;

namespace {

hal::CanFrame consume_frame(FuzzedDataProvider& in, std::uint32_t node) {
  hal::CanFrame f;
  if (in.ConsumeBool()) {
    f.raw.can_id = in.ConsumeIntegral<canid_t>();
  } else {  // an ODrive-shaped ID: the node (or a neighbour) and one of the commands
    const std::uint32_t n = in.ConsumeBool() ? node : in.ConsumeIntegralInRange<std::uint32_t>(0, od::kMaxNodeId);
    f.raw.can_id = od::make_id(n, in.ConsumeIntegralInRange<std::uint32_t>(0, 0x1F));
    if (in.ConsumeIntegralInRange<int>(0, 7) == 0) f.raw.can_id |= CAN_RTR_FLAG;
  }
  f.raw.len = in.ConsumeBool() ? in.ConsumeIntegral<std::uint8_t>() : in.ConsumeIntegralInRange<std::uint8_t>(0, 8);
  f.fd = in.ConsumeIntegralInRange<int>(0, 7) == 0;
  const std::vector<std::uint8_t> data = in.ConsumeBytes<std::uint8_t>(sizeof f.raw.data);
  std::copy(data.begin(), data.end(), f.raw.data);
  return f;
}

hal::DecodeError expected_error(const hal::CanFrame& f, std::uint32_t node, std::uint32_t cmd, std::uint8_t len) {
  if (!f.is_classic_data()) return hal::DecodeError::wrong_format;
  if ((f.id() & 0x1FU) != cmd || f.id() > CAN_SFF_MASK) return hal::DecodeError::wrong_id;
  if (((f.id() >> 5U) & 0x3FU) != node) return hal::DecodeError::other_motor;
  if (f.raw.len != len) return hal::DecodeError::wrong_dlc;
  return hal::DecodeError::none;
}

template <class T>
void check_error(const hal::Decoded<T>& d, hal::DecodeError expected, const char* what) {
  FUZZ_CHECK(d.error == expected, "%s: %s, expected %s", what, hal::to_string(d.error).data(),
             hal::to_string(expected).data());
}

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

void check_decoders(const hal::CanFrame& f, std::uint32_t node) {
  using hal::DecodeError;
  const auto hb = od::decode_heartbeat(f, node);
  check_error(hb, expected_error(f, node, od::kHeartbeat, 8), "decode_heartbeat");
  if (hb.ok())
    FUZZ_CHECK(hb.value.axis_error == od::get_u32_le(f.raw.data) && hb.value.axis_state == f.raw.data[4] &&
                   hb.value.procedure_result == f.raw.data[5] && hb.value.trajectory_done == f.raw.data[6],
               "heartbeat fields differ from the frame");

  const auto est = od::decode_encoder_estimates(f, node);
  DecodeError e = expected_error(f, node, od::kGetEncoderEstimates, 8);
  const float pos = od::get_f32_le(f.raw.data), vel = od::get_f32_le(f.raw.data + 4);
  if (e == DecodeError::none && !(std::isfinite(pos) && std::isfinite(vel))) e = DecodeError::not_finite;
  check_error(est, e, "decode_encoder_estimates");
  if (est.ok()) {
    FUZZ_CHECK(std::isfinite(est.value.position_rad) && std::isfinite(est.value.velocity_rad_s),
               "encoder estimate not finite: %g %g", est.value.position_rad, est.value.velocity_rad_s);
    FUZZ_CHECK(est.value.position_rad == static_cast<double>(pos) * od::kRadPerRev &&
                   est.value.velocity_rad_s == static_cast<double>(vel) * od::kRadPerRev,
               "encoder estimate %.17g %.17g from %.9g %.9g turns", est.value.position_rad, est.value.velocity_rad_s,
               static_cast<double>(pos), static_cast<double>(vel));
  }

  const auto torque = od::decode_set_input_torque(f, node);
  e = expected_error(f, node, od::kSetInputTorque, 4);
  if (e == DecodeError::none && !std::isfinite(pos)) e = DecodeError::not_finite;
  check_error(torque, e, "decode_set_input_torque");
  if (torque.ok()) FUZZ_CHECK(std::isfinite(torque.value) && same_bits(torque.value, pos), "torque %g", torque.value);

  const auto state = od::decode_set_axis_state(f, node);
  check_error(state, expected_error(f, node, od::kSetAxisState, 4), "decode_set_axis_state");
  if (state.ok()) FUZZ_CHECK(state.value == od::get_u32_le(f.raw.data), "axis state %u", state.value);

  const auto mode = od::decode_set_controller_mode(f, node);
  check_error(mode, expected_error(f, node, od::kSetControllerMode, 8), "decode_set_controller_mode");
  if (mode.ok())
    FUZZ_CHECK(mode.value.control_mode == od::get_u32_le(f.raw.data) &&
                   mode.value.input_mode == od::get_u32_le(f.raw.data + 4),
               "controller mode %u %u", mode.value.control_mode, mode.value.input_mode);
}

void check_round_trips(FuzzedDataProvider& in, std::uint32_t node) {
  const std::uint32_t a = in.ConsumeIntegral<std::uint32_t>(), b = in.ConsumeIntegral<std::uint32_t>();
  const float x = std::bit_cast<float>(a), y = std::bit_cast<float>(b);

  std::uint8_t buf[4];
  od::put_u32_le(buf, a);
  FUZZ_CHECK(od::get_u32_le(buf) == a && buf[0] == (a & 0xFFU) && buf[3] == (a >> 24U), "u32 %08X", a);
  od::put_f32_le(buf, x);
  FUZZ_CHECK(same_bits(od::get_f32_le(buf), x), "f32 %08X", a);

  const auto state = od::decode_set_axis_state(od::encode_set_axis_state(node, a), node);
  FUZZ_CHECK(state.ok() && state.value == a, "set_axis_state %u", a);
  const auto mode = od::decode_set_controller_mode(od::encode_set_controller_mode(node, a, b), node);
  FUZZ_CHECK(mode.ok() && mode.value.control_mode == a && mode.value.input_mode == b, "set_controller_mode");
  const auto torque = od::decode_set_input_torque(od::encode_set_input_torque(node, x), node);
  if (std::isfinite(x)) {
    FUZZ_CHECK(torque.ok() && same_bits(torque.value, x), "set_input_torque %08X", a);
  } else {
    FUZZ_CHECK(torque.error == hal::DecodeError::not_finite, "non-finite torque %08X accepted", a);
  }
  const auto est = od::decode_encoder_estimates(od::encode_encoder_estimates(node, x, y), node);
  if (std::isfinite(x) && std::isfinite(y)) {
    FUZZ_CHECK(est.ok() && est.value.position_rad == static_cast<double>(x) * od::kRadPerRev &&
                   est.value.velocity_rad_s == static_cast<double>(y) * od::kRadPerRev,
               "encoder estimates %08X %08X", a, b);
  } else {
    FUZZ_CHECK(est.error == hal::DecodeError::not_finite, "non-finite estimate %08X %08X accepted", a, b);
  }
  hal::OdriveHeartbeat hb;
  hb.axis_error = a;
  hb.axis_state = static_cast<std::uint8_t>(b);
  hb.procedure_result = static_cast<std::uint8_t>(b >> 8U);
  hb.trajectory_done = static_cast<std::uint8_t>(b >> 16U);
  const auto hb2 = od::decode_heartbeat(od::encode_heartbeat(node, hb), node);
  FUZZ_CHECK(hb2.ok() && hb2.value.axis_error == hb.axis_error && hb2.value.axis_state == hb.axis_state &&
                 hb2.value.procedure_result == hb.procedure_result && hb2.value.trajectory_done == hb.trajectory_done,
             "heartbeat round trip");
  // Commands to another node are never taken for this one's.
  const std::uint32_t other = (node + 1U + in.ConsumeIntegralInRange<std::uint32_t>(0, od::kMaxNodeId - 1)) & od::kMaxNodeId;
  FUZZ_CHECK(od::decode_set_axis_state(od::encode_set_axis_state(other, a), node).error ==
                 hal::DecodeError::other_motor,
             "node %u accepted a frame for node %u", node, other);
  // The request is a remote frame, which no decoder accepts as data.
  FUZZ_CHECK(od::decode_encoder_estimates(od::encode_get_encoder_estimates_request(node), node).error ==
                 hal::DecodeError::wrong_format,
             "the estimates request decoded as estimates");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const std::uint32_t node = in.ConsumeIntegralInRange<std::uint32_t>(0, od::kMaxNodeId);
  check_round_trips(in, node);
  check_decoders(consume_frame(in, node), node);
  return 0;
}
