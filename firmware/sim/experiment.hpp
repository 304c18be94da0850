// One closed-loop run of the paper's set-up for one (method, seed): the metrics and, on request,
// the per-tick trace and a decimated trace for plots.
//
// Tick k at t = k dt: measure (true state plus noise), tau = controller.step(measurement,
// q_d(t), dt) (the controller advances its weights and Ehat by forward Euler), evaluate the
// metrics at the tick's true state, then RK4-integrate the plant over [t, t + dt] with tau held.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "metrics.hpp"
#include "sslbpinn/core/controller_config.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace sslbpinn::simapp {

// The counts every weight file of the two-link controller has (G only with gravity_net).
[[nodiscard]] firmware::WeightCounts weight_counts(bool gravity_net) noexcept;

// Initial weights U(-bound, bound) from std::mt19937_64(seed), drawn in the order M, C, F, G
// (G always drawn, so M, C, F do not depend on gravity_net; kept only with gravity_net).
// Each value is -bound + 2 bound u with u = (engine() >> 11) 2^-53, which is the same on every
// standard library (std::uniform_real_distribution is not).
[[nodiscard]] firmware::WeightSet initial_weights(std::uint64_t seed, double bound, bool gravity_net);

// The measurement-noise engine's seed: a splitmix64 hash of the seed, a stream independent of
// the weight draw.
[[nodiscard]] std::uint64_t noise_seed(std::uint64_t seed) noexcept;

// One row per tick.
struct TraceRow {
  double t;
  std::array<double, 2> q, qd, q_d, e, r, tau;
  double Etilde, skew;
  std::array<double, 4> theta;  // |theta_M|, |theta_C|, |theta_F|, |theta_G| used at the tick
  RmsValues norms;              // the norms the metrics average (index Rms)
};

// Mean over a block of ticks, for plots.
struct PlotRow {
  double t;  // end of the block [s]
  RmsValues norms;
  std::array<double, 4> theta;
};

struct RunRequest {
  core::Method method = core::Method::sslbpinn;
  std::uint64_t seed = 0;
  std::optional<firmware::WeightSet> initial;  // otherwise initial_weights(seed, ...)
  bool trace = false;
  long plot_block_ticks = 0;  // 0: no plot rows
};

struct RunResult {
  core::Method method = core::Method::sslbpinn;
  std::uint64_t seed = 0;
  Metrics metrics;
  firmware::WeightSet final_weights;
  std::vector<TraceRow> trace;
  std::vector<PlotRow> plot;
  double wall_seconds = 0.0;
};

// config.controller.method is replaced by request.method.
[[nodiscard]] RunResult run_experiment(const firmware::RuntimeConfig& config, const RunRequest& request);

}  // namespace sslbpinn::simapp
