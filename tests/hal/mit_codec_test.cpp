// SPDX-License-Identifier: Apache-2.0
// MIT-mode codec: hand-derived golden bytes, full-range round trips and every malformed input.
#include "sslbpinn/hal/mit_codec.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

namespace sslbpinn::hal {
namespace {

using Bytes = std::array<std::uint8_t, 8>;

Bytes bytes_of(const CanFrame& f) {
  Bytes b{};
  std::copy_n(f.raw.data, 8, b.begin());
  return b;
}

CanFrame encode(canid_t id, MitCommand c, const MitLimits& l = kAk80_9Limits) {
  CanFrame f;
  const mit::EncodeResult r = mit::encode_command(id, c, l, f);
  EXPECT_TRUE(r.ok());
  return f;
}

// All golden vectors below use AK80-9 ranges unless stated: P +-12.5, V +-50, T +-18, Kp 0..500,
// Kd 0..5, and to_uint(x) = (int)((x - lo) * (2^bits - 1) / (hi - lo)), truncating.

TEST(MitCodec, ZeroCommandGoldenBytes) {
  // p = 0:  (0 + 12.5) * 65535 / 25 = 32767.5 -> 32767 = 0x7FFF
  // v = 0:  (0 + 50) * 4095 / 100   = 2047.5  -> 2047  = 0x7FF
  // kp = 0, kd = 0 -> 0x000
  // t = 0:  (0 + 18) * 4095 / 36    = 2047.5  -> 2047  = 0x7FF
  // b0 = 7F, b1 = FF, b2 = v[11:4] = 7F, b3 = v[3:0]<<4 | kp[11:8] = F0, b4 = kp[7:0] = 00,
  // b5 = kd[11:4] = 00, b6 = kd[3:0]<<4 | t[11:8] = 07, b7 = t[7:0] = FF
  const CanFrame f = encode(1, {0.0, 0.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(f.raw.can_id, 1U);
  EXPECT_EQ(f.raw.len, 8);
  EXPECT_FALSE(f.fd);
  EXPECT_EQ(bytes_of(f), (Bytes{0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF}));
}

TEST(MitCodec, MixedCommandGoldenBytes) {
  // p = 1.0:   13.5 * 65535 / 25 = 35388.9 -> 35388 = 0x8A3C
  // v = -2.0:  48 * 4095 / 100   = 1965.6  -> 1965  = 0x7AD
  // kp = 10:   10 * 4095 / 500   = 81.9    -> 81    = 0x051
  // kd = 0.5:  0.5 * 4095 / 5    = 409.5   -> 409   = 0x199
  // t = 3.0:   21 * 4095 / 36    = 2388.75 -> 2388  = 0x954
  // b0 = 8A, b1 = 3C, b2 = 7A, b3 = D<<4 | 0 = D0, b4 = 51, b5 = 19, b6 = 9<<4 | 9 = 99, b7 = 54
  const CanFrame f = encode(0x12, {1.0, -2.0, 10.0, 0.5, 3.0});
  EXPECT_EQ(f.raw.can_id, 0x12U);
  EXPECT_EQ(bytes_of(f), (Bytes{0x8A, 0x3C, 0x7A, 0xD0, 0x51, 0x19, 0x99, 0x54}));
}

TEST(MitCodec, MinimumTorqueGoldenBytes) {
  // t = -18 = t_min: 0 * 4095 / 36 = 0 -> 0x000; other fields as in the zero command.
  const CanFrame f = encode(3, {0.0, 0.0, 0.0, 0.0, -18.0});
  EXPECT_EQ(bytes_of(f), (Bytes{0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x00, 0x00}));
}

TEST(MitCodec, Ak70_10TorqueGoldenBytes) {
  // AK70-10: T +-25. t = 5: (5 + 25) * 4095 / 50 = 2457 exactly = 0x999 -> b6 = 09, b7 = 99.
  const CanFrame f = encode(3, {0.0, 0.0, 0.0, 0.0, 5.0}, kAk70_10Limits);
  EXPECT_EQ(bytes_of(f), (Bytes{0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x09, 0x99}));
}

TEST(MitCodec, SaturatedCommandIsClampedToMaxMinusOne) {
  // Every field above max clamps to max, whose integer 2^bits - 1 is then held at 2^bits - 2:
  // p = 0xFFFE, v = kp = kd = t = 0xFFE.
  // b0 = FF, b1 = FE, b2 = FF, b3 = E<<4 | F = EF, b4 = FE, b5 = FF, b6 = E<<4 | F = EF, b7 = FE
  CanFrame f;
  const mit::EncodeResult r = mit::encode_command(1, {100.0, 100.0, 1000.0, 10.0, 100.0}, kAk80_9Limits, f);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.clamped, mit::kFieldP | mit::kFieldV | mit::kFieldKp | mit::kFieldKd | mit::kFieldT);
  const Bytes saturated{0xFF, 0xFE, 0xFF, 0xEF, 0xFE, 0xFF, 0xEF, 0xFE};
  EXPECT_EQ(bytes_of(f), saturated);
  EXPECT_EQ(mit::special_of(f), mit::Special::none);

  // Exactly at max is not "clamped" but still lands on max - 1, so the bytes are the same.
  const mit::EncodeResult at_max = mit::encode_command(1, {12.5, 50.0, 500.0, 5.0, 18.0}, kAk80_9Limits, f);
  EXPECT_EQ(at_max.clamped, 0);
  EXPECT_EQ(bytes_of(f), saturated);

  // Below min clamps to min: every integer 0.
  const mit::EncodeResult low = mit::encode_command(1, {-100.0, -100.0, -1.0, -1.0, -100.0}, kAk80_9Limits, f);
  EXPECT_EQ(low.clamped, mit::kFieldP | mit::kFieldV | mit::kFieldKp | mit::kFieldKd | mit::kFieldT);
  EXPECT_EQ(bytes_of(f), (Bytes{0, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(MitCodec, NonFiniteFieldsAreRejectedAndFrameUntouched) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CanFrame f = CanFrame::classic(0x55, {1, 2, 3});
  const CanFrame before = f;
  mit::EncodeResult r = mit::encode_command(1, {nan, 0.0, 0.0, 0.0, inf}, kAk80_9Limits, f);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.not_finite, mit::kFieldP | mit::kFieldT);
  EXPECT_EQ(f, before);
  r = mit::encode_command(1, {0.0, -inf, 0.0, nan, 0.0}, kAk80_9Limits, f);
  EXPECT_EQ(r.not_finite, mit::kFieldV | mit::kFieldKd);
  EXPECT_EQ(mit::field_name(mit::kFieldKd), "kd");
}

TEST(MitCodec, SpecialFramesGoldenBytes) {
  const CanFrame enter = mit::make_special(7, mit::Special::enter_motor_mode);
  const CanFrame exit = mit::make_special(7, mit::Special::exit_motor_mode);
  const CanFrame zero = mit::make_special(7, mit::Special::set_zero);
  EXPECT_EQ(enter.raw.can_id, 7U);
  EXPECT_EQ(enter.raw.len, 8);
  EXPECT_EQ(bytes_of(enter), (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC}));
  EXPECT_EQ(bytes_of(exit), (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFD}));
  EXPECT_EQ(bytes_of(zero), (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFE}));
  EXPECT_EQ(mit::special_of(enter), mit::Special::enter_motor_mode);
  EXPECT_EQ(mit::special_of(exit), mit::Special::exit_motor_mode);
  EXPECT_EQ(mit::special_of(zero), mit::Special::set_zero);
  // FF..FF is not one of them, nor is a 7-byte prefix.
  EXPECT_EQ(mit::special_of(CanFrame::classic(7, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF})),
            mit::Special::none);
  EXPECT_EQ(mit::special_of(CanFrame::classic(7, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC})), mit::Special::none);
}

