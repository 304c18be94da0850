// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the MIT-mode codec (hal/src/mit_codec.cpp).
//
// Properties, for the presets and for any range a drive can be flashed with (finite, |x| <= 1e6,
// at least 1e-3 wide, accepted by validate_mit_limits):
//   - decoding any frame classifies it in the documented order (format, ID, DLC, motor) and an
//     accepted frame yields finite values inside [min, max] (to rounding);
//   - encode_command rejects exactly the NaN/inf fields and then leaves the frame untouched,
//     flags exactly the fields outside [min, max] as clamped, never produces a special frame, and
//     decodes back to the clamped command within one quantisation step;
//   - encode_reply -> decode_reply round-trips the same way (NaN reads back as min), with the
//     status bytes passed through on DLC 8;
//   - special_of recognises exactly FF x 7 followed by FC, FD or FE.
#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "fuzz_check.hpp"
#include "sslbpinn/hal/mit_codec.hpp"

namespace hal = sslbpinn::hal;
namespace mit = sslbpinn::hal::mit;

namespace {

struct Range {
  double lo, hi;
  int bits;
  const char* name;
};

hal::MitLimits consume_limits(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 2)) {
    case 0: return hal::kAk80_9Limits;
    case 1: return hal::kAk70_10Limits;
    default: break;
  }
  const auto range = [&in](double& lo, double& hi) {
    lo = in.ConsumeFloatingPointInRange<double>(-1e6, 1e6);
    hi = lo + in.ConsumeFloatingPointInRange<double>(1e-3, 2e6);
  };
  hal::MitLimits l{};
  range(l.p_min, l.p_max);
  range(l.v_min, l.v_max);
  range(l.t_min, l.t_max);
  range(l.kp_min, l.kp_max);
  range(l.kd_min, l.kd_max);
  // Ranges the configuration would refuse are not ranges a drive runs with.
  return hal::validate_mit_limits(l).empty() ? l : hal::kAk80_9Limits;
}

// Any double (NaN and infinities included), one inside the range, or one at or just past an end.
double consume_value(FuzzedDataProvider& in, double lo, double hi) {
  switch (in.ConsumeIntegralInRange<int>(0, 2)) {
    case 0: return std::bit_cast<double>(in.ConsumeIntegral<std::uint64_t>());
    case 1: return lo + in.ConsumeProbability<double>() * (hi - lo);
    default: {
      const double edges[] = {lo, hi, std::nextafter(lo, -INFINITY), std::nextafter(hi, INFINITY),
                              lo - (hi - lo), hi + (hi - lo)};
      return edges[in.ConsumeIntegralInRange<std::size_t>(0, std::size(edges) - 1)];
    }
  }
}

hal::CanFrame consume_frame(FuzzedDataProvider& in) {
  hal::CanFrame f;
  f.raw.can_id = in.ConsumeIntegral<canid_t>();
  // Mostly small ids, so that matching ones are common.
  if (in.ConsumeBool()) f.raw.can_id &= 0x7FFU;
  f.raw.len = in.ConsumeBool() ? in.ConsumeIntegral<std::uint8_t>() : in.ConsumeIntegralInRange<std::uint8_t>(0, 8);
  f.raw.flags = in.ConsumeIntegral<std::uint8_t>();
  f.fd = in.ConsumeIntegralInRange<int>(0, 7) == 0;
  const std::vector<std::uint8_t> data = in.ConsumeBytes<std::uint8_t>(sizeof f.raw.data);
  std::copy(data.begin(), data.end(), f.raw.data);
  return f;
}

// Rounding allowance of to_float for values of the range's magnitude.
double slack(const Range& r) { return 16.0 * DBL_EPSILON * std::max({std::fabs(r.lo), std::fabs(r.hi), r.hi - r.lo}); }

void check_in_range(double x, const Range& r) {
  const double e = slack(r);
  FUZZ_CHECK(std::isfinite(x) && x >= r.lo - e && x <= r.hi + e, "%s = %.17g outside [%.17g, %.17g]", r.name, x,
             r.lo, r.hi);
}

// `decoded` is within one quantisation step below `expected` (the codec truncates).
void check_round_trip(double expected, double decoded, const Range& r) {
  const double q = mit::quantum(r.lo, r.hi, r.bits);
  const double e = slack(r);
  const double d = expected - decoded;
  FUZZ_CHECK(d >= -e && d <= q + e, "%s: encoded %.17g, decoded %.17g (step %.17g, range [%.17g, %.17g])", r.name,
             expected, decoded, q, r.lo, r.hi);
}

