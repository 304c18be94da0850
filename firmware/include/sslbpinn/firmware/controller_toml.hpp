// SPDX-License-Identifier: Apache-2.0
// TOML configuration of the controller, the simulated plant and the simulation run.
//
// Tables and keys (every key optional, defaults as in core::ControllerConfig,
// sim::TwoLinkParameters and SimulationOptions; firmware/config/paper.toml lists them all):
//   [gains]      alpha k1 k2 k3 k4 gamma_M gamma_C gamma_F gamma_G gamma1 gamma2 gamma3 gamma4
//                xi (one per joint)
//   [projection] theta_bar_M theta_bar_C theta_bar_F theta_bar_G margin
//   [options]    algebraic_loop fixed_point_iterations scalar_terms sign_function sign_epsilon
//                regressor_norm gravity_net shadow_prediction_error prediction_error_feedback
//                monitor_loop_gain sigma_modification
//   [plant]      model = "two-link" (default): p1 p2 p3 fd1 fd2 fs1 fs2 g1 g2
//                model = "planar": links, and per link (lists of `links` numbers) mass length com
//                inertia, optional viscous coulomb
//   [simulation] duration rate noise snr_db plant_substeps q0 qd0 (one per joint) qdd_average_window
//   [trajectory] source literal_typo approach approach_velocity approach_acceleration file after_end
//                centre amplitudes frequencies phases udp stream_timeout stream_delay, and
//                [[trajectory.waypoints]] t q qd (trajectory_config.hpp, docs/trajectories.md)
//   [network]    bias ("appended" | "inside") width (7, 16 or 32; network_shape.hpp)
//   [weights]    init_bound (sslbpinn-fw's key; sslbpinn-fw reads the rest of its [weights] itself)
// Deprecated names still read: options.sign (= sign_function), simulation.weight_init_bound
// (= weights.init_bound), simulation.literal_typo (= trajectory.literal_typo); giving both names of
// one key is an error.
// Unknown tables and keys, wrong types and out-of-range values throw ConfigError. The number of
// joints N is the plant's (sslbpinn-sim) or that of the [[joints]] (sslbpinn-fw); every per-joint
// list must have N entries.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/core/controller_config.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "sslbpinn/firmware/joint_count.hpp"
#include "sslbpinn/firmware/network_shape.hpp"
#include "sslbpinn/firmware/trajectory_config.hpp"
#include "sslbpinn/firmware/value_range.hpp"
#include "sslbpinn/sim_hal/arm_model.hpp"

