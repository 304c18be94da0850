// SPDX-License-Identifier: Apache-2.0
// ODrive "CAN Simple" (firmware 0.6) codec: little-endian frames for the messages the runtime uses
// (docs/can.md, section 2).
#pragma once

#include <cstdint>
#include <numbers>
#include <string_view>

#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/hal/decode.hpp"

namespace sslbpinn::hal {

struct OdriveHeartbeat {
  std::uint32_t axis_error{0};
  std::uint8_t axis_state{0};
  std::uint8_t procedure_result{0};
  std::uint8_t trajectory_done{0};
};

// Converted to SI at decode: the drive speaks turns, everything above hal speaks radians.
struct OdriveEncoderEstimates {
  double position_rad{0.0};
  double velocity_rad_s{0.0};
};

struct OdriveControllerMode {
  std::uint32_t control_mode{0};
  std::uint32_t input_mode{0};
};

namespace odrive {

// Command IDs of firmware 0.6; they moved between 0.5 and 0.6, so the version is pinned here.
inline constexpr std::uint32_t kHeartbeat = 0x001;
inline constexpr std::uint32_t kEstop = 0x002;
inline constexpr std::uint32_t kSetAxisState = 0x007;
inline constexpr std::uint32_t kGetEncoderEstimates = 0x009;
inline constexpr std::uint32_t kSetControllerMode = 0x00B;
inline constexpr std::uint32_t kSetInputTorque = 0x00E;
inline constexpr std::uint32_t kClearErrors = 0x018;

inline constexpr std::uint32_t kAxisStateIdle = 1;
inline constexpr std::uint32_t kAxisStateClosedLoop = 8;
inline constexpr std::uint32_t kControlModeTorque = 1;
inline constexpr std::uint32_t kInputModePassthrough = 1;

// ODriveError bits of firmware 0.6 that the emulator raises.
inline constexpr std::uint32_t kErrorWatchdogTimerExpired = 0x01000000;
inline constexpr std::uint32_t kErrorEstopRequested = 0x02000000;

inline constexpr std::uint32_t kMaxNodeId = 0x3F;  // 6 bits: can_id = node_id << 5 | cmd_id
inline constexpr double kRadPerRev = 2.0 * std::numbers::pi;

// The AxisState names of firmware 0.6 ("idle", "closed loop", "motor calibration", ...), for messages;
// "unknown" for a number 0.6 does not define.
[[nodiscard]] std::string_view axis_state_name(std::uint32_t state) noexcept;

[[nodiscard]] constexpr canid_t make_id(std::uint32_t node_id, std::uint32_t cmd_id) noexcept {
  return ((node_id & kMaxNodeId) << 5U) | (cmd_id & 0x1FU);
}
[[nodiscard]] constexpr std::uint32_t node_of(canid_t id) noexcept { return (id >> 5U) & kMaxNodeId; }
[[nodiscard]] constexpr std::uint32_t cmd_of(canid_t id) noexcept { return id & 0x1FU; }

// Host -> axis.
[[nodiscard]] CanFrame encode_estop(std::uint32_t node_id) noexcept;  // DLC 0
[[nodiscard]] CanFrame encode_set_axis_state(std::uint32_t node_id, std::uint32_t state) noexcept;
[[nodiscard]] CanFrame encode_set_controller_mode(std::uint32_t node_id, std::uint32_t control_mode,
                                                  std::uint32_t input_mode) noexcept;
// The caller passes a finite torque [N m]; the driver sanitises before calling.
[[nodiscard]] CanFrame encode_set_input_torque(std::uint32_t node_id, float torque_nm) noexcept;
// DLC 1, identify = 0 (0.6 reads byte 0 as "identify": blink the LED; we never want that).
[[nodiscard]] CanFrame encode_clear_errors(std::uint32_t node_id) noexcept;
// Remote request that makes an axis send its encoder estimates once.
[[nodiscard]] CanFrame encode_get_encoder_estimates_request(std::uint32_t node_id) noexcept;

// Axis -> host (used by the emulator).
[[nodiscard]] CanFrame encode_heartbeat(std::uint32_t node_id, const OdriveHeartbeat& hb) noexcept;
[[nodiscard]] CanFrame encode_encoder_estimates(std::uint32_t node_id, float pos_rev,
                                                float vel_rev_s) noexcept;

// Each decoder checks, in order: classic data frame, the command ID, the node, the DLC
// (heartbeat and encoder estimates: 8), then finiteness of floats.
[[nodiscard]] Decoded<OdriveHeartbeat> decode_heartbeat(const CanFrame& f, std::uint32_t node_id) noexcept;
[[nodiscard]] Decoded<OdriveEncoderEstimates> decode_encoder_estimates(const CanFrame& f,
                                                                      std::uint32_t node_id) noexcept;
[[nodiscard]] Decoded<std::uint32_t> decode_set_axis_state(const CanFrame& f, std::uint32_t node_id) noexcept;
[[nodiscard]] Decoded<OdriveControllerMode> decode_set_controller_mode(const CanFrame& f,
                                                                       std::uint32_t node_id) noexcept;
[[nodiscard]] Decoded<float> decode_set_input_torque(const CanFrame& f, std::uint32_t node_id) noexcept;

// Little-endian field access, shared with the emulator.
void put_u32_le(std::uint8_t* dst, std::uint32_t v) noexcept;
void put_f32_le(std::uint8_t* dst, float v) noexcept;
[[nodiscard]] std::uint32_t get_u32_le(const std::uint8_t* src) noexcept;
[[nodiscard]] float get_f32_le(const std::uint8_t* src) noexcept;

}  // namespace odrive
}  // namespace sslbpinn::hal