TEST(MitCodec, ReplyDlc6GoldenDecode) {
  // b0 = 02 (motor), p = A000 = 40960, v = b3<<4 | b4>>4 = 3E<<4 | 8 = 0x3E8 = 1000,
  // t = (b4 & F)<<8 | b5 = 0xC00 = 3072.
  // p = 40960 * 25 / 65535 - 12.5 = 3.1252384
  // v = 1000 * 100 / 4095 - 50    = -25.5799756
  // t = 3072 * 36 / 4095 - 18     = 9.0065934
  const CanFrame f = CanFrame::classic(0, {0x02, 0xA0, 0x00, 0x3E, 0x8C, 0x00});
  const Decoded<MitReply> d = mit::decode_reply(f, 0, 2, kAk80_9Limits);
  ASSERT_TRUE(d.ok()) << to_string(d.error);
  EXPECT_EQ(d.value.motor_id, 2);
  EXPECT_NEAR(d.value.p, 3.1252384, 1e-6);
  EXPECT_NEAR(d.value.v, -25.5799756, 1e-6);
  EXPECT_NEAR(d.value.t, 9.0065934, 1e-6);
  EXPECT_FALSE(d.value.has_status);
}

TEST(MitCodec, ReplyDlc8GoldenDecode) {
  // Same fields, plus b6 = temperature byte 0x50, b7 = error code 0x03.
  // p = 0x0000 -> -12.5, v = 0xFFF -> +50, t = 0xFFF -> +18 (full-scale reply integers are legal).
  const CanFrame f = CanFrame::classic(0, {0x02, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0x50, 0x03});
  const Decoded<MitReply> d = mit::decode_reply(f, 0, 2, kAk80_9Limits);
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(d.value.p, -12.5);
  EXPECT_DOUBLE_EQ(d.value.v, 50.0);
  EXPECT_DOUBLE_EQ(d.value.t, 18.0);
  EXPECT_TRUE(d.value.has_status);
  EXPECT_EQ(d.value.temperature_raw, 0x50);
  EXPECT_EQ(d.value.error_code, 0x03);
}

