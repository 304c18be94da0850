// SPDX-License-Identifier: Apache-2.0
// The sslbpinn-fw configuration file: controller tables of sslbpinn-sim plus loop, bus, joints, safety, telemetry, weights.
//
// Tables (every key optional unless noted; firmware/config/fw-*.toml list them all):
//   [gains] [projection] [options] [network] [plant] [trajectory]   as in controller_toml.hpp (same keys,
//                 same checks; the default trajectory source here is "hold")
//   [simulation]  q0 qd0 noise snr_db plant_substeps qdd_average_window literal_typo (the sim
//                 backend's plant; rate and duration are [loop] rate and --duration here)
//   [loop]        rate priority cpu read_timeout duration lock_memory dma_latency
//   [bus]         interface host_id max_consecutive_tx_drops bitrate max_load (the default bus,
//                 and the defaults of every other)
//   [buses.NAME]  bitrate host_id: a bus other joints are on, where it differs from [bus]
//   [[joints]]    1 to 8 (their number is N): name protocol bus motor_id limits | [joints.ranges]
//                 sign gear_ratio zero_offset torque_max velocity_max position_min position_max
//                 tracking_error_max
//   [safety]      stale_ticks feedback_max_age overrun_budget overrun_window stall_periods
//                 max_dt_periods frozen_ticks frozen_torque jump_margin on_safe_stop
//                 enable_timeout disable_timeout
//   [telemetry]   csv decimation status udp udp_decimation
//   [weights]     initial save init_bound seed
// Any unknown key, wrong type or out-of-range value throws ConfigError (file, key, value, allowed).
// On a CAN bus the limits of MIT joints must also lie inside what their drives measure and take
// (joint_limits.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/firmware/config_error.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"
#include "sslbpinn/firmware/trajectory.hpp"
#include "sslbpinn/firmware/value_range.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/can_arm.hpp"