std::array<Range, 5> command_ranges(const hal::MitLimits& l) {
  return {{{l.p_min, l.p_max, mit::kPositionBits, "p"},
           {l.v_min, l.v_max, mit::kVelocityBits, "v"},
           {l.kp_min, l.kp_max, mit::kGainBits, "kp"},
           {l.kd_min, l.kd_max, mit::kGainBits, "kd"},
           {l.t_min, l.t_max, mit::kTorqueBits, "t"}}};
}

bool is_special(const hal::CanFrame& f) {
  if (!f.is_classic_data() || f.raw.len != 8) return false;
  for (int i = 0; i < 7; ++i)
    if (f.raw.data[i] != 0xFF) return false;
  return f.raw.data[7] >= 0xFC && f.raw.data[7] <= 0xFE;
}

void check_decode_command(const hal::CanFrame& f, canid_t motor_id, const hal::MitLimits& l) {
  const hal::Decoded<hal::MitCommand> d = mit::decode_command(f, motor_id, l);
  hal::DecodeError expected = hal::DecodeError::none;
  if (!f.is_classic_data()) expected = hal::DecodeError::wrong_format;
  else if (f.id() != (motor_id & CAN_SFF_MASK)) expected = hal::DecodeError::wrong_id;
  else if (f.raw.len != 8) expected = hal::DecodeError::wrong_dlc;
  FUZZ_CHECK(d.error == expected, "decode_command: %s, expected %s", hal::to_string(d.error).data(),
             hal::to_string(expected).data());
  if (!d.ok()) return;
  const std::array<Range, 5> r = command_ranges(l);
  const double values[] = {d.value.p, d.value.v, d.value.kp, d.value.kd, d.value.t};
  for (std::size_t i = 0; i < r.size(); ++i) check_in_range(values[i], r[i]);
}

void check_decode_reply(const hal::CanFrame& f, canid_t host_id, std::uint8_t motor_id, const hal::MitLimits& l) {
  const hal::Decoded<hal::MitReply> d = mit::decode_reply(f, host_id, motor_id, l);
  hal::DecodeError expected = hal::DecodeError::none;
  if (!f.is_classic_data()) expected = hal::DecodeError::wrong_format;
  else if (f.id() != (host_id & CAN_SFF_MASK)) expected = hal::DecodeError::wrong_id;
  else if (f.raw.len != 6 && f.raw.len != 8) expected = hal::DecodeError::wrong_dlc;
  else if (f.raw.data[0] != motor_id) expected = hal::DecodeError::other_motor;
  FUZZ_CHECK(d.error == expected, "decode_reply: %s, expected %s", hal::to_string(d.error).data(),
             hal::to_string(expected).data());
  if (!d.ok()) return;
  FUZZ_CHECK(d.value.motor_id == motor_id, "reply motor id %u, expected %u", d.value.motor_id, motor_id);
  check_in_range(d.value.p, {l.p_min, l.p_max, mit::kPositionBits, "reply p"});
  check_in_range(d.value.v, {l.v_min, l.v_max, mit::kVelocityBits, "reply v"});
  check_in_range(d.value.t, {l.t_min, l.t_max, mit::kTorqueBits, "reply t"});
  FUZZ_CHECK(d.value.has_status == (f.raw.len == 8), "has_status %d with DLC %u", d.value.has_status, f.raw.len);
  if (d.value.has_status)
    FUZZ_CHECK(d.value.temperature_raw == f.raw.data[6] && d.value.error_code == f.raw.data[7],
               "status bytes %02X %02X, frame has %02X %02X", d.value.temperature_raw, d.value.error_code,
               f.raw.data[6], f.raw.data[7]);
}

