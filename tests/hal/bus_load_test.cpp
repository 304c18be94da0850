// SPDX-License-Identifier: Apache-2.0
// Worst-case CAN bus load: the frame-bit formula against a hand count of each field, against the
// stuff bits real frames of both codecs need, and the per-bus loads the firmware refuses or accepts.
#include "sslbpinn/hal/bus_load.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::hal {
namespace {

// A classical data frame with an 11-bit identifier, field by field (ISO 11898-1).
int hand_count_bits(int data_bytes) {
  const int sof = 1, identifier = 11, rtr = 1, ide = 1, r0 = 1, dlc = 4, crc = 15;
  const int stuffed_region = sof + identifier + rtr + ide + r0 + dlc + 8 * data_bytes + crc;
  const int crc_delimiter = 1, ack_slot = 1, ack_delimiter = 1, eof = 7, interframe = 3;
  // Worst case: the first stuff bit after 5 equal bits, then one after every 4 (a stuff bit is
  // the first of the next run).
  const int stuff_bits = (stuffed_region - 1) / 4;
  return stuffed_region + stuff_bits + crc_delimiter + ack_slot + ack_delimiter + eof + interframe;
}

TEST(BusLoad, FrameBitsMatchAHandCountOfEveryField) {
  // 8 bytes: 98 stuffed bits, 24 stuff bits, 13 fixed: 135. 6 bytes: 82 + 20 + 13 = 115.
  // 4 bytes: 66 + 16 + 13 = 95. 0 bytes: 34 + 8 + 13 = 55.
  EXPECT_EQ(worst_case_frame_bits(8), 135);
  EXPECT_EQ(worst_case_frame_bits(6), 115);
  EXPECT_EQ(worst_case_frame_bits(4), 95);
  EXPECT_EQ(worst_case_frame_bits(0), 55);
  for (int n = 0; n <= 8; ++n) EXPECT_EQ(worst_case_frame_bits(n), hand_count_bits(n)) << n << " bytes";
  // 29-bit identifier: 20 more arbitration bits (18 identifier, SRR, IDE moved): 8 bytes = 160.
  EXPECT_EQ(worst_case_frame_bits(8, true), 118 + 29 + 13);
}

// The bits a frame really puts on the wire before stuffing (SOF to CRC), and its stuff bits.
std::vector<int> unstuffed_bits(const CanFrame& f) {
  std::vector<int> bits;
  const auto put = [&](std::uint32_t v, int width) {
    for (int i = width - 1; i >= 0; --i) bits.push_back(static_cast<int>((v >> i) & 1U));
  };
  put(0, 1);                 // SOF
  put(f.id(), 11);           // identifier
  put(0, 3);                 // RTR, IDE, r0
  put(f.raw.len, 4);         // DLC
  for (int i = 0; i < f.raw.len; ++i) put(f.raw.data[i], 8);
  std::uint32_t crc = 0;     // CRC-15, polynomial 0x4599, over every bit so far
  for (int b : bits) {
    const std::uint32_t next = static_cast<std::uint32_t>(b) ^ ((crc >> 14) & 1U);
    crc = (crc << 1) & 0x7FFFU;
    if (next) crc ^= 0x4599U;
  }
  put(crc, 15);
  return bits;
}

int stuff_bits(const std::vector<int>& bits) {
  int inserted = 0, run = 0, last = -1;
  for (int b : bits) {
    run = b == last ? run + 1 : 1;
    last = b;
    if (run == 5) {  // the stuff bit is the complement and starts a new run of one
      ++inserted;
      last = 1 - b;
      run = 1;
    }
  }
  return inserted;
}

TEST(BusLoad, RealFramesOfBothCodecsNeverNeedMoreThanTheWorstCase) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int most_mit_command = 0, most_mit_reply = 0, most_torque = 0, most_estimates = 0;
  const MitLimits& l = kAk80_9Limits;
  for (int i = 0; i < 20000; ++i) {
    const auto id = static_cast<std::uint32_t>(1 + i % 127);
    const MitCommand c{l.p_max * u(rng), l.v_max * u(rng), 0.0, 0.0, l.t_max * u(rng)};
    const MitReply r{static_cast<std::uint8_t>(id), l.p_max * u(rng), l.v_max * u(rng), l.t_max * u(rng)};
    CanFrame command;
    ASSERT_TRUE(mit::encode_command(id, c, l, command).ok());
    const CanFrame frames[] = {command, mit::encode_reply(0, r, l, false),
                               odrive::encode_set_input_torque(id % 64, static_cast<float>(20.0 * u(rng))),
                               odrive::encode_encoder_estimates(id % 64, static_cast<float>(10.0 * u(rng)),
                                                                static_cast<float>(50.0 * u(rng)))};
    int* most[] = {&most_mit_command, &most_mit_reply, &most_torque, &most_estimates};
    for (int k = 0; k < 4; ++k) {
      const std::vector<int> bits = unstuffed_bits(frames[k]);
      const int wire = static_cast<int>(bits.size()) + stuff_bits(bits) + 13;
      ASSERT_LE(wire, worst_case_frame_bits(frames[k].raw.len)) << "frame kind " << k << ", sample " << i;
      if (wire > *most[k]) *most[k] = wire;
    }
  }
  // Stuffing was counted: the longest frame of each kind is longer than its unstuffed bits.
  EXPECT_GT(most_mit_command, 98 + 13);
  EXPECT_GT(most_mit_reply, 82 + 13);
  EXPECT_GT(most_torque, 66 + 13);
  EXPECT_GT(most_estimates, 98 + 13);
}

