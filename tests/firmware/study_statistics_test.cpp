// SPDX-License-Identifier: Apache-2.0
// The statistics of paired runs against values worked out by hand (Student t tables, the signed-rank
// null distribution counted over the sign patterns, the binomial sign test).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "statistics.hpp"

namespace {

using namespace sslbpinn::simapp;

TEST(StudyStatistics, TIntervalUsesTheStudentQuantile) {
  // mean 3, sd sqrt(2.5), t(0.975, 4) = 2.776445: 3 -+ 2.776445 sqrt(2.5 / 5).
  const MeanInterval m = t_interval({1, 2, 3, 4, 5});
  EXPECT_EQ(m.n, 5U);
  EXPECT_DOUBLE_EQ(m.mean, 3.0);
  EXPECT_DOUBLE_EQ(m.sd, std::sqrt(2.5));
  EXPECT_NEAR(m.low, 3.0 - 2.776445 * std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(m.high, 3.0 + 2.776445 * std::sqrt(0.5), 1e-6);
  // Two samples: t(0.975, 1) = 12.706205, sd sqrt(2), se 1.
  const MeanInterval two = t_interval({2.0, 4.0});
  EXPECT_NEAR(two.low, 3.0 - 12.706205, 1e-6);
  EXPECT_NEAR(two.high, 3.0 + 12.706205, 1e-6);
  // 90 %: t(0.95, 4) = 2.131847.
  EXPECT_NEAR(t_interval({1, 2, 3, 4, 5}, 0.90).high, 3.0 + 2.131847 * std::sqrt(0.5), 1e-6);
  const MeanInterval one = t_interval({7.0});
  EXPECT_DOUBLE_EQ(one.mean, 7.0);
  EXPECT_TRUE(std::isnan(one.sd) && std::isnan(one.low) && std::isnan(one.high));
}

TEST(StudyStatistics, SignedRankExactWithoutTies) {
  // |d| ranks 1..6, the only negative one has rank 1: W+ = 20; P(W+ >= 20) = 2/64.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank_p({1.5, -0.5, 2, 3, 4, 2.5}), 4.0 / 64.0);
  // Zero differences are dropped before ranking.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank_p({0.0, 1.5, 0.0, -0.5, 2, 3, 4, 2.5}), 4.0 / 64.0);
  // W+ = 1 + 3 + 5 = 9 of n = 5: 13 of the 32 patterns have W+ >= 9.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank_p({1, -2, 3, -4, 5}), 26.0 / 32.0);
  // All ten positive: 2 / 2^10.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank_p({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}), 2.0 / 1024.0);
  // The sign of the differences does not matter.
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank_p({-1.5, 0.5, -2, -3, -4, -2.5}), 4.0 / 64.0);
  EXPECT_TRUE(std::isnan(wilcoxon_signed_rank_p({0.0, 0.0})));
}

TEST(StudyStatistics, SignedRankNormalApproximationWithTies) {
  // |d| = 1, 1, 2, 2, 3: ranks 1.5, 1.5, 3.5, 3.5, 5; W+ = 13.5; mu = 7.5;
  // var = 5 6 11 / 24 - (2 (2^3 - 2)) / 48 = 13.5; z = (6 - 0.5) / sqrt(13.5); p = erfc(z / sqrt 2).
  EXPECT_NEAR(wilcoxon_signed_rank_p({1, -1, 2, 2, 3}), 0.1344165742, 1e-9);
}

TEST(StudyStatistics, SignTestIsTheExactBinomial) {
  EXPECT_DOUBLE_EQ(sign_test_p(5, 1), 14.0 / 64.0);  // 2 (1 + 6) / 2^6
  EXPECT_DOUBLE_EQ(sign_test_p(1, 5), 14.0 / 64.0);
  EXPECT_DOUBLE_EQ(sign_test_p(10, 0), 2.0 / 1024.0);
  EXPECT_DOUBLE_EQ(sign_test_p(3, 3), 1.0);  // 2 P(X <= 3) > 1, capped
  EXPECT_TRUE(std::isnan(sign_test_p(0, 0)));
}

TEST(StudyStatistics, PairedComparisonOfFourSeeds) {
  const PairedComparison c = compare_paired({10, 8, 6, 4}, {9, 8.5, 5, 4});
  EXPECT_EQ(c.n, 4U);
  EXPECT_EQ(c.better, 2U);  // 10 > 9, 6 > 5
  EXPECT_EQ(c.worse, 1U);   // 8 < 8.5; 4 = 4 is a tie
  EXPECT_DOUBLE_EQ(c.baseline.mean, 7.0);
  EXPECT_DOUBLE_EQ(c.sslbpinn.mean, 6.625);
  EXPECT_NEAR(c.improvement_of_means, (7.0 - 6.625) / 7.0 * 100.0, 1e-12);
  // Per seed: 10, -6.25, 16.67, 0 %.
  EXPECT_NEAR(c.improvement.mean, (10.0 - 6.25 + 100.0 / 6.0 + 0.0) / 4.0, 1e-12);
  EXPECT_NEAR(c.difference.mean, 0.375, 1e-12);
  // Differences 1, -0.5, 1 (the zero dropped), tied: W+ = 5, mu = 3, var = 3.5 - 6 / 48.
  EXPECT_NEAR(c.wilcoxon_p, std::erfc((2.0 - 0.5) / std::sqrt(3.375) / std::sqrt(2.0)), 1e-12);
  EXPECT_DOUBLE_EQ(c.sign_p, 1.0);  // 2 of 3: 2 (1 + 3) / 8, capped
  EXPECT_THROW((void)compare_paired({1, 2}, {1}), std::invalid_argument);
}

}  // namespace