TEST(MitCodec, ReplyEncodeGoldenBytes) {
  // p = v = t = 0 -> 0x7FFF, 0x7FF, 0x7FF (as in the zero command):
  // b0 = 01, b1 = 7F, b2 = FF, b3 = v[11:4] = 7F, b4 = v[3:0]<<4 | t[11:8] = F7, b5 = t[7:0] = FF
  const CanFrame f = mit::encode_reply(0, MitReply{1, 0.0, 0.0, 0.0, false, 0, 0}, kAk80_9Limits, false);
  EXPECT_EQ(f.raw.can_id, 0U);
  ASSERT_EQ(f.raw.len, 6);
  EXPECT_EQ(f.raw.data[0], 0x01);
  EXPECT_EQ(f.raw.data[1], 0x7F);
  EXPECT_EQ(f.raw.data[2], 0xFF);
  EXPECT_EQ(f.raw.data[3], 0x7F);
  EXPECT_EQ(f.raw.data[4], 0xF7);
  EXPECT_EQ(f.raw.data[5], 0xFF);
  const CanFrame g = mit::encode_reply(0, MitReply{1, 0.0, 0.0, 0.0, true, 0x41, 0x07}, kAk80_9Limits, true);
  ASSERT_EQ(g.raw.len, 8);
  EXPECT_EQ(g.raw.data[6], 0x41);
  EXPECT_EQ(g.raw.data[7], 0x07);
}

TEST(MitCodec, CommandRoundTripWithinOneQuantumOverWholeRange) {
  for (const MitLimits& l : {kAk80_9Limits, kAk70_10Limits}) {
    const double qp = mit::quantum(l.p_min, l.p_max, 16);
    const double qv = mit::quantum(l.v_min, l.v_max, 12);
    const double qkp = mit::quantum(l.kp_min, l.kp_max, 12);
    const double qkd = mit::quantum(l.kd_min, l.kd_max, 12);
    const double qt = mit::quantum(l.t_min, l.t_max, 12);
    const int steps = 2000;
    for (int i = 0; i <= steps; ++i) {
      const double s = static_cast<double>(i) / steps;
      const MitCommand c{l.p_min + s * (l.p_max - l.p_min), l.v_max - s * (l.v_max - l.v_min),
                         l.kp_min + s * (l.kp_max - l.kp_min), l.kd_min + s * (l.kd_max - l.kd_min),
                         l.t_min + s * (l.t_max - l.t_min)};
      CanFrame f;
      ASSERT_TRUE(mit::encode_command(9, c, l, f).ok());
      const Decoded<MitCommand> d = mit::decode_command(f, 9, l);
      ASSERT_TRUE(d.ok());
      // Truncation only rounds down, so the decoded value is at most one quantum below.
      EXPECT_LE(c.p - d.value.p, qp + 1e-9) << i;
      EXPECT_GE(c.p - d.value.p, -1e-9) << i;
      EXPECT_LT(std::abs(c.v - d.value.v), qv + 1e-9) << i;
      EXPECT_LT(std::abs(c.kp - d.value.kp), qkp + 1e-9) << i;
      EXPECT_LT(std::abs(c.kd - d.value.kd), qkd + 1e-9) << i;
      EXPECT_LT(std::abs(c.t - d.value.t), qt + 1e-9) << i;
      EXPECT_EQ(mit::special_of(f), mit::Special::none) << i;
    }
  }
}

