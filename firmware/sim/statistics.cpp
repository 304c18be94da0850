// SPDX-License-Identifier: Apache-2.0
// t intervals from Boost.Math's Student t quantile; the signed-rank null distribution counted exactly.
#include "statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/students_t.hpp>

namespace sslbpinn::simapp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Exact counts of W+ stay exact in a double up to 2^53 sign patterns; 60 keeps a margin for the sums.
constexpr std::size_t kExactSignedRankMax = 60;

}  // namespace

MeanInterval t_interval(const std::vector<double>& x, double level) {
  MeanInterval r;
  r.n = x.size();
  if (x.empty()) {
    r.mean = r.sd = r.low = r.high = kNaN;
    return r;
  }
  r.mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  if (x.size() < 2) {
    r.sd = r.low = r.high = kNaN;
    return r;
  }
  double ss = 0.0;
  for (double v : x) ss += (v - r.mean) * (v - r.mean);
  r.sd = std::sqrt(ss / static_cast<double>(x.size() - 1));
  const boost::math::students_t dist(static_cast<double>(x.size() - 1));
  const double t = boost::math::quantile(dist, 1.0 - (1.0 - level) / 2.0);
  const double half = t * r.sd / std::sqrt(static_cast<double>(x.size()));
  r.low = r.mean - half;
  r.high = r.mean + half;
  return r;
}

double wilcoxon_signed_rank_p(const std::vector<double>& differences) {
  std::vector<double> d;
  for (double v : differences)
    if (v != 0.0) d.push_back(v);
  const std::size_t n = d.size();
  if (n == 0) return kNaN;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  // Mean ranks (1-based) over runs of equal |d|; tie_term = sum over the runs of (t^3 - t).
  std::vector<double> rank(n);
  double tie_term = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
    const double mean_rank = (static_cast<double>(i + 1) + static_cast<double>(j + 1)) / 2.0;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = mean_rank;
    const double t = static_cast<double>(j - i + 1);
    tie_term += t * t * t - t;
    i = j + 1;
  }
  double w_plus = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (d[i] > 0.0) w_plus += rank[i];
  const double nn = static_cast<double>(n);

  if (tie_term == 0.0 && n <= kExactSignedRankMax) {
    // count[s]: sign patterns whose positive ranks sum to s (ranks 1..n, no ties).
    const std::size_t max_sum = n * (n + 1) / 2;
    std::vector<double> count(max_sum + 1, 0.0);
    count[0] = 1.0;
    for (std::size_t r = 1; r <= n; ++r)
      for (std::size_t s = max_sum; s >= r; --s) count[s] += count[s - r];
    const auto w = static_cast<std::size_t>(w_plus);
    double lower = 0.0, upper = 0.0;  // P(W+ <= w), P(W+ >= w)
    for (std::size_t s = 0; s <= max_sum; ++s) {
      if (s <= w) lower += count[s];
      if (s >= w) upper += count[s];
    }
    const double total = std::ldexp(1.0, static_cast<int>(n));
    return std::min(1.0, 2.0 * std::min(lower, upper) / total);
  }
  const double mu = nn * (nn + 1.0) / 4.0;
  const double var = nn * (nn + 1.0) * (2.0 * nn + 1.0) / 24.0 - tie_term / 48.0;
  if (var <= 0.0) return 1.0;
  const double z = std::max(0.0, std::abs(w_plus - mu) - 0.5) / std::sqrt(var);
  return std::min(1.0, std::erfc(z / std::sqrt(2.0)));
}

double sign_test_p(std::size_t positive, std::size_t negative) {
  const std::size_t n = positive + negative;
  if (n == 0) return kNaN;
  const boost::math::binomial_distribution<double> dist(static_cast<double>(n), 0.5);
  const double k = static_cast<double>(std::min(positive, negative));
  return std::min(1.0, 2.0 * boost::math::cdf(dist, k));
}

std::string p_value_text(double p) {
  if (!std::isfinite(p)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, p < 1e-3 ? "%.1e" : "%.3f", p);
  return buf;
}

PairedComparison compare_paired(const std::vector<double>& baseline, const std::vector<double>& sslbpinn,
                                double level) {
  if (baseline.size() != sslbpinn.size())
    throw std::invalid_argument("compare_paired: the two methods have different numbers of runs");
  PairedComparison c;
  c.n = baseline.size();
  std::vector<double> improvement, difference;
  for (std::size_t k = 0; k < c.n; ++k) {
    const double b = baseline[k], s = sslbpinn[k];
    if (s < b) ++c.better;
    if (s > b) ++c.worse;
    difference.push_back(b - s);
    improvement.push_back((b - s) / b * 100.0);
  }
  c.baseline = t_interval(baseline, level);
  c.sslbpinn = t_interval(sslbpinn, level);
  c.improvement_of_means = (c.baseline.mean - c.sslbpinn.mean) / c.baseline.mean * 100.0;
  c.improvement = t_interval(improvement, level);
  c.difference = t_interval(difference, level);
  c.wilcoxon_p = wilcoxon_signed_rank_p(difference);
  c.sign_p = sign_test_p(c.better, c.worse);
  return c;
}

}  // namespace sslbpinn::simapp
