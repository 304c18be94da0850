// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim's small pieces: seed lists, RMS and per-entry RMS, the trailing qdd mean,
// across-seed statistics, and output naming.
#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "report.hpp"
#include "sslbpinn/firmware/run_metrics.hpp"
#include "sslbpinn/firmware/tick_csv.hpp"
#include "report.hpp"
#include "seeds.hpp"

namespace {

using namespace sslbpinn::simapp;
using sslbpinn::firmware::RmsAccumulator;
using sslbpinn::firmware::TrailingMean;
namespace firmware = sslbpinn::firmware;
using Seeds = std::vector<std::uint64_t>;

TEST(Seeds, CountRangeAndList) {
  EXPECT_EQ(parse_seeds("5"), (Seeds{0, 1, 2, 3, 4}));
  EXPECT_EQ(parse_seeds("1"), (Seeds{0}));
  EXPECT_EQ(parse_seeds("0-9"), (Seeds{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(parse_seeds("5-5"), (Seeds{5}));
  EXPECT_EQ(parse_seeds("1,4,7"), (Seeds{1, 4, 7}));
  EXPECT_EQ(parse_seeds("0,3,7-9"), (Seeds{0, 3, 7, 8, 9}));
  EXPECT_EQ(parse_seeds("9,2"), (Seeds{9, 2}));
  EXPECT_EQ(parse_seeds("18446744073709551615-18446744073709551615"), (Seeds{18446744073709551615ULL}));
}

TEST(Seeds, BadInputSaysWhatIsAllowed) {
  for (const char* bad : {"", "0", "abc", "3-1", "1,,2", "1,", ",1", "-1", "1-", "1-2-3", "2.5", "1, 2", "1,1",
                          "0-3,2", "100001", "99999999999999999999"}) {
    try {
      (void)parse_seeds(bad);
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(std::string("--seeds \"") + bad + "\""), std::string::npos) << m;
      EXPECT_NE(m.find("allowed: a count N"), std::string::npos) << m;
    }
  }
}

TEST(Seeds, FormatCompactsRuns) {
  EXPECT_EQ(format_seeds({0, 1, 2, 3}), "0-3");
  EXPECT_EQ(format_seeds({1, 4, 7}), "1,4,7");
  EXPECT_EQ(format_seeds({0, 3, 7, 8, 9}), "0,3,7-9");
}

// "5" would be the count 5, i.e. seeds 0..4: a single seed is written as a range.
TEST(Seeds, FormatReadsBackAsTheSameList) {
  EXPECT_EQ(format_seeds({5}), "5-5");
  EXPECT_EQ(format_seeds({0}), "0-0");
  for (const Seeds& s : {Seeds{5}, Seeds{0}, Seeds{0, 1, 2, 3}, Seeds{9, 2}, Seeds{4, 5, 1}, Seeds{7, 8}})
    EXPECT_EQ(parse_seeds(format_seeds(s)), s) << format_seeds(s);
}

TEST(Metrics, RmsOfHandComputableNorms) {
  RmsAccumulator acc;
  RmsValues a{}, b{};
  a.fill(3.0);
  b.fill(4.0);
  b[static_cast<std::size_t>(Rms::C)] = 0.0;
  acc.add(a);
  acc.add(b);
  const RmsValues r = acc.rms();
  EXPECT_DOUBLE_EQ(r[0], std::sqrt(12.5));  // sqrt((9 + 16) / 2)
  EXPECT_DOUBLE_EQ(r[static_cast<std::size_t>(Rms::C)], std::sqrt(4.5));
  EXPECT_EQ(acc.count(), 2);
  EXPECT_TRUE(std::isnan(RmsAccumulator{}.rms()[0]));
}

TEST(Metrics, PerEntryIsRmsOverAllEntries) {
  // e = [3, 4] and [0, 0]: RMS of the norm sqrt(25 / 2); RMS over the 4 entries sqrt(25 / 4).
  RmsAccumulator acc;
  RmsValues n{};
  n[static_cast<std::size_t>(Rms::e)] = 5.0;
  n[static_cast<std::size_t>(Rms::M)] = 2.0;  // M - Phi_M = [[1, 1], [1, 1]]
  n[static_cast<std::size_t>(Rms::Etilde)] = 0.5;
  acc.add(n);
  acc.add(RmsValues{});
  Metrics m;
  m.rms = acc.rms();
  EXPECT_DOUBLE_EQ(m[Rms::e], std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(m.per_entry(Rms::e), 2.5);
  EXPECT_DOUBLE_EQ(m.per_entry(Rms::M), std::sqrt(4.0 / 2.0) / 2.0);  // sqrt(mean of 4 ones and 4 zeros)
  EXPECT_DOUBLE_EQ(m.per_entry(Rms::Etilde), m[Rms::Etilde]);          // a scalar
  EXPECT_EQ(entries(Rms::C, 2), 4);
  EXPECT_EQ(entries(Rms::F, 2), 2);
  EXPECT_EQ(entries(Rms::C, 7), 49);
  EXPECT_EQ(entries(Rms::Etilde, 7), 1);
}

TEST(Metrics, TrailingMeanOverTheWindow) {
  TrailingMean w(3, 2);
  const double x1[] = {1.0, 10.0}, x2[] = {2.0, 20.0}, x3[] = {3.0, 30.0}, x4[] = {10.0, 0.0};
  EXPECT_EQ(w.push(x1), (std::vector<double>{1.0, 10.0}));
  EXPECT_EQ(w.push(x2), (std::vector<double>{1.5, 15.0}));
  EXPECT_EQ(w.push(x3), (std::vector<double>{2.0, 20.0}));
  EXPECT_EQ(w.push(x4), (std::vector<double>{5.0, 50.0 / 3.0}));  // {2, 3, 10}, {20, 30, 0}
  for (int i = 0; i < 1000; ++i) (void)w.push(x3);
  EXPECT_EQ(w.push(x3), (std::vector<double>{3.0, 30.0}));
  EXPECT_THROW(TrailingMean(0, 2), std::invalid_argument);
}

TEST(Metrics, StatsAndImprovement) {
  const Stats s = stats({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(5.0 / 3.0));  // sample sd
  EXPECT_EQ(s.n, 4u);
  EXPECT_TRUE(std::isnan(stats({2.0}).sd));
  EXPECT_EQ(stats({2.0}).mean, 2.0);
  EXPECT_DOUBLE_EQ(improvement_percent(6.469, 5.060), (6.469 - 5.060) / 6.469 * 100.0);
  EXPECT_DOUBLE_EQ(improvement_percent(4.0, 3.0), 25.0);
  EXPECT_DOUBLE_EQ(improvement_percent(4.0, 5.0), -25.0);
}

TEST(Report, RunFileNames) {
  using sslbpinn::core::Method;
  EXPECT_EQ(run_path("out/trace.csv", Method::baseline, 3, false), std::filesystem::path("out/trace_baseline_seed3.csv"));
  EXPECT_EQ(run_path("w.toml", Method::sslbpinn, 0, false), std::filesystem::path("w_sslbpinn_seed0.toml"));
  EXPECT_EQ(run_path("out/w.toml", Method::sslbpinn, 0, true), std::filesystem::path("out/w.toml"));
  // A directory: files inside it, one run or many (not "out/_sslbpinn_seed0").
  EXPECT_EQ(run_path("out/", Method::sslbpinn, 0, false, ".csv"), std::filesystem::path("out/sslbpinn_seed0.csv"));
  EXPECT_EQ(run_path("out/", Method::baseline, 7, true, ".toml"), std::filesystem::path("out/baseline_seed7.toml"));
  const std::filesystem::path tmp = std::filesystem::temp_directory_path();  // exists, no slash
  EXPECT_EQ(run_path(tmp, Method::sslbpinn, 2, false, ".csv"), tmp / "sslbpinn_seed2.csv");
  EXPECT_TRUE(names_directory("out/"));
  EXPECT_FALSE(names_directory("out/w.toml"));
}

TEST(Report, CsvColumnsNameTheJointsAndUseTheSummaryNames) {
  const std::vector<std::string> c = firmware::csv_columns(trace_layout(firmware::RuntimeConfig{}));
  const std::vector<std::string> want = {
      "t",       "q_joint1", "q_joint2",   "qd_joint1",  "qd_joint2", "q_d_joint1", "q_d_joint2", "e_joint1",
      "e_joint2", "r_joint1", "r_joint2",  "tau_joint1", "tau_joint2", "theta_M",   "theta_C",    "theta_F",
      "e",        "tau",      "e_true",    "ftilde",     "ftilde_avg", "ftilde_des", "M",          "C",
      "F",        "Etilde",   "skew",       "approach"};
  EXPECT_EQ(c, want);
  firmware::CsvLayout with_g{{"a", "b", "c"}, true, false};
  const std::vector<std::string> g = firmware::csv_columns(with_g);
  EXPECT_EQ(g[22], "theta_G");  // after t, 6 x 3 joint columns, theta_M, theta_C, theta_F
  EXPECT_EQ(g.size(), 1u + 18u + 4u + 2u + 2u + 1u);  // no truth columns without the simulated arm
}

}  // namespace