TEST(MitCodec, ReplyRoundTripWithinOneQuantumOverWholeRange) {
  const MitLimits& l = kAk80_9Limits;
  const double qp = mit::quantum(l.p_min, l.p_max, 16);
  const double qv = mit::quantum(l.v_min, l.v_max, 12);
  const double qt = mit::quantum(l.t_min, l.t_max, 12);
  for (int i = 0; i <= 5000; ++i) {
    const double s = static_cast<double>(i) / 5000.0;
    const MitReply r{4, l.p_min + s * 25.0, l.v_min + s * 100.0, l.t_max - s * 36.0, false, 0, 0};
    const Decoded<MitReply> d = mit::decode_reply(mit::encode_reply(0, r, l, i % 2 == 0), 0, 4, l);
    ASSERT_TRUE(d.ok());
    EXPECT_LT(std::abs(r.p - d.value.p), qp + 1e-9);
    EXPECT_LT(std::abs(r.v - d.value.v), qv + 1e-9);
    EXPECT_LT(std::abs(r.t - d.value.t), qt + 1e-9);
    EXPECT_EQ(d.value.has_status, i % 2 == 0);
  }
}

TEST(MitCodec, ReplyBeyondLimitsSaturates) {
  const Decoded<MitReply> d =
      mit::decode_reply(mit::encode_reply(0, MitReply{4, 40.0, -900.0, 1e9, false, 0, 0}, kAk80_9Limits, false), 0,
                        4, kAk80_9Limits);
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(d.value.p, 12.5);
  EXPECT_DOUBLE_EQ(d.value.v, -50.0);
  EXPECT_DOUBLE_EQ(d.value.t, 18.0);
}

TEST(MitCodec, ReplyAtTheEndCodeOfPositionOrVelocityIsSaturated) {
  const MitLimits& l = kAk80_9Limits;
  // b1..b2 = p16, b3 = v[11:4], b4 = v[3:0] << 4 | t[11:8]; t = 0x7FF (mid-range) throughout.
  const auto reply = [](int p, int v) {
    return CanFrame::classic(0, {0x04, static_cast<std::uint8_t>(p >> 8), static_cast<std::uint8_t>(p & 0xFF),
                                 static_cast<std::uint8_t>(v >> 4), static_cast<std::uint8_t>(((v & 0xF) << 4) | 0x7),
                                 0xFF});
  };
  struct Case {
    int p, v;
    bool p_sat, v_sat;
  };
  const Case cases[] = {{0xFFFF, 0x7FF, true, false}, {0x0000, 0x7FF, true, false}, {0x7FFF, 0xFFF, false, true},
                        {0x7FFF, 0x000, false, true}, {0xFFFF, 0x000, true, true},  {0xFFFE, 0xFFE, false, false},
                        {0x0001, 0x001, false, false}, {0x7FFF, 0x7FF, false, false}};
  for (const Case& c : cases) {
    const Decoded<MitReply> d = mit::decode_reply(reply(c.p, c.v), 0, 4, l);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.p_saturated, c.p_sat) << std::hex << c.p << " " << c.v;
    EXPECT_EQ(d.value.v_saturated, c.v_sat) << std::hex << c.p << " " << c.v;
  }
  // A torque at its end code is the drive at its current limit: a reading, not saturation.
  const Decoded<MitReply> t = mit::decode_reply(CanFrame::classic(0, {0x04, 0x7F, 0xFF, 0x7F, 0xFF, 0xFF}), 0, 4, l);
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(t.value.t, 18.0);
  EXPECT_FALSE(t.value.p_saturated || t.value.v_saturated);
  // A drive reporting beyond its range sends the end code: saturated both ways.
  const Decoded<MitReply> beyond = mit::decode_reply(
      mit::encode_reply(0, MitReply{4, 40.0, -900.0, 0.0, false, 0, 0}, l, false), 0, 4, l);
  ASSERT_TRUE(beyond.ok());
  EXPECT_TRUE(beyond.value.p_saturated);
  EXPECT_TRUE(beyond.value.v_saturated);
}

