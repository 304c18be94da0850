// SPDX-License-Identifier: Apache-2.0
// RMS accumulation, the trailing-window mean of qdd and the across-seed statistics.
#include "sslbpinn/firmware/run_metrics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace sslbpinn::firmware {

double Metrics::per_entry(Rms r) const noexcept {
  return (*this)[r] / std::sqrt(static_cast<double>(entries(r, joints)));
}

void RmsAccumulator::add(const RmsValues& norms) noexcept {
  for (std::size_t i = 0; i < kRmsCount; ++i) sum_sq_[i] += norms[i] * norms[i];
  ++count_;
}

RmsValues RmsAccumulator::rms() const noexcept {
  RmsValues out;
  for (std::size_t i = 0; i < kRmsCount; ++i)
    out[i] = count_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                         : std::sqrt(sum_sq_[i] / static_cast<double>(count_));
  return out;
}

TrailingMean::TrailingMean(std::size_t window, std::size_t dim)
    : window_(window), dim_(dim), ring_(window * dim, 0.0), sum_(dim, 0.0), mean_(dim, 0.0) {
  if (window == 0 || dim == 0) throw std::invalid_argument("TrailingMean: window and dim must be >= 1");
}

const std::vector<double>& TrailingMean::push(const double* x) {
  double* slot = ring_.data() + next_ * dim_;
  if (filled_ == window_) {
    for (std::size_t i = 0; i < dim_; ++i) sum_[i] -= slot[i];
  } else {
    ++filled_;
  }
  for (std::size_t i = 0; i < dim_; ++i) {
    slot[i] = x[i];
    sum_[i] += x[i];
  }
  next_ = (next_ + 1) % window_;
  // Recompute the sum exactly once per window so rounding does not drift over long runs.
  if (next_ == 0) {
    for (std::size_t i = 0; i < dim_; ++i) {
      double s = 0.0;
      for (std::size_t k = 0; k < filled_; ++k) s += ring_[k * dim_ + i];
      sum_[i] = s;
    }
  }
  for (std::size_t i = 0; i < dim_; ++i) mean_[i] = sum_[i] / static_cast<double>(filled_);
  return mean_;
}

Stats stats(const std::vector<double>& v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) {
    s.mean = s.sd = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  if (v.size() < 2) {
    s.sd = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
  return s;
}

double improvement_percent(double baseline, double sslbpinn) noexcept {
  return (baseline - sslbpinn) / baseline * 100.0;
}

}  // namespace sslbpinn::firmware
