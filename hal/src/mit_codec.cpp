// SPDX-License-Identifier: Apache-2.0
// MIT-mode fixed-point packing of commands, replies and special frames.
#include "sslbpinn/hal/mit_codec.hpp"

#include <algorithm>
#include <cmath>

namespace sslbpinn::hal::mit {

namespace {

constexpr int full_scale(int bits) noexcept { return (1 << bits) - 1; }

// Clamps to [lo, hi], then to the integer range [0, max_int]; records what was clamped.
int pack_field(double x, double lo, double hi, int bits, int max_int, std::uint8_t field,
               EncodeResult& r) noexcept {
  if (x < lo) {
    x = lo;
    r.clamped = static_cast<std::uint8_t>(r.clamped | field);
  } else if (x > hi) {
    x = hi;
    r.clamped = static_cast<std::uint8_t>(r.clamped | field);
  }
  return std::clamp(to_uint(x, lo, hi, bits), 0, max_int);
}

std::uint8_t byte(int v) noexcept { return static_cast<std::uint8_t>(v & 0xFF); }

}  // namespace

std::string_view field_name(std::uint8_t field) noexcept {
  switch (field) {
    case kFieldP: return "p";
    case kFieldV: return "v";
    case kFieldKp: return "kp";
    case kFieldKd: return "kd";
    case kFieldT: return "t";
    default: return "?";
  }
}

int to_uint(double x, double lo, double hi, int bits) noexcept {
  const double max = static_cast<double>(full_scale(bits));
  const double u = (x - lo) * max / (hi - lo);
  // Held to [0, max] before the conversion: a NaN or out-of-range double to int is undefined.
  if (!(u >= 0.0)) return 0;
  if (u >= max) return full_scale(bits);
  return static_cast<int>(u);
}

double to_float(int u, double lo, double hi, int bits) noexcept {
  return static_cast<double>(u) * (hi - lo) / static_cast<double>(full_scale(bits)) + lo;
}

double quantum(double lo, double hi, int bits) noexcept {
  return (hi - lo) / static_cast<double>(full_scale(bits));
}

EncodeResult encode_command(canid_t motor_id, const MitCommand& cmd, const MitLimits& l,
                            CanFrame& out) noexcept {
  EncodeResult r;
  const auto check = [&r](double x, std::uint8_t field) {
    if (!std::isfinite(x)) r.not_finite = static_cast<std::uint8_t>(r.not_finite | field);
  };
  check(cmd.p, kFieldP);
  check(cmd.v, kFieldV);
  check(cmd.kp, kFieldKp);
  check(cmd.kd, kFieldKd);
  check(cmd.t, kFieldT);
  if (!r.ok()) return r;

  // max - 1 keeps a saturated command distinct from FF..FC/FD/FE.
  const int p = pack_field(cmd.p, l.p_min, l.p_max, kPositionBits, full_scale(kPositionBits) - 1, kFieldP, r);
  const int v = pack_field(cmd.v, l.v_min, l.v_max, kVelocityBits, full_scale(kVelocityBits) - 1, kFieldV, r);
  const int kp = pack_field(cmd.kp, l.kp_min, l.kp_max, kGainBits, full_scale(kGainBits) - 1, kFieldKp, r);
  const int kd = pack_field(cmd.kd, l.kd_min, l.kd_max, kGainBits, full_scale(kGainBits) - 1, kFieldKd, r);
  const int t = pack_field(cmd.t, l.t_min, l.t_max, kTorqueBits, full_scale(kTorqueBits) - 1, kFieldT, r);

  out = CanFrame{};
  out.raw.can_id = motor_id & CAN_SFF_MASK;
  out.raw.len = 8;
  out.raw.data[0] = byte(p >> 8);
  out.raw.data[1] = byte(p);
  out.raw.data[2] = byte(v >> 4);
  out.raw.data[3] = byte(((v & 0xF) << 4) | (kp >> 8));
  out.raw.data[4] = byte(kp);
  out.raw.data[5] = byte(kd >> 4);
  out.raw.data[6] = byte(((kd & 0xF) << 4) | (t >> 8));
  out.raw.data[7] = byte(t);
  return r;
}

Decoded<MitCommand> decode_command(const CanFrame& f, canid_t motor_id, const MitLimits& l) noexcept {
  Decoded<MitCommand> d;
  if (!f.is_classic_data()) {
    d.error = DecodeError::wrong_format;
  } else if (f.id() != (motor_id & CAN_SFF_MASK)) {
    d.error = DecodeError::wrong_id;
  } else if (f.raw.len != 8) {
    d.error = DecodeError::wrong_dlc;
  } else {
    const std::uint8_t* b = f.raw.data;
    const int p = (b[0] << 8) | b[1];
    const int v = (b[2] << 4) | (b[3] >> 4);
    const int kp = ((b[3] & 0xF) << 8) | b[4];
    const int kd = (b[5] << 4) | (b[6] >> 4);
    const int t = ((b[6] & 0xF) << 8) | b[7];
    d.value.p = to_float(p, l.p_min, l.p_max, kPositionBits);
    d.value.v = to_float(v, l.v_min, l.v_max, kVelocityBits);
    d.value.kp = to_float(kp, l.kp_min, l.kp_max, kGainBits);
    d.value.kd = to_float(kd, l.kd_min, l.kd_max, kGainBits);
    d.value.t = to_float(t, l.t_min, l.t_max, kTorqueBits);
  }
  return d;
}

std::string_view to_string(Special s) noexcept {
  switch (s) {
    case Special::none: return "none";
    case Special::enter_motor_mode: return "enter_motor_mode";
    case Special::exit_motor_mode: return "exit_motor_mode";
    case Special::set_zero: return "set_zero";
  }
  return "?";
}

CanFrame make_special(canid_t motor_id, Special s) noexcept {
  CanFrame f;
  f.raw.can_id = motor_id & CAN_SFF_MASK;
  f.raw.len = 8;
  std::fill_n(f.raw.data, 7, std::uint8_t{0xFF});
  switch (s) {
    case Special::enter_motor_mode: f.raw.data[7] = 0xFC; break;
    case Special::exit_motor_mode: f.raw.data[7] = 0xFD; break;
    case Special::set_zero: f.raw.data[7] = 0xFE; break;
    case Special::none: f.raw.len = 0; break;  // precondition violated: an empty frame is harmless
  }
  return f;
}

Special special_of(const CanFrame& f) noexcept {
  if (!f.is_classic_data() || f.raw.len != 8) return Special::none;
  for (int i = 0; i < 7; ++i) {
    if (f.raw.data[i] != 0xFF) return Special::none;
  }
  switch (f.raw.data[7]) {
    case 0xFC: return Special::enter_motor_mode;
    case 0xFD: return Special::exit_motor_mode;
    case 0xFE: return Special::set_zero;
    default: return Special::none;
  }
}

CanFrame encode_reply(canid_t host_id, const MitReply& reply, const MitLimits& l, bool dlc8) noexcept {
  const auto pack = [](double x, double lo, double hi, int bits) {
    if (!(x >= lo)) x = lo;  // also maps NaN to lo: a drive never reports NaN
    if (x > hi) x = hi;
    return std::clamp(to_uint(x, lo, hi, bits), 0, full_scale(bits));
  };
  const int p = pack(reply.p, l.p_min, l.p_max, kPositionBits);
  const int v = pack(reply.v, l.v_min, l.v_max, kVelocityBits);
  const int t = pack(reply.t, l.t_min, l.t_max, kTorqueBits);
  CanFrame f;
  f.raw.can_id = host_id & CAN_SFF_MASK;
  f.raw.len = dlc8 ? 8 : 6;
  f.raw.data[0] = reply.motor_id;
  f.raw.data[1] = byte(p >> 8);
  f.raw.data[2] = byte(p);
  f.raw.data[3] = byte(v >> 4);
  f.raw.data[4] = byte(((v & 0xF) << 4) | (t >> 8));
  f.raw.data[5] = byte(t);
  if (dlc8) {
    f.raw.data[6] = reply.temperature_raw;
    f.raw.data[7] = reply.error_code;
  }
  return f;
}

Decoded<MitReply> decode_reply(const CanFrame& f, canid_t host_id, std::uint8_t motor_id,
                               const MitLimits& l) noexcept {
  Decoded<MitReply> d;
  if (!f.is_classic_data()) {
    d.error = DecodeError::wrong_format;
  } else if (f.id() != (host_id & CAN_SFF_MASK)) {
    d.error = DecodeError::wrong_id;
  } else if (f.raw.len != 6 && f.raw.len != 8) {
    d.error = DecodeError::wrong_dlc;
  } else if (f.raw.data[0] != motor_id) {
    d.error = DecodeError::other_motor;
  } else {
    const std::uint8_t* b = f.raw.data;
    const int p = (b[1] << 8) | b[2];
    const int v = (b[3] << 4) | (b[4] >> 4);
    const int t = ((b[4] & 0xF) << 8) | b[5];
    d.value.motor_id = b[0];
    d.value.p = to_float(p, l.p_min, l.p_max, kPositionBits);
    d.value.v = to_float(v, l.v_min, l.v_max, kVelocityBits);
    d.value.t = to_float(t, l.t_min, l.t_max, kTorqueBits);
    d.value.p_saturated = p == 0 || p == full_scale(kPositionBits);
    d.value.v_saturated = v == 0 || v == full_scale(kVelocityBits);
    if (f.raw.len == 8) {
      d.value.has_status = true;
      d.value.temperature_raw = b[6];
      d.value.error_code = b[7];
    }
  }
  return d;
}

}  // namespace sslbpinn::hal::mit