TEST(BusLoad, AStuffBitFollowsFiveEqualBitsAndStartsTheNextRun) {
  EXPECT_EQ(stuff_bits(std::vector<int>(4, 0)), 0);
  EXPECT_EQ(stuff_bits(std::vector<int>(5, 0)), 1);
  EXPECT_EQ(stuff_bits(std::vector<int>(10, 0)), 2);                  // 00000 [1] 00000 [1]
  EXPECT_EQ(stuff_bits({0, 0, 0, 0, 0, 1, 1, 1, 1}), 2);             // 00000 [1] 1111 [0]
  EXPECT_EQ(stuff_bits({0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1}), 0);
  // The worst case: after the first five, a stuff bit every four bits.
  std::vector<int> worst{0, 0, 0, 0, 0};
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 4; ++k) worst.push_back(i % 2 == 0 ? 1 : 0);  // [1] 1111 [0] 0000 [1] ...
  EXPECT_EQ(stuff_bits(worst), 7);
  EXPECT_EQ(stuff_bits(worst), (static_cast<int>(worst.size()) - 1) / 4);
}

TEST(BusLoad, AnMitDriveCostsTwoHundredFiftyBitsAndSevenOfThemOverloadOneMegabitAtOneKilohertz) {
  const DriveTraffic mit = drive_traffic(MotorProtocol::mit, 1000.0);
  EXPECT_EQ(mit.frames_per_tick, 2.0);
  EXPECT_EQ(mit.bits_per_tick, 135.0 + 115.0);
  EXPECT_DOUBLE_EQ(bus_load(7 * mit.bits_per_tick, 1000.0, 1e6), 1.75);
  EXPECT_DOUBLE_EQ(bus_load(4 * mit.bits_per_tick, 1000.0, 1e6), 1.0);   // full with 4
  EXPECT_LT(bus_load(3 * mit.bits_per_tick, 1000.0, 1e6), 0.8);          // 3 fit under 80 %
  EXPECT_GT(bus_load(4 * mit.bits_per_tick, 1000.0, 1e6), 0.8);
  EXPECT_DOUBLE_EQ(bus_load(2 * mit.bits_per_tick, 1000.0, 1e6), 0.5);   // the paper's arm
  // Drives that answer with 8 bytes: 270 bits.
  EXPECT_EQ(drive_traffic(MotorProtocol::mit, 1000.0, 8).bits_per_tick, 270.0);
  // Half the rate, half the load.
  EXPECT_DOUBLE_EQ(bus_load(7 * drive_traffic(MotorProtocol::mit, 500.0).bits_per_tick, 500.0, 1e6), 0.875);
}

TEST(BusLoad, AnOdriveAxisCostsItsTorqueAndEncoderFramesPlusATenthOfAHeartbeatPerTickAtOneKilohertz) {
  const DriveTraffic od = drive_traffic(MotorProtocol::odrive, 1000.0);
  // 95 (4-byte torque) + 135 (8-byte estimates) + 135 / 100 (heartbeat every 100 ms).
  EXPECT_DOUBLE_EQ(od.bits_per_tick, 95.0 + 135.0 + 1.35);
  EXPECT_DOUBLE_EQ(od.frames_per_tick, 2.01);
  EXPECT_NEAR(bus_load(2 * od.bits_per_tick, 1000.0, 1e6), 0.4627, 1e-12);
  // At 10 Hz a heartbeat falls on every tick.
  EXPECT_DOUBLE_EQ(drive_traffic(MotorProtocol::odrive, 10.0).bits_per_tick, 95.0 + 135.0 + 135.0);
  EXPECT_DOUBLE_EQ(drive_traffic(MotorProtocol::odrive, 100.0).bits_per_tick, 95.0 + 135.0 + 13.5);
}

}  // namespace
}  // namespace sslbpinn::hal
