// SPDX-License-Identifier: Apache-2.0
// The run metrics of the paper's simulation: RMS of norms over the run, their per-entry form,
// and the statistics across seeds (docs/math.md, section 6).
#pragma once

#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

namespace sslbpinn::firmware {

// The quantities whose norm is RMS-averaged over the run.
enum class Rms : std::size_t {
  e,           // |q - q_d| (true state) [rad]
  tau,         // |tau| [N m]
  ftilde,      // |f~| with the plant's instantaneous qdd [N m]
  ftilde_avg,  // |f~| with qdd averaged over the trailing window (10 ms) [N m]
  ftilde_des,  // |f~| with qdd_d [N m]
  M,           // |M - Phi_M|_F [kg m^2]
  C,           // |C - Phi_C|_F [kg m^2/s]
  F,           // |F - Phi_F| [N m]
  Etilde,      // |Etilde| [kg m^2/s]
  skew,        // |skew residual| (xi^T kron xi^T)((dPhi_M/dx) qd - 2 Phi_C)
};
inline constexpr std::size_t kRmsCount = 10;

struct RmsInfo {
  std::string_view name;  // the column name in CSV files; "rms_" + name in the summary
  int power;              // the underlying value has joints^power entries (per-entry RMS = RMS / sqrt)
  std::string_view unit;
  std::string_view label;  // for tables and plots
};
inline constexpr std::array<RmsInfo, kRmsCount> kRmsInfo{{
    {"e", 1, "rad", "tracking |e|"},
    {"tau", 1, "N m", "effort |tau|"},
    {"ftilde", 1, "N m", "|f~| (plant qdd)"},
    {"ftilde_avg", 1, "N m", "|f~| (qdd 10 ms avg)"},
    {"ftilde_des", 1, "N m", "|f~| (qdd_d)"},
    {"M", 2, "kg m^2", "|M - Phi_M|_F"},
    {"C", 2, "kg m^2/s", "|C - Phi_C|_F"},
    {"F", 1, "N m", "|F - Phi_F|"},
    {"Etilde", 0, "kg m^2/s", "|Etilde|"},
    {"skew", 0, "kg m^2/s", "|skew residual|"},
}};
[[nodiscard]] constexpr const RmsInfo& info(Rms r) noexcept { return kRmsInfo[static_cast<std::size_t>(r)]; }
// Entries of the value behind r for an arm of `joints` joints.
[[nodiscard]] constexpr int entries(Rms r, int joints) noexcept {
  int n = 1;
  for (int i = 0; i < info(r).power; ++i) n *= joints;
  return n;
}

using RmsValues = std::array<double, kRmsCount>;

struct Metrics {
  int joints = 2;
  RmsValues rms{};               // RMS of the norm over the run
  long ticks = 0;
  long approach_ticks = 0;       // ticks of the approach to the trajectory's start, left out of rms
  long projection_hits = 0;      // ticks x networks on which the projection operator was active
  long projection_clips = 0;     // ticks x networks on which the Euler step was pulled back to theta_bar
  long loop_not_contracting = 0; // ticks on which the algebraic-loop iteration may diverge
  double max_theta_norm = 0.0;   // max over the run and the networks of |theta_i|
  std::array<double, 4> max_theta_norm_net{};  // M, C, F, G

  [[nodiscard]] double operator[](Rms r) const noexcept { return rms[static_cast<std::size_t>(r)]; }
  // RMS over all entries (MATLAB rms(X(:))) = RMS of the norm / sqrt(#entries).
  [[nodiscard]] double per_entry(Rms r) const noexcept;
};

// Sums the squared norms of each tick.
class RmsAccumulator {
 public:
  void add(const RmsValues& norms) noexcept;
  [[nodiscard]] RmsValues rms() const noexcept;  // NaN before the first add
  [[nodiscard]] long count() const noexcept { return count_; }

 private:
  RmsValues sum_sq_{};
  long count_ = 0;
};

// Mean of the last `window` vectors pushed (fewer at the start), dimension fixed at construction.
class TrailingMean {
 public:
  TrailingMean(std::size_t window, std::size_t dim);
  // Pushes x and returns the mean over the window (x included).
  const std::vector<double>& push(const double* x);

 private:
  std::size_t window_, dim_, next_ = 0, filled_ = 0;
  std::vector<double> ring_, sum_, mean_;
};

struct Stats {
  double mean = 0.0;
  double sd = 0.0;  // sample standard deviation (n - 1); NaN for n < 2
  std::size_t n = 0;
};
[[nodiscard]] Stats stats(const std::vector<double>& v);

// (baseline - sslbpinn) / baseline * 100: positive when SS-LbPINN has the smaller value.
[[nodiscard]] double improvement_percent(double baseline, double sslbpinn) noexcept;

}  // namespace sslbpinn::firmware