TEST(MitCodec, MalformedRepliesAreRejectedWithTheirReason) {
  const MitLimits& l = kAk80_9Limits;
  const CanFrame good = CanFrame::classic(0, {0x02, 0xA0, 0x00, 0x3E, 0x8C, 0x00});
  ASSERT_TRUE(mit::decode_reply(good, 0, 2, l).ok());

  for (int len : {0, 1, 5, 7}) {
    CanFrame f = good;
    f.raw.len = static_cast<std::uint8_t>(len);
    EXPECT_EQ(mit::decode_reply(f, 0, 2, l).error, DecodeError::wrong_dlc) << len;
  }
  CanFrame wrong_id = good;
  wrong_id.raw.can_id = 0x001;
  EXPECT_EQ(mit::decode_reply(wrong_id, 0, 2, l).error, DecodeError::wrong_id);
  EXPECT_EQ(mit::decode_reply(good, 0, 3, l).error, DecodeError::other_motor);

  CanFrame rtr = good;
  rtr.raw.can_id |= CAN_RTR_FLAG;
  EXPECT_EQ(mit::decode_reply(rtr, 0, 2, l).error, DecodeError::wrong_format);
  CanFrame ext = good;
  ext.raw.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(mit::decode_reply(ext, 0, 2, l).error, DecodeError::wrong_format);
  CanFrame fd = good;
  fd.fd = true;
  EXPECT_EQ(mit::decode_reply(fd, 0, 2, l).error, DecodeError::wrong_format);
  CanFrame err = good;
  err.raw.can_id |= CAN_ERR_FLAG;
  EXPECT_EQ(mit::decode_reply(err, 0, 2, l).error, DecodeError::wrong_format);
}

TEST(MitCodec, MalformedCommandsAreRejected) {
  const CanFrame good = encode(5, {0.0, 0.0, 0.0, 0.0, 1.0});
  EXPECT_TRUE(mit::decode_command(good, 5, kAk80_9Limits).ok());
  EXPECT_EQ(mit::decode_command(good, 6, kAk80_9Limits).error, DecodeError::wrong_id);
  CanFrame short_frame = good;
  short_frame.raw.len = 6;
  EXPECT_EQ(mit::decode_command(short_frame, 5, kAk80_9Limits).error, DecodeError::wrong_dlc);
}

TEST(MitLimitsPresets, LookupByNameAndErrorListsKnownNames) {
  const Result<MitLimits> ak80 = find_mit_preset("AK80-9");
  ASSERT_TRUE(ak80.ok());
  EXPECT_DOUBLE_EQ(ak80.value().t_max, 18.0);
  EXPECT_DOUBLE_EQ(ak80.value().v_min, -50.0);
  const Result<MitLimits> ak70 = find_mit_preset("AK70-10");
  ASSERT_TRUE(ak70.ok());
  EXPECT_DOUBLE_EQ(ak70.value().t_min, -25.0);
  EXPECT_DOUBLE_EQ(ak70.value().kp_max, 500.0);
  EXPECT_DOUBLE_EQ(ak70.value().kd_max, 5.0);

  const Result<MitLimits> bad = find_mit_preset("ak80-9");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message,
            "unknown MIT motor preset 'ak80-9'; known presets: AK80-9 AK70-10 (or give p_min..kd_max explicitly)");
}

TEST(MitLimitsPresets, ValidationNamesTheBadField) {
  EXPECT_EQ(validate_mit_limits(kAk80_9Limits), "");
  MitLimits l = kAk80_9Limits;
  l.t_min = 18.0;
  EXPECT_EQ(validate_mit_limits(l), "t_min = 18, t_max = 18: allowed -10000 <= t_min < t_max <= 10000 [N m]");
  l = kAk80_9Limits;
  l.kd_max = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validate_mit_limits(l), "kd_min = 0, kd_max = nan: allowed 0 <= kd_min < kd_max <= 100000 [N m s/rad]");
}

