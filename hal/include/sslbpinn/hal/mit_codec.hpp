// SPDX-License-Identifier: Apache-2.0
// MIT-mode (mini-cheetah / CubeMars AK) command, reply and special-frame codec: pure functions over frames
// (the frame layouts: docs/can.md, section 1).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/hal/decode.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

// The ranges flashed in the drive. Host and drive must agree: a mismatch silently rescales every
// value, so these come from configuration and are checked by validate_mit_limits.
struct MitLimits {
  double p_min, p_max;    // rad
  double v_min, v_max;    // rad/s
  double t_min, t_max;    // N m
  double kp_min, kp_max;  // N m / rad
  double kd_min, kd_max;  // N m s / rad
};

inline constexpr MitLimits kAk80_9Limits{-12.5, 12.5, -50.0, 50.0, -18.0, 18.0, 0.0, 500.0, 0.0, 5.0};
inline constexpr MitLimits kAk70_10Limits{-12.5, 12.5, -50.0, 50.0, -25.0, 25.0, 0.0, 500.0, 0.0, 5.0};

struct MitPreset {
  std::string_view name;
  MitLimits limits;
};

[[nodiscard]] std::span<const MitPreset> mit_presets() noexcept;
// Exact, case-sensitive name ("AK80-9"); the error lists the known names.
[[nodiscard]] Result<MitLimits> find_mit_preset(std::string_view name);
// Bounds of the ranges validate_mit_limits accepts: far beyond any drive, and small enough that
// the fixed-point arithmetic stays finite.
inline constexpr double kMitMaxPosition = 1e4;  // |p_min|, |p_max| [rad]
inline constexpr double kMitMaxVelocity = 1e4;  // |v_min|, |v_max| [rad/s]
inline constexpr double kMitMaxTorque = 1e4;    // |t_min|, |t_max| [N m]
inline constexpr double kMitMaxKp = 1e5;        // kp in [0, kMitMaxKp] [N m/rad]
inline constexpr double kMitMaxKd = 1e5;        // kd in [0, kMitMaxKd] [N m s/rad]
// Empty when every range lies within its bounds above with min < max; otherwise names the first
// bad field, its values and the allowed range.
[[nodiscard]] std::string validate_mit_limits(const MitLimits& limits);

// A command in drive units (motor side). Pure torque control is kp = kd = 0.
struct MitCommand {
  double p{0.0}, v{0.0}, kp{0.0}, kd{0.0}, t{0.0};
};

struct MitReply {
  std::uint8_t motor_id{0};
  double p{0.0}, v{0.0}, t{0.0};
  // DLC 8 (CubeMars) only: raw temperature byte and drive error code, passed through uninterpreted
  // because their scaling differs between firmware versions.
  bool has_status{false};
  std::uint8_t temperature_raw{0};
  std::uint8_t error_code{0};
  // Decode only: the raw position or velocity code is at the end of its field (0 or all ones),
  // so the value is the range's bound, not a measurement. Torque at its end is the drive at its
  // current limit, a real reading.
  bool p_saturated{false};
  bool v_saturated{false};
};

namespace mit {

inline constexpr int kPositionBits = 16;
inline constexpr int kVelocityBits = 12;
inline constexpr int kGainBits = 12;
inline constexpr int kTorqueBits = 12;

// Bit masks naming the command fields in EncodeResult.
inline constexpr std::uint8_t kFieldP = 1U << 0U;
inline constexpr std::uint8_t kFieldV = 1U << 1U;
inline constexpr std::uint8_t kFieldKp = 1U << 2U;
inline constexpr std::uint8_t kFieldKd = 1U << 3U;
inline constexpr std::uint8_t kFieldT = 1U << 4U;
[[nodiscard]] std::string_view field_name(std::uint8_t field) noexcept;

// The reference rule, computed in double: (int)((x - lo) * ((1 << bits) - 1) / (hi - lo)),
// truncating, for lo <= x <= hi (callers clamp first). Outside that, and for NaN, the result is
// held to [0, (1 << bits) - 1] (NaN gives 0) rather than converting an out-of-range double.
[[nodiscard]] int to_uint(double x, double lo, double hi, int bits) noexcept;
[[nodiscard]] double to_float(int u, double lo, double hi, int bits) noexcept;
// One step of the fixed-point scale: (hi - lo) / ((1 << bits) - 1).
[[nodiscard]] double quantum(double lo, double hi, int bits) noexcept;

struct EncodeResult {
  std::uint8_t clamped{0};     // fields that were outside [min, max] and were clamped
  std::uint8_t not_finite{0};  // fields that were NaN/inf: nothing was written
  [[nodiscard]] bool ok() const noexcept { return not_finite == 0; }
};

// Packs p16 v12 kp12 kd12 t12 big-endian into an 8-byte frame with CAN ID = motor_id.
// Out-of-range values are clamped to [min, max] and every integer to (1 << bits) - 2, so a fully
// saturated command can never be byte-identical to a special frame. NaN/inf fields are rejected:
// `out` is left untouched and the caller decides what safe command to send instead.
[[nodiscard]] EncodeResult encode_command(canid_t motor_id, const MitCommand& cmd,
                                          const MitLimits& limits, CanFrame& out) noexcept;
// The drive side of encode_command (used by the motor emulator). Special frames decode as
// commands too, so check special_of first. Accepts only DLC 8 on ID motor_id.
[[nodiscard]] Decoded<MitCommand> decode_command(const CanFrame& frame, canid_t motor_id,
                                                 const MitLimits& limits) noexcept;

enum class Special : std::uint8_t { none, enter_motor_mode, exit_motor_mode, set_zero };
[[nodiscard]] std::string_view to_string(Special s) noexcept;
// FF FF FF FF FF FF FF then FC (enter), FD (exit) or FE (zero). `s` must not be none.
[[nodiscard]] CanFrame make_special(canid_t motor_id, Special s) noexcept;
[[nodiscard]] Special special_of(const CanFrame& frame) noexcept;

// Reply as the drive sends it: to host_id, b0 = motor id, p16 v12 t12; DLC 8 adds temperature
// and error code. Values are clamped to the limits (full integer range: a reply cannot be mistaken
// for a special frame since it goes to the host ID).
[[nodiscard]] CanFrame encode_reply(canid_t host_id, const MitReply& reply, const MitLimits& limits,
                                    bool dlc8) noexcept;
// Checks, in order: classic data frame, ID == host_id, DLC 6 or 8, data[0] == motor_id. Sets
// p_saturated / v_saturated for a code of 0 or (1 << bits) - 1.
[[nodiscard]] Decoded<MitReply> decode_reply(const CanFrame& frame, canid_t host_id,
                                             std::uint8_t motor_id, const MitLimits& limits) noexcept;

}  // namespace mit
}  // namespace sslbpinn::hal