namespace sslbpinn::firmware {

static_assert(kMaxConfigJoints == static_cast<int>(hal::kMaxJoints), "one maximum number of joints");

// Ranges of the keys --rate and --duration also set, and of the joints' numbers.
inline constexpr ValueRange kLoopRateRange{1.0, 20000.0, false, "Hz"};
inline constexpr ValueRange kLoopDurationRange{0.0, 1e7, false, "s", "0 = until SIGINT/SIGTERM"};
inline constexpr ValueRange kGearRatioRange{1e-3, 1e4, false, ""};
inline constexpr ValueRange kJointTorqueRange{0.0, 1e6, true, "N m"};  // torque_max
inline constexpr ValueRange kJointVelocityRange{0.0, 1e4, true, "rad/s"};  // velocity_max
// zero_offset, position_min and position_max: kAngleRange (controller_toml.hpp).
inline constexpr ValueRange kBusBitrateRange{1e4, 1e6, false, "bit/s", "classical CAN"};
inline constexpr ValueRange kBusMaxLoadRange{0.0, 1.0, true, "", "fraction of the bitrate"};

struct LoopConfig {
  double rate = 1000.0;        // [Hz], in [1, 20000]
  int priority = 80;           // SCHED_FIFO priority 1..99; 0 = stay SCHED_OTHER
  int cpu = -1;                // CPU to pin the loop to; -1 = no pinning
  double read_timeout = 0.2;   // wait for replies up to this fraction of the period, in [0, 0.9]
  double duration = 0.0;       // [s]; 0 = until SIGINT/SIGTERM (--duration overrides)
  bool lock_memory = true;     // mlockall + prefault
  bool dma_latency = true;     // hold /dev/cpu_dma_latency at 0
};

struct BusConfig {
  std::string interface = "sim";  // "sim" (in-process plant) or a SocketCAN interface name
  std::uint32_t host_id = 0;      // MIT replies go to this ID
  std::uint32_t max_consecutive_tx_drops = 3;
  double bitrate = 1e6;   // [bit/s] as the interface is set up (ip link ... bitrate)
  double max_load = 0.8;  // worst-case load above this fraction of the bitrate: refuse to start
  [[nodiscard]] bool is_sim() const noexcept { return interface == "sim"; }
};

// A joint's name names it in logs and columns: 1 to this many of [A-Za-z0-9_.-].
inline constexpr std::size_t kMaxJointNameLength = 31;

struct JointConfig {
  std::string name;
  hal::MotorProtocol protocol = hal::MotorProtocol::mit;
  std::string bus;  // the SocketCAN interface it is on; empty: bus.interface
  std::uint32_t motor_id = 1;
  std::string limits_name = "AK80-9";  // MIT preset; "custom" when [joints.ranges] is given
  hal::MitLimits limits = hal::kAk80_9Limits;
  double sign = 1.0;
  double gear_ratio = 1.0;
  double zero_offset = 0.0;     // [rad] motor side
  double torque_max = 80.0;     // |tau| [N m] joint side; beyond it: safe stop
  double velocity_max = 20.0;   // |qd| [rad/s]
  double position_min = -3.2;   // [rad]
  double position_max = 3.2;    // [rad]
  double tracking_error_max = 0.0;  // |q - q_d| [rad] beyond it: safe stop; 0 = no check
};

enum class OnSafeStop : std::uint8_t { exit, hold };

struct SafetyConfig {
  int stale_ticks = 3;          // feedback missing for more than this many ticks in a row: stop
  // Feedback received longer ago than this [s] is stale; 0 = one period plus the read timeout.
  double feedback_max_age = 0.0;
  int overrun_budget = 50;      // late ticks allowed within any window of overrun_window; more: stop
  double overrun_window = 1.0;  // [s], sliding
  int stall_periods = 20;       // a tick after more missed periods than this: stop (stall)
  int max_dt_periods = 2;       // the controller never integrates more than this many periods
  int frozen_ticks = 100;       // identical readings under torque for more ticks: stop; 0 = off
  double frozen_torque = 0.05;  // ... under |tau| >= this fraction of the joint's torque_max
  double jump_margin = 0.01;    // [rad] allowed beyond velocity_max * time between two readings
  OnSafeStop on_safe_stop = OnSafeStop::exit;  // hold: wait for SIGUSR1 (re-enable) or a signal
  double enable_timeout = 0.5;  // [s]
  double disable_timeout = 0.1; // [s]
};

struct TelemetryConfig {
  std::string csv;     // per-tick CSV (sslbpinn-sim's --csv columns); empty = none
  int decimation = 1;  // one CSV row every N ticks
  bool status = true;  // a status line once a second
  // The tick records as JSON datagrams to this IPv4 address:port (docs/live-link.md); empty: none.
  std::string udp;
  int udp_decimation = 10;  // one datagram every N ticks
};

struct WeightsConfig {
  std::string initial;  // weights TOML of sslbpinn-sim; empty = U(-init_bound, init_bound)
  std::string save;     // where to write the learned weights at shutdown; empty = nowhere
  double init_bound = 1.0;
  std::uint64_t seed = 0;
};

// [buses.NAME]: what differs from [bus] on another bus.
struct ExtraBusConfig {
  std::string interface;
  double bitrate = 1e6;
  std::uint32_t host_id = 0;
};

// One bus as the arm uses it, every default resolved.
struct ArmBus {
  std::string interface;
  double bitrate = 1e6;
  std::uint32_t host_id = 0;
  std::vector<std::size_t> joints;  // indices into FwConfig::joints, in order
};

struct FwConfig {
  RuntimeConfig runtime{};  // controller, plant, simulation (the in-process plant)
  LoopConfig loop{};
  BusConfig bus{};
  std::vector<ExtraBusConfig> buses;  // [buses.NAME]
  std::vector<JointConfig> joints;    // N = joints.size(), 1..8; two by default
  SafetyConfig safety{};
  TelemetryConfig telemetry{};
  WeightsConfig weights{};
  FwConfig();
};

// Parses the text of a firmware configuration file; `source` names it in errors.
[[nodiscard]] FwConfig parse_fw_config(std::string_view text, const std::string& source);
[[nodiscard]] FwConfig load_fw_config(const std::filesystem::path& file);
// The same without the final validate(), for a caller that applies command-line overrides and
// then validates once (types, unknown keys and integer ranges are checked while reading).
[[nodiscard]] FwConfig read_fw_config(std::string_view text, const std::string& source);
[[nodiscard]] FwConfig read_fw_config_file(const std::filesystem::path& file);

// Re-checks a configuration after command-line overrides (e.g. --bus, --duration, --rate).
void validate(const FwConfig& c, const std::string& source);

// Each joint's name and the limits its trajectory must keep (make_trajectory).
[[nodiscard]] std::vector<JointLimitsView> joint_limits(const FwConfig& c);

// safety.feedback_max_age in nanoseconds, its default resolved (one period plus the read timeout).
[[nodiscard]] std::int64_t feedback_max_age_ns(const FwConfig& c) noexcept;

// The joints' interface: their own bus or bus.interface.
[[nodiscard]] const std::string& bus_of(const FwConfig& c, const JointConfig& j) noexcept;
// The CAN buses the joints are on, in the order of their first joint (empty for "sim").
[[nodiscard]] std::vector<ArmBus> arm_buses(const FwConfig& c);

// The worst-case traffic of one CAN bus at the loop rate (hal/bus_load.hpp, docs/can.md).
struct BusLoad {
  std::string interface;
  double bitrate = 1e6;
  std::size_t drives = 0;
  double frames_per_tick = 0.0;
  double bits_per_tick = 0.0;
  double load = 0.0;  // fraction of the bus's bitrate
};
// One entry per bus the joints are on.
[[nodiscard]] std::vector<BusLoad> bus_loads(const FwConfig& c);
// "2 drives, 4 frames (500 bits) per tick at 1000 Hz on 1000 kbit/s, worst case"
[[nodiscard]] std::string describe(const BusLoad& l, const FwConfig& c);
// "bus vcan0: load 50.0 % (limit 80 %): " then describe(): the line the start and the plan print.
[[nodiscard]] std::string load_line(const BusLoad& l, const FwConfig& c);

// The joints as hal::CanArm drives them (CAN backends): both on bus 0, named as configured.
[[nodiscard]] hal::CanArmConfig can_arm_config(const FwConfig& c);
// The arm's drives on `buses`, one per arm_buses(c) entry and in that order (each must outlive
// the arm). Fails with the arm's message.
[[nodiscard]] hal::Result<std::unique_ptr<hal::CanArm>> make_can_arm(std::span<hal::CanBus* const> buses,
                                                                     const FwConfig& c);
// One bus for every joint.
[[nodiscard]] hal::Result<std::unique_ptr<hal::CanArm>> make_can_arm(hal::CanBus& bus, const FwConfig& c);

[[nodiscard]] std::string_view to_string(hal::MotorProtocol p) noexcept;
[[nodiscard]] std::string_view to_string(OnSafeStop s) noexcept;

}  // namespace sslbpinn::firmware
