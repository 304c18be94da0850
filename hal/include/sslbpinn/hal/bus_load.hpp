// SPDX-License-Identifier: Apache-2.0
// Worst-case load of a classical CAN bus carrying a periodic control loop (docs/can.md, "Bus load").
#pragma once

#include <cstdint>

#include "sslbpinn/hal/motor_protocol.hpp"

namespace sslbpinn::hal {

// Bits one classical CAN frame with `data_bytes` (0..8) bytes of data occupies on the wire,
// including the 3-bit interframe space and the largest number of stuff bits the frame can need.
// Stuffing covers SOF, arbitration, control, data and CRC: g + 8 s bits (g = 34 with an 11-bit
// identifier, 54 with a 29-bit one); a stuff bit follows every 5 equal bits and itself starts the
// next run, so at worst one in four after the first: floor((g + 8 s - 1) / 4). The 13 bits after
// the CRC (delimiter, ACK slot and delimiter, end of frame, interframe space) are never stuffed.
[[nodiscard]] constexpr int worst_case_frame_bits(int data_bytes, bool extended_id = false) noexcept {
  const int g = extended_id ? 54 : 34;
  const int stuffed = g + 8 * data_bytes;
  return stuffed + 13 + (stuffed - 1) / 4;
}

// The heartbeat period of an ODrive axis (its default, firmware 0.6): the one frame it sends that
// is not part of the tick.
inline constexpr double kOdriveHeartbeatPeriodS = 0.1;

// What one drive puts on its bus per loop tick, at worst.
struct DriveTraffic {
  double frames_per_tick = 0.0;
  double bits_per_tick = 0.0;
};

// MIT mode: one 8-byte command and its 6-byte reply (the reference firmware's; drives that answer
// with 8 bytes are counted by reply_bytes = 8). ODrive CAN Simple: one 4-byte Set_Input_Torque and
// one 8-byte Get_Encoder_Estimates per tick (encoder_rate_ms at the loop period), plus the 8-byte
// heartbeat averaged over the ticks of its period.
[[nodiscard]] constexpr DriveTraffic drive_traffic(MotorProtocol p, double loop_rate_hz,
                                                   int mit_reply_bytes = 6) noexcept {
  switch (p) {
    case MotorProtocol::mit:
      return {2.0, static_cast<double>(worst_case_frame_bits(8) + worst_case_frame_bits(mit_reply_bytes))};
    case MotorProtocol::odrive: {
      const double heartbeats_per_tick = 1.0 / (kOdriveHeartbeatPeriodS * loop_rate_hz);
      return {2.0 + heartbeats_per_tick,
              worst_case_frame_bits(4) + worst_case_frame_bits(8) + heartbeats_per_tick * worst_case_frame_bits(8)};
    }
  }
  return {};
}

// The fraction of a bus's capacity (1 = full) that `bits_per_tick` at `loop_rate_hz` occupies.
[[nodiscard]] constexpr double bus_load(double bits_per_tick, double loop_rate_hz, double bitrate) noexcept {
  return bits_per_tick * loop_rate_hz / bitrate;
}

}  // namespace sslbpinn::hal