void check_encode_command(canid_t motor_id, const hal::MitCommand& cmd, const hal::MitLimits& l) {
  const std::array<Range, 5> r = command_ranges(l);
  const double x[] = {cmd.p, cmd.v, cmd.kp, cmd.kd, cmd.t};
  const std::uint8_t fields[] = {mit::kFieldP, mit::kFieldV, mit::kFieldKp, mit::kFieldKd, mit::kFieldT};
  std::uint8_t not_finite = 0, outside = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!std::isfinite(x[i])) not_finite = static_cast<std::uint8_t>(not_finite | fields[i]);
    else if (x[i] < r[i].lo || x[i] > r[i].hi) outside = static_cast<std::uint8_t>(outside | fields[i]);
  }
  hal::CanFrame out = hal::CanFrame::classic(0x5A5, {1, 2, 3});
  const hal::CanFrame before = out;
  const mit::EncodeResult res = mit::encode_command(motor_id, cmd, l, out);
  FUZZ_CHECK(res.not_finite == not_finite, "not_finite mask %02X, expected %02X", res.not_finite, not_finite);
  if (not_finite != 0) {
    FUZZ_CHECK(!res.ok() && out == before, "a rejected command wrote the frame");
    return;
  }
  FUZZ_CHECK(res.ok() && res.clamped == outside, "clamped mask %02X, expected %02X", res.clamped, outside);
  FUZZ_CHECK(out.raw.can_id == (motor_id & CAN_SFF_MASK) && out.raw.len == 8 && out.is_classic_data(),
             "command frame id %X len %u", out.raw.can_id, out.raw.len);
  FUZZ_CHECK(mit::special_of(out) == mit::Special::none, "a command encoded as special frame %s",
             mit::to_string(mit::special_of(out)).data());
  const hal::Decoded<hal::MitCommand> d = mit::decode_command(out, motor_id, l);
  FUZZ_CHECK(d.ok(), "own command frame not decoded: %s", hal::to_string(d.error).data());
  const double back[] = {d.value.p, d.value.v, d.value.kp, d.value.kd, d.value.t};
  for (std::size_t i = 0; i < r.size(); ++i) check_round_trip(std::clamp(x[i], r[i].lo, r[i].hi), back[i], r[i]);
}

void check_reply_round_trip(canid_t host_id, const hal::MitReply& reply, const hal::MitLimits& l, bool dlc8) {
  const hal::CanFrame f = mit::encode_reply(host_id, reply, l, dlc8);
  FUZZ_CHECK(f.is_classic_data() && f.raw.len == (dlc8 ? 8 : 6), "reply frame len %u", f.raw.len);
  const hal::Decoded<hal::MitReply> d = mit::decode_reply(f, host_id, reply.motor_id, l);
  FUZZ_CHECK(d.ok(), "own reply frame not decoded: %s", hal::to_string(d.error).data());
  const auto expected = [](double x, const Range& r) { return std::isnan(x) ? r.lo : std::clamp(x, r.lo, r.hi); };
  const Range rp{l.p_min, l.p_max, mit::kPositionBits, "reply p"};
  const Range rv{l.v_min, l.v_max, mit::kVelocityBits, "reply v"};
  const Range rt{l.t_min, l.t_max, mit::kTorqueBits, "reply t"};
  check_round_trip(expected(reply.p, rp), d.value.p, rp);
  check_round_trip(expected(reply.v, rv), d.value.v, rv);
  check_round_trip(expected(reply.t, rt), d.value.t, rt);
  FUZZ_CHECK(d.value.has_status == dlc8, "has_status %d, dlc8 %d", d.value.has_status, dlc8);
  if (dlc8)
    FUZZ_CHECK(d.value.temperature_raw == reply.temperature_raw && d.value.error_code == reply.error_code,
               "status bytes not passed through");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const hal::MitLimits l = consume_limits(in);
  const canid_t motor_id = in.ConsumeBool() ? in.ConsumeIntegralInRange<canid_t>(1, 8) : in.ConsumeIntegral<canid_t>();
  const canid_t host_id = in.ConsumeBool() ? 0 : in.ConsumeIntegral<canid_t>();

  hal::MitCommand cmd;
  cmd.p = consume_value(in, l.p_min, l.p_max);
  cmd.v = consume_value(in, l.v_min, l.v_max);
  cmd.kp = consume_value(in, l.kp_min, l.kp_max);
  cmd.kd = consume_value(in, l.kd_min, l.kd_max);
  cmd.t = consume_value(in, l.t_min, l.t_max);
  check_encode_command(motor_id, cmd, l);

  hal::MitReply reply;
  reply.motor_id = static_cast<std::uint8_t>(motor_id);
  reply.p = consume_value(in, l.p_min, l.p_max);
  reply.v = consume_value(in, l.v_min, l.v_max);
  reply.t = consume_value(in, l.t_min, l.t_max);
  reply.temperature_raw = in.ConsumeIntegral<std::uint8_t>();
  reply.error_code = in.ConsumeIntegral<std::uint8_t>();
  check_reply_round_trip(host_id, reply, l, in.ConsumeBool());

  // Whatever is left is a frame off the bus.
  const hal::CanFrame f = consume_frame(in);
  check_decode_command(f, motor_id, l);
  check_decode_reply(f, host_id, static_cast<std::uint8_t>(motor_id), l);
  FUZZ_CHECK((mit::special_of(f) != mit::Special::none) == is_special(f), "special_of(%02X...%02X, len %u) = %s",
             f.raw.data[0], f.raw.data[7], f.raw.len, mit::to_string(mit::special_of(f)).data());
  return 0;
}
