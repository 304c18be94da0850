// SPDX-License-Identifier: Apache-2.0
// One closed-loop run of a simulation for one (method, seed): the metrics and, on request, the
// per-tick records and a decimated trace for plots.
//
// The run is sslbpinn-fw's loop (control_loop.hpp) on a virtual clock over the in-process
// simulated arm: tick k at t = k dt measures (true state plus noise), tau = controller.step(
// measurement, q_d(t), dt), the metrics are evaluated at the tick's true state, and the plant is
// RK4-integrated over [t, t + dt] with tau held.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "sslbpinn/core/controller_config.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"
#include "sslbpinn/firmware/run_metrics.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace sslbpinn::simapp {

// The run metrics live with the loop that records them (run_metrics.hpp).
using firmware::improvement_percent;
using firmware::info;
using firmware::kRmsCount;
using firmware::kRmsInfo;
using firmware::Metrics;
using firmware::Rms;
using firmware::RmsInfo;
using firmware::RmsValues;
using firmware::Stats;
using firmware::stats;

// Mean over a block of ticks, for plots.
struct PlotRow {
  double t;  // end of the block [s]
  RmsValues norms;
  std::array<double, 4> theta;
};

struct RunRequest {
  core::Method method = core::Method::sslbpinn;
  std::uint64_t seed = 0;
  std::optional<firmware::WeightSet> initial;  // otherwise draw_initial_weights(seed, ...)
  bool trace = false;
  long plot_block_ticks = 0;  // 0: no plot rows
};

struct RunResult {
  core::Method method = core::Method::sslbpinn;
  std::uint64_t seed = 0;
  Metrics metrics;
  firmware::WeightSet final_weights;
  std::vector<firmware::TickRecord> trace;
  std::vector<PlotRow> plot;
  double wall_seconds = 0.0;
};

// The firmware configuration a simulation runs the loop with: the plant's joints (named joint1,
// ...), the run's rate and duration, no joint limits (the experiment is not cut short by the
// safety checks a real arm needs).
[[nodiscard]] firmware::FwConfig loop_config(const firmware::RuntimeConfig& config);

// Builds the configuration's trajectory for the plant's joints as every run will (a file read, every
// point checked), so a bad one is refused before the first run. Throws ConfigError naming `source`;
// source = "stream" is sslbpinn-fw's alone.
void check_trajectory(const firmware::RuntimeConfig& config, const std::string& source);

// config.controller.method is replaced by request.method.
[[nodiscard]] RunResult run_experiment(const firmware::RuntimeConfig& config, const RunRequest& request);

}  // namespace sslbpinn::simapp
