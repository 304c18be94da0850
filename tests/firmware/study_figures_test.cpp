// SPDX-License-Identifier: Apache-2.0
// The shipped studies against the figures the documentation quotes.
#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "experiment.hpp"
#include "study_file.hpp"

namespace {

using namespace sslbpinn;
using namespace sslbpinn::simapp;
namespace fs = std::filesystem;

// The shipped rate study gives the figures quoted in docs/studies.md and the README: |C - Phi_C|_F
// improves by 8.15 / 4.93 / 2.86 % (of the means over seeds 0-9) at 500 Hz / 1 kHz / 2 kHz.
TEST(StudyFigures, LongRunTheShippedRateStudyGivesTheQuotedFigures) {
  const Study s = load_study(fs::path(SSLBPINN_STUDIES_DIR) / "rate.toml");
  ASSERT_EQ(s.points.size(), 6U);
  EXPECT_EQ(s.seeds.size(), 10U);
  const std::map<double, double> quoted = {{500.0, 8.15}, {1000.0, 4.93}, {2000.0, 2.86}};
  for (const StudyPoint& p : s.points) {
    const auto it = quoted.find(p.config.simulation.rate);
    if (it == quoted.end()) continue;
    double b = 0, a = 0;
    for (std::uint64_t seed : s.seeds)
      for (core::Method m : s.methods) {
        RunRequest rq;
        rq.method = m;
        rq.seed = seed;
        (m == core::Method::baseline ? b : a) += run_experiment(p.config, rq).metrics[firmware::Rms::C];
      }
    EXPECT_NEAR((b - a) / b * 100.0, it->second, 0.005) << "rate " << it->first;
  }
}

}  // namespace
