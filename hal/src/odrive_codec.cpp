// SPDX-License-Identifier: Apache-2.0
// ODrive CAN Simple 0.6 frame encoding and decoding (little-endian u32/f32 fields).
#include "sslbpinn/hal/odrive_codec.hpp"

#include <bit>
#include <cmath>

namespace sslbpinn::hal::odrive {

void put_u32_le(std::uint8_t* dst, std::uint32_t v) noexcept {
  for (unsigned i = 0; i < 4; ++i) dst[i] = static_cast<std::uint8_t>((v >> (8U * i)) & 0xFFU);
}

void put_f32_le(std::uint8_t* dst, float v) noexcept { put_u32_le(dst, std::bit_cast<std::uint32_t>(v)); }

std::uint32_t get_u32_le(const std::uint8_t* src) noexcept {
  std::uint32_t v = 0;
  for (unsigned i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(src[i]) << (8U * i);
  return v;
}

float get_f32_le(const std::uint8_t* src) noexcept { return std::bit_cast<float>(get_u32_le(src)); }

std::string_view axis_state_name(std::uint32_t state) noexcept {
  switch (state) {
    case 0: return "undefined";
    case 1: return "idle";
    case 2: return "startup sequence";
    case 3: return "full calibration sequence";
    case 4: return "motor calibration";
    case 6: return "encoder index search";
    case 7: return "encoder offset calibration";
    case 8: return "closed loop";
    case 9: return "lockin spin";
    case 10: return "encoder dir find";
    case 11: return "homing";
    case 12: return "encoder hall polarity calibration";
    case 13: return "encoder hall phase calibration";
    default: return "unknown";
  }
}

namespace {

CanFrame frame(std::uint32_t node, std::uint32_t cmd, std::uint8_t len) noexcept {
  CanFrame f;
  f.raw.can_id = make_id(node, cmd);
  f.raw.len = len;
  return f;
}

// The common checks of every decoder, in the documented order.
DecodeError check(const CanFrame& f, std::uint32_t node, std::uint32_t cmd, std::uint8_t len) noexcept {
  if (!f.is_classic_data()) return DecodeError::wrong_format;
  if (cmd_of(f.id()) != cmd || f.id() > CAN_SFF_MASK) return DecodeError::wrong_id;
  if (node_of(f.id()) != node) return DecodeError::other_motor;
  if (f.raw.len != len) return DecodeError::wrong_dlc;
  return DecodeError::none;
}

}  // namespace

CanFrame encode_estop(std::uint32_t node_id) noexcept { return frame(node_id, kEstop, 0); }

CanFrame encode_set_axis_state(std::uint32_t node_id, std::uint32_t state) noexcept {
  CanFrame f = frame(node_id, kSetAxisState, 4);
  put_u32_le(f.raw.data, state);
  return f;
}

CanFrame encode_set_controller_mode(std::uint32_t node_id, std::uint32_t control_mode,
                                    std::uint32_t input_mode) noexcept {
  CanFrame f = frame(node_id, kSetControllerMode, 8);
  put_u32_le(f.raw.data, control_mode);
  put_u32_le(f.raw.data + 4, input_mode);
  return f;
}

CanFrame encode_set_input_torque(std::uint32_t node_id, float torque_nm) noexcept {
  CanFrame f = frame(node_id, kSetInputTorque, 4);
  put_f32_le(f.raw.data, torque_nm);
  return f;
}

CanFrame encode_clear_errors(std::uint32_t node_id) noexcept { return frame(node_id, kClearErrors, 1); }

CanFrame encode_get_encoder_estimates_request(std::uint32_t node_id) noexcept {
  CanFrame f = frame(node_id, kGetEncoderEstimates, 8);
  f.raw.can_id |= CAN_RTR_FLAG;
  return f;
}

CanFrame encode_heartbeat(std::uint32_t node_id, const OdriveHeartbeat& hb) noexcept {
  CanFrame f = frame(node_id, kHeartbeat, 8);
  put_u32_le(f.raw.data, hb.axis_error);
  f.raw.data[4] = hb.axis_state;
  f.raw.data[5] = hb.procedure_result;
  f.raw.data[6] = hb.trajectory_done;
  return f;
}

CanFrame encode_encoder_estimates(std::uint32_t node_id, float pos_rev, float vel_rev_s) noexcept {
  CanFrame f = frame(node_id, kGetEncoderEstimates, 8);
  put_f32_le(f.raw.data, pos_rev);
  put_f32_le(f.raw.data + 4, vel_rev_s);
  return f;
}

Decoded<OdriveHeartbeat> decode_heartbeat(const CanFrame& f, std::uint32_t node_id) noexcept {
  Decoded<OdriveHeartbeat> d;
  d.error = check(f, node_id, kHeartbeat, 8);
  if (d.ok()) {
    d.value.axis_error = get_u32_le(f.raw.data);
    d.value.axis_state = f.raw.data[4];
    d.value.procedure_result = f.raw.data[5];
    d.value.trajectory_done = f.raw.data[6];
  }
  return d;
}

Decoded<OdriveEncoderEstimates> decode_encoder_estimates(const CanFrame& f, std::uint32_t node_id) noexcept {
  Decoded<OdriveEncoderEstimates> d;
  d.error = check(f, node_id, kGetEncoderEstimates, 8);
  if (!d.ok()) return d;
  const float pos = get_f32_le(f.raw.data);
  const float vel = get_f32_le(f.raw.data + 4);
  if (!std::isfinite(pos) || !std::isfinite(vel)) {
    d.error = DecodeError::not_finite;
    return d;
  }
  d.value.position_rad = static_cast<double>(pos) * kRadPerRev;
  d.value.velocity_rad_s = static_cast<double>(vel) * kRadPerRev;
  return d;
}

Decoded<std::uint32_t> decode_set_axis_state(const CanFrame& f, std::uint32_t node_id) noexcept {
  Decoded<std::uint32_t> d;
  d.error = check(f, node_id, kSetAxisState, 4);
  if (d.ok()) d.value = get_u32_le(f.raw.data);
  return d;
}

Decoded<OdriveControllerMode> decode_set_controller_mode(const CanFrame& f, std::uint32_t node_id) noexcept {
  Decoded<OdriveControllerMode> d;
  d.error = check(f, node_id, kSetControllerMode, 8);
  if (d.ok()) {
    d.value.control_mode = get_u32_le(f.raw.data);
    d.value.input_mode = get_u32_le(f.raw.data + 4);
  }
  return d;
}

Decoded<float> decode_set_input_torque(const CanFrame& f, std::uint32_t node_id) noexcept {
  Decoded<float> d;
  d.error = check(f, node_id, kSetInputTorque, 4);
  if (!d.ok()) return d;
  d.value = get_f32_le(f.raw.data);
  if (!std::isfinite(d.value)) d.error = DecodeError::not_finite;
  return d;
}

}  // namespace sslbpinn::hal::odrive
