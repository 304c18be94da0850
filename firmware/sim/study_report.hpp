// SPDX-License-Identifier: Apache-2.0
// The statistics of a study's results: for each point and metric, the two methods compared over
// paired seeds (statistics.hpp); written to statistics.csv and printed as a table.
#pragma once

#include <array>
#include <filesystem>
#include <iosfwd>
#include <vector>

#include "statistics.hpp"
#include "study_results.hpp"

namespace sslbpinn::simapp {

struct PointStatistics {
  std::size_t point = 0;
  std::array<PairedComparison, kRmsCount> metric{};  // indexed by Rms; paired only with both methods
  std::size_t diverged_baseline = 0, diverged_sslbpinn = 0;  // runs (Study::diverged_e)
};

// `rows` hold every run of the study.
[[nodiscard]] std::vector<PointStatistics> study_statistics(const Study& s, const std::vector<StudyRow>& rows);

// The comparisons are over the seeds in which neither method's run diverged.
// One row per point and metric: point, the axes (value and its x position), metric, n, diverged
// runs of each method, each method's
// mean, sd and 95 % interval, the improvement of the means, the per-seed improvement's mean, sd and
// interval, the per-seed difference's mean and interval, better, worse, wilcoxon_p, sign_p.
void write_statistics_csv(const std::filesystem::path& file, const Study& s, const std::vector<PointStatistics>& st);

// The plot's metrics at every point: the improvement of the means, the per-seed improvement with its
// 95 % interval, in how many seeds SS-LbPINN is better, and the two tests' p-values.
void print_study_table(std::ostream& out, const Study& s, const std::vector<PointStatistics>& st);

}  // namespace sslbpinn::simapp