// Ranges whose fixed-point arithmetic overflows ((hi - lo) = inf gives inf / inf = NaN) or whose
// values no drive has are refused, each naming its fields, values and bounds.
TEST(MitLimitsPresets, HugeOrNegativeGainRangesAreRefused) {
  struct Case {
    MitLimits limits;
    const char* message;
  };
  MitLimits huge_p = kAk80_9Limits, big_v = kAk80_9Limits, inf_t = kAk80_9Limits, neg_kp = kAk80_9Limits,
            big_kd = kAk80_9Limits;
  huge_p.p_min = -1e308;
  huge_p.p_max = 1e308;
  big_v.v_max = 10000.5;
  inf_t.t_min = -std::numeric_limits<double>::infinity();
  neg_kp.kp_min = -1.0;
  big_kd.kd_max = 2e5;
  const Case cases[] = {
      {huge_p, "p_min = -1e+308, p_max = 1e+308: allowed -10000 <= p_min < p_max <= 10000 [rad]"},
      {big_v, "v_min = -50, v_max = 10000.5: allowed -10000 <= v_min < v_max <= 10000 [rad/s]"},
      {inf_t, "t_min = -inf, t_max = 18: allowed -10000 <= t_min < t_max <= 10000 [N m]"},
      {neg_kp, "kp_min = -1, kp_max = 500: allowed 0 <= kp_min < kp_max <= 100000 [N m/rad]"},
      {big_kd, "kd_min = 0, kd_max = 200000: allowed 0 <= kd_min < kd_max <= 100000 [N m s/rad]"},
  };
  for (const Case& c : cases) EXPECT_EQ(validate_mit_limits(c.limits), c.message);
  MitLimits edge{-1e4, 1e4, -1e4, 1e4, -1e4, 1e4, 0.0, 1e5, 0.0, 1e5};
  EXPECT_EQ(validate_mit_limits(edge), "");
}

// to_uint never converts a NaN or out-of-range double to int (undefined behaviour): whatever the
// arguments, the result lies in [0, 2^bits - 1], and NaN gives 0.
TEST(MitCodec, ToUintIsHeldToTheIntegerRangeOutsideItsPrecondition) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(mit::to_uint(100.0, -12.5, 12.5, 16), 0xFFFF);  // the formula gives 294907
  EXPECT_EQ(mit::to_uint(-100.0, -12.5, 12.5, 16), 0);
  EXPECT_EQ(mit::to_uint(1e300, -1.0, 1.0, 12), 0xFFF);     // 1e300 * 4095 / 2: beyond int
  EXPECT_EQ(mit::to_uint(-1e300, -1.0, 1.0, 12), 0);
  EXPECT_EQ(mit::to_uint(nan, -12.5, 12.5, 16), 0);
  EXPECT_EQ(mit::to_uint(inf, -12.5, 12.5, 16), 0xFFFF);
  // +-1e308 ranges: hi - lo = inf; at x = hi the formula is inf / inf = NaN.
  EXPECT_EQ(mit::to_uint(1e308, -1e308, 1e308, 16), 0);
  EXPECT_EQ(mit::to_uint(0.0, -1e308, 1e308, 16), 0);
  EXPECT_EQ(mit::to_uint(0.0, 0.0, nan, 12), 0);
  // Inside the precondition the reference rule is unchanged: (5 + 25) * 4095 / 50 = 2457.
  EXPECT_EQ(mit::to_uint(5.0, -25.0, 25.0, 12), 2457);
  EXPECT_EQ(mit::to_uint(12.5, -12.5, 12.5, 16), 0xFFFF);
}

// The codec run with ranges validation refuses still writes bounded integers (no UB for UBSan to
// find), and a NaN reply value still packs to the range's minimum.
TEST(MitCodec, RefusedRangesStillGiveBoundedFrames) {
  const MitLimits huge{-1e308, 1e308, -1e308, 1e308, -1e308, 1e308, 0.0, 1e308, 0.0, 1e308};
  ASSERT_NE(validate_mit_limits(huge), "");
  CanFrame f;
  const mit::EncodeResult r = mit::encode_command(1, {1e308, -1e308, 1e308, 0.0, 5.0}, huge, f);
  EXPECT_TRUE(r.ok());
  // p = p_max and t = 5: inf / inf -> 0; v = v_min -> 0; kp = kp_max: 1e308 * 4095 = inf -> 4095 -> 4094.
  EXPECT_EQ(bytes_of(f), (Bytes{0x00, 0x00, 0x00, 0x0F, 0xFE, 0x00, 0x00, 0x00}));
  const CanFrame reply = mit::encode_reply(0, MitReply{1, std::nan(""), 1e308, -1e308, false, 0, 0}, huge, false);
  for (int i = 1; i < 6; ++i) EXPECT_EQ(reply.raw.data[i], 0) << i;
}

}  // namespace
}  // namespace sslbpinn::hal
