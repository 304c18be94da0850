// SPDX-License-Identifier: Apache-2.0
// Statistics of paired runs: SS-LbPINN and the baseline from the same seed (the same initial
// weights and noise), compared seed by seed (docs/studies.md, "Statistics").
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace sslbpinn::simapp {

// Mean with a two-sided t interval over the samples: mean -+ t(1 - (1 - level) / 2, n - 1) sd / sqrt(n).
// sd is the sample standard deviation; sd, low and high are NaN for fewer than two samples.
struct MeanInterval {
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;
  double low = 0.0;
  double high = 0.0;
};
[[nodiscard]] MeanInterval t_interval(const std::vector<double>& x, double level = 0.95);

// Two-sided p-value of the Wilcoxon signed-rank test that the differences are symmetric about 0.
// Zero differences are dropped (Wilcoxon's convention) and tied |d| get their mean rank. Exact
// (the null distribution of W+ counted over all 2^n sign patterns) for up to 60 non-zero
// differences without ties; otherwise the normal approximation with the tie correction of the
// variance and a continuity correction of 1/2. NaN when every difference is zero.
[[nodiscard]] double wilcoxon_signed_rank_p(const std::vector<double>& differences);

// Two-sided exact sign test: P(X <= min(k, n - k)) doubled (capped at 1), X ~ Binomial(n, 1/2),
// n = positive + negative (ties dropped). NaN when n = 0.
[[nodiscard]] double sign_test_p(std::size_t positive, std::size_t negative);

// A p-value for tables: 3 decimals, or 2 significant digits below 0.001; "-" when NaN.
[[nodiscard]] std::string p_value_text(double p);

// One metric compared over paired seeds; "better" means a smaller value for SS-LbPINN.
struct PairedComparison {
  std::size_t n = 0;       // pairs
  std::size_t better = 0;  // pairs with sslbpinn < baseline
  std::size_t worse = 0;   // pairs with sslbpinn > baseline (the rest are ties)
  MeanInterval baseline, sslbpinn;  // each method's values
  double improvement_of_means = 0.0;  // (mean baseline - mean sslbpinn) / mean baseline * 100
  MeanInterval improvement;           // per pair: (baseline - sslbpinn) / baseline * 100
  MeanInterval difference;            // per pair: baseline - sslbpinn
  double wilcoxon_p = 0.0;            // on the differences
  double sign_p = 0.0;                // on better against worse
};
// baseline[k] and sslbpinn[k] are the same seed's values; the vectors have the same length.
[[nodiscard]] PairedComparison compare_paired(const std::vector<double>& baseline, const std::vector<double>& sslbpinn,
                                              double level = 0.95);

}  // namespace sslbpinn::simapp