namespace sslbpinn::firmware {

// Ranges of the keys that command-line flags also set (sslbpinn-sim, sslbpinn-fw's [simulation]),
// and of the joint angles and velocities everywhere (q0, qd0, joint limits).
inline constexpr ValueRange kSimDurationRange{0.0, 1e7, true, "s"};
inline constexpr ValueRange kSimRateRange{0.0, 1e6, true, "Hz"};
inline constexpr ValueRange kSnrDbRange{0.0, 200.0, false, "dB"};
inline constexpr ValueRange kAngleRange{-1e4, 1e4, false, "rad"};
inline constexpr ValueRange kAngularVelocityRange{-1e4, 1e4, false, "rad/s"};
// U(-b, b) initial weights; the draw must also lie inside the projection's ball (weights_file.hpp).
inline constexpr ValueRange kWeightInitBoundRange{0.0, 1e6, false, ""};

// How a simulation run is set up (the paper's simulation: rate, duration, noise, initial state).
struct SimulationOptions {
  double duration = 50.0;   // [s]
  double rate = 1000.0;     // controller rate [Hz]; dt = 1 / rate
  bool noise = true;        // white Gaussian noise on the measured q and qd
  double snr_db = 60.0;     // its signal-to-noise ratio [dB]
  int plant_substeps = 1;   // RK4 steps of the plant per controller tick
  std::vector<double> q0;   // [rad] one per joint; empty: [0.4, -0.3] for two joints, else zeros
  std::vector<double> qd0;  // [rad/s] one per joint; empty: zeros
  double qdd_average_window = 0.01;     // [s] trailing window of the averaged-qdd f~ metric
  double weight_init_bound = 1.0;       // initial weights U(-b, b)
};

// The controller's configuration for any number of joints (controller_config<N> gives the core's).
struct ControllerSettings : core::ControllerOptions {
  core::ScalarGains gains{};
  std::vector<double> xi;  // gains.xi, one per joint; empty: core::Gains<N>::kDefaultXi on every joint
  NetworkShape network{};  // [network]
};

struct RuntimeConfig {
  ControllerSettings controller{};
  sim::ArmModelConfig plant{};
  SimulationOptions simulation{};
  TrajectoryConfig trajectory{};  // sslbpinn-sim's default source is "paper", sslbpinn-fw's "hold"
};

// A per-joint list as a fixed-size vector; `fallback` where the list is empty.
// Precondition: the list is empty or has N entries (validate checked it).
template <int N>
[[nodiscard]] core::Vec<N> joint_values(const std::vector<double>& v, const core::Vec<N>& fallback) {
  if (v.empty()) return fallback;
  core::Vec<N> out;
  for (int i = 0; i < N; ++i) out(i) = v[static_cast<std::size_t>(i)];
  return out;
}

template <int N>
[[nodiscard]] core::ControllerConfig<N> controller_config(const ControllerSettings& s) {
  core::ControllerConfig<N> c;
  static_cast<core::ControllerOptions&>(c) = s;
  static_cast<core::ScalarGains&>(c.gains) = s.gains;
  c.gains.xi = joint_values<N>(s.xi, core::Vec<N>::Constant(core::Gains<N>::kDefaultXi));
  return c;
}

// simulation.q0 and qd0 with their defaults resolved.
template <int N>
[[nodiscard]] core::Vec<N> initial_q(const SimulationOptions& s) {
  core::Vec<N> fallback = core::Vec<N>::Zero();
  if constexpr (N == 2) fallback << 0.4, -0.3;
  return joint_values<N>(s.q0, fallback);
}
template <int N>
[[nodiscard]] core::Vec<N> initial_qd(const SimulationOptions& s) {
  return joint_values<N>(s.qd0, core::Vec<N>::Zero());
}

// Parses TOML text on top of `base` (keys not given keep base's values) and validates the result.
// `source` names the text in errors (the file name).
[[nodiscard]] RuntimeConfig parse_config(std::string_view text, const std::string& source,
                                         const RuntimeConfig& base = RuntimeConfig{});

// Reads and parses a file; an unreadable file throws ConfigError naming it.
[[nodiscard]] RuntimeConfig load_config(const std::filesystem::path& file,
                                        const RuntimeConfig& base = RuntimeConfig{});

// The same without the final validate(): for a caller that applies command-line overrides and
// then validates once. Types, unknown keys and integer ranges are still checked while reading.
[[nodiscard]] RuntimeConfig read_config(std::string_view text, const std::string& source,
                                        const RuntimeConfig& base = RuntimeConfig{});
[[nodiscard]] RuntimeConfig read_config_file(const std::filesystem::path& file,
                                             const RuntimeConfig& base = RuntimeConfig{});

// Throws ConfigError for the first invalid value (core::validate, then plant and simulation).
// `joints` is the number of joints the lists must match (sslbpinn-sim: the plant's).
void validate(const RuntimeConfig& config, const std::string& source, int joints);
void validate(const RuntimeConfig& config, const std::string& source);  // joints = config.plant.joints()
// The plant alone (sslbpinn-fw checks it only when the arm is simulated).
void validate_plant(const sim::ArmModelConfig& plant, const std::string& source);

[[nodiscard]] std::string_view to_string(sim::ArmModelKind k) noexcept;

// The largest configuration file read (the shipped ones are a few KB).
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{4} << 20;

// Reads a whole file; throws ConfigError naming it when it cannot be read or holds more than
// max_bytes. Reads at most max_bytes + 1 bytes, so /dev/zero or an endless FIFO is refused quickly.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& file, std::size_t max_bytes = kMaxConfigFileBytes);

// Names of the option values, as written in the TOML file.
[[nodiscard]] std::string_view to_string(core::Method m) noexcept;
[[nodiscard]] std::string_view to_string(core::AlgebraicLoop v) noexcept;
[[nodiscard]] std::string_view to_string(core::ScalarTerms v) noexcept;
[[nodiscard]] std::string_view to_string(core::SignFunction v) noexcept;
[[nodiscard]] std::string_view to_string(core::RegressorNorm v) noexcept;
[[nodiscard]] std::string_view to_string(TrajectorySource v) noexcept;
[[nodiscard]] std::string_view to_string(AfterEnd v) noexcept;
[[nodiscard]] std::string_view to_string(core::BiasNode v) noexcept;

}  // namespace sslbpinn::firmware
