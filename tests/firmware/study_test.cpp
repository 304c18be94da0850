// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim study and merge in process: refusals before any run, the rows being the simulation's
// own runs, the statistics from the rows, resuming after an unfinished row, shards merged, diverged runs.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli.hpp"
#include "sim_cli_run.hpp"
#include "experiment.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "study_file.hpp"
#include "temp_dir.hpp"

namespace {

using namespace sslbpinn;
using namespace sslbpinn::simapp;
using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;
namespace fs = std::filesystem;

using sslbpinn::test::cli;
using sslbpinn::test::Cli;

// Two rates x three seeds x two methods = 12 runs of 0.3 s.
constexpr const char* kSmallStudy = R"(title = "small"
seeds = 3
[config.simulation]
duration = 0.3
[[axis]]
key = "simulation.rate"
values = [500, 1000.0]
)";

// Lines of a CSV without quoted fields, split at commas.
std::vector<std::vector<std::string>> csv_rows(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_all(file));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    rows.push_back(f);
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<std::size_t>(it - header.begin());
}

// A refused study: exit code 2, the message holds every part, and no run started (no results file).
void expect_refused(const TempDir& dir, const std::string& text, const std::vector<std::string>& parts) {
  const fs::path study = dir.write("bad.toml", text);
  const fs::path out = dir / "out";
  const Cli r = cli({"study", study.string(), "--out", out.string(), "--quiet"});
  EXPECT_EQ(r.code, kExitBadInput) << r.err;
  for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "missing '" << p << "' in: " << r.err;
  EXPECT_FALSE(fs::exists(out / "results.csv"));
}

TEST(Study, BadStudyFilesAreRefusedBeforeAnyRunNamingTheAxisAndTheValue) {
  TempDir dir;
  // An unknown configuration key: the configuration's own parser names it.
  expect_refused(dir, "[[axis]]\nkey = \"simulation.rat\"\nvalues = [500]\n", {"axis simulation.rat = 500", "rat"});
  // An empty axis.
  expect_refused(dir, "[[axis]]\nkey = \"simulation.rate\"\nvalues = []\n",
                 {"axis simulation.rate: values = []", "at least one value"});
  // A value the configuration refuses: the point, the key, the value and the range.
  expect_refused(dir, "[[axis]]\nkey = \"simulation.rate\"\nvalues = [1000, -5]\n",
                 {"simulation.rate = -5", "(0, 1e6]"});
  // A combination the plant refuses: M(q) must be positive definite.
  expect_refused(dir, "[[axis]]\nkey = \"plant.p3\"\nvalues = [0.242, 2.0]\n", {"at plant.p3 = 2", "p3"});
  // A wrong type, an unknown study key, a bad seed count, an unknown method.
  expect_refused(dir, "[[axis]]\nkey = \"simulation.rate\"\nvalues = [\"fast\"]\n", {"simulation.rate", "fast"});
  expect_refused(dir, "sedes = 3\n", {"sedes", "unknown key"});
  expect_refused(dir, "seeds = 0\n", {"seeds = 0", "[1, 10000]"});
  // Initial weights outside the projection's ball (|U(-7, 7)| over 179 weights is about 54 > 50).
  expect_refused(dir, "[config.weights]\ninit_bound = 7.0\n[[axis]]\nkey = \"gains.k1\"\nvalues = [10, 20]\n",
                 {"at gains.k1 = 10", "weights.init_bound = b = 7, seed 0"});
  expect_refused(dir, "methods = [\"sslbpinn\", \"lbpinn\"]\n", {"methods", "lbpinn"});
  // One key on two axes, a linked axis with a value of the wrong length, a bad preset.
  expect_refused(dir,
                 "[[axis]]\nkey = \"gains.k1\"\nvalues = [10]\n[[axis]]\nkeys = [\"gains.k2\", \"gains.k1\"]\n"
                 "values = [[1, 2]]\n",
                 {"gains.k1", "each key on one axis only"});
  expect_refused(dir, "[[axis]]\nkeys = [\"gains.k1\", \"gains.k2\"]\nvalues = [[1, 2], [3]]\n",
                 {"axis gains.k1+gains.k2: value = [3]", "a list of 2 values"});
  expect_refused(dir, "[[axis]]\nkey = \"preset\"\nvalues = [\"none\"]\n", {"preset", "none", "paper-levels"});
  expect_refused(dir,
                 "[config.plant]\nmodel = \"planar\"\nlinks = 2\nmass = [1, 1]\nlength = [0.5, 0.5]\ncom = [0.25, 0.25]\n"
                 "inertia = [0.02, 0.02]\n[[axis]]\nkey = \"preset\"\nvalues = [\"model\", \"paper-levels\"]\n",
                 {"paper-levels", "two-link"});
  expect_refused(dir, "[[axis]]\nkey = \"simulation.rate\"\nvalues = [500]\n[plot]\nmetrics = [\"Q\"]\n",
                 {"plot.metrics = Q"});
  // A syntax error names the line.
  expect_refused(dir, "[[axis]\n", {"line 1"});
  // The command lines: help, a missing file, a bad flag.
  const Cli help = cli({"study", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--shard"), std::string::npos) << help.out;
  EXPECT_EQ(cli({"merge", "--help"}).code, 0);
  EXPECT_EQ(cli({"study", (dir / "none.toml").string()}).code, kExitBadInput);
  EXPECT_EQ(cli({"study", "--jobs", "0", (dir / "bad.toml").string()}).code, kExitBadInput);
  EXPECT_NE(cli({"--help"}).out.find("sslbpinn-sim study FILE.toml"), std::string::npos);
}

TEST(Study, AxesSetTheirKeysOnTopOfTheBaseInTheGridsOrder) {
  TempDir dir;
  dir.write("base.toml", "[gains]\nk1 = 12.0\nalpha = 2.0\n");
  const fs::path study = dir.write("s.toml",
                                   "base = \"base.toml\"\nseeds = \"4,7\"\n[config.gains]\nk3 = 0.25\n"
                                   "[[axis]]\nname = \"k\"\nkeys = [\"gains.k1\", \"gains.k2\", \"simulation.rate\"]\n"
                                   "values = [[10, 1.5, 500], [20, 2.5, 2000]]\nx = [1, 2]\n"
                                   "[[axis]]\nkey = \"preset\"\nvalues = [\"model\", \"paper-levels\"]\n");
  const Study s = load_study(study);
  ASSERT_EQ(s.points.size(), 4U);
  EXPECT_EQ(s.seeds, (std::vector<std::uint64_t>{4, 7}));
  EXPECT_EQ(s.describe(s.points[1]), "k = [10, 1.5, 500], preset = paper-levels");
  const auto& p1 = s.points[1].config;  // the first k, paper-levels: the last axis varies fastest
  EXPECT_EQ(p1.controller.gains.k1, 10.0);
  EXPECT_EQ(p1.controller.gains.k2, 1.5);
  EXPECT_EQ(p1.simulation.rate, 500.0);
  EXPECT_EQ(p1.controller.gains.alpha, 2.0);  // the base
  EXPECT_EQ(p1.controller.gains.k3, 0.25);    // [config]
  EXPECT_EQ(p1.plant.two_link.fs1, 0.0);
  const auto& p2 = s.points[2].config;
  EXPECT_EQ(p2.controller.gains.k1, 20.0);
  EXPECT_EQ(p2.simulation.rate, 2000.0);
  EXPECT_EQ(p2.plant.two_link.fs1, 8.45);
  EXPECT_EQ(s.axes[0].x, (std::vector<double>{1, 2}));
  EXPECT_EQ(s.axes[1].x, (std::vector<double>{0, 1}));
  // Every point has its own id; the runs are point, seed, method in order; shards split them.
  EXPECT_NE(s.points[0].id, s.points[1].id);
  const auto runs = study_runs(s);
  ASSERT_EQ(runs.size(), 16U);
  EXPECT_EQ(runs[3].point, 0U);
  EXPECT_EQ(runs[3].seed, 7U);
  EXPECT_EQ(runs[3].method, core::Method::baseline);
  const auto a = shard_runs(s, 1, 3), b = shard_runs(s, 2, 3), c = shard_runs(s, 3, 3);
  EXPECT_EQ(a.size() + b.size() + c.size(), 16U);
  EXPECT_EQ(b[0], runs[1]);
  EXPECT_EQ(c[1], runs[5]);
}

TEST(Study, TheNetworkShapeIsAnAxisLikeAnyKey) {
  if (!firmware::kOtherShapesBuilt) GTEST_SKIP() << "this build has the paper's network shape only";
  TempDir dir;
  const fs::path study = dir.write("net.toml",
                                   "seeds = 2\n[config.simulation]\nduration = 0.2\n[[axis]]\nkey = \"network.width\"\n"
                                   "values = [7, 16]\n[[axis]]\nkey = \"network.bias\"\nvalues = [\"appended\", \"inside\"]\n");
  const Study s = load_study(study);
  ASSERT_EQ(s.points.size(), 4U);
  EXPECT_EQ(s.points[3].config.controller.network, (firmware::NetworkShape{core::BiasNode::inside, 16}));
  const Cli r = cli({"study", study.string(), "--out", (dir / "out").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv_rows(dir / "out/results.csv");
  ASSERT_EQ(rows.size(), 17U);
  EXPECT_EQ(rows[16][3], "16");
  EXPECT_EQ(rows[16][4], "inside");
  EXPECT_NE(rows[1][column(rows[0], "rms_C")], rows[13][column(rows[0], "rms_C")]);
  // A width the build does not have is refused before any run.
  TempDir other;
  expect_refused(other, "[[axis]]\nkey = \"network.width\"\nvalues = [7, 12]\n", {"network.width = 12", "7, 16 or 32"});
}

TEST(Study, RowsAreTheSimulationsOwnRunsAndTheStatisticsComeFromThem) {
  TempDir dir;
  const fs::path study = dir.write("small.toml", kSmallStudy);
  const Cli r = cli({"study", study.string(), "--out", (dir / "out").string(), "--quiet", "--jobs", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv_rows(dir / "out/results.csv");
  ASSERT_EQ(rows.size(), 13U);  // the header and 12 runs, in the study's order
  const auto& h = rows[0];
  EXPECT_EQ(h[0], "point");
  EXPECT_EQ(h[3], "simulation.rate");
  const std::size_t c_rms_c = column(h, "rms_C"), c_rms_e = column(h, "rms_e"), c_ticks = column(h, "ticks");
  EXPECT_EQ(rows[1][1], "0");
  EXPECT_EQ(rows[1][2], "sslbpinn");
  EXPECT_EQ(rows[2][2], "baseline");
  EXPECT_EQ(rows[12][3], "1000");
  EXPECT_EQ(rows[12][1], "2");

  // Row 4 (rate 500, seed 1, baseline) is exactly the run sslbpinn-sim makes of that configuration.
  const Study s = load_study(study);
  RunRequest rq;
  rq.method = core::Method::baseline;
  rq.seed = 1;
  const RunResult run = run_experiment(s.points[0].config, rq);
  EXPECT_EQ(rows[4][3], "500");
  EXPECT_EQ(rows[4][c_rms_c], firmware::format_double(run.metrics[firmware::Rms::C]));
  EXPECT_EQ(rows[4][c_rms_e], firmware::format_double(run.metrics[firmware::Rms::e]));
  EXPECT_EQ(rows[4][c_ticks], "150");
  EXPECT_EQ(rows[10][c_ticks], "300");  // 1 kHz

  // The statistics of rms_C at rate 1000, recomputed here from the rows.
  std::vector<double> b, a;
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i][3] == "1000") (rows[i][2] == "baseline" ? b : a).push_back(std::stod(rows[i][c_rms_c]));
  ASSERT_EQ(b.size(), 3U);
  double mb = 0, ma = 0, mi = 0;
  int better = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    mb += b[k] / 3;
    ma += a[k] / 3;
    mi += (b[k] - a[k]) / b[k] * 100 / 3;
    better += a[k] < b[k];
  }
  const auto st = csv_rows(dir / "out/statistics.csv");
  const auto& sh = st[0];
  bool found = false;
  for (const auto& row : st)
    if (row[column(sh, "simulation.rate")] == "1000" && row[column(sh, "metric")] == "C") {
      found = true;
      EXPECT_EQ(row[column(sh, "n")], "3");
      EXPECT_NEAR(std::stod(row[column(sh, "improvement_of_means")]), (mb - ma) / mb * 100, 1e-9);
      EXPECT_NEAR(std::stod(row[column(sh, "improvement_mean")]), mi, 1e-9);
      EXPECT_EQ(row[column(sh, "better")], std::to_string(better));
      EXPECT_EQ(row[column(sh, "simulation.rate:x")], "1000");
    }
  EXPECT_TRUE(found);
  // The table shows each point.
  EXPECT_NE(r.out.find("simulation.rate = 500"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("simulation.rate = 1000"), std::string::npos) << r.out;
}

TEST(Study, AnUnfinishedRowIsDroppedAndTheResumedStudyGivesTheSameFile) {
  TempDir dir;
  const fs::path study = dir.write("small.toml", kSmallStudy);
  ASSERT_EQ(cli({"study", study.string(), "--out", (dir / "whole").string(), "--quiet"}).code, 0);
  const std::string whole = read_all(dir / "whole/results.csv");
  const std::string whole_stats = read_all(dir / "whole/statistics.csv");

  // The header, five rows and half of the sixth, as a kill mid-write leaves it.
  std::size_t at = 0;
  for (int line = 0; line < 6; ++line) at = whole.find('\n', at) + 1;
  const std::size_t sixth_end = whole.find('\n', at) + 1;
  fs::create_directories(dir / "cut");
  dir.write("cut/results.csv", whole.substr(0, at + (sixth_end - at) / 2));
  const Cli r = cli({"study", study.string(), "--out", (dir / "cut").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("5 run(s) done, 7 to run"), std::string::npos) << r.err;
  // The progress, not on a terminal: a line per tenth of the runs, from the runs already done.
  EXPECT_NE(r.err.find("] 6/12 runs, "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("] 12/12 runs, "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(", ETA "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unfinished last row"), std::string::npos) << r.err;
  EXPECT_EQ(read_all(dir / "cut/results.csv"), whole);
  EXPECT_EQ(read_all(dir / "cut/statistics.csv"), whole_stats);

  // A finished study started again runs nothing and leaves the same file.
  const Cli again = cli({"study", study.string(), "--out", (dir / "cut").string()});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.err.find("12 run(s) done, 0 to run"), std::string::npos) << again.err;
  EXPECT_EQ(read_all(dir / "cut/results.csv"), whole);
}

TEST(Study, ResultsOfAnotherStudyAreRefusedAndKept) {
  TempDir dir;
  const fs::path study = dir.write("small.toml", kSmallStudy);
  fs::create_directories(dir / "out");
  const std::string foreign = "point,seed,method,gains.k1,rms_e\nabc,0,sslbpinn,3,0.1\n";
  dir.write("out/results.csv", foreign);
  const Cli r = cli({"study", study.string(), "--out", (dir / "out").string(), "--quiet"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("is not this study's"), std::string::npos) << r.err;
  EXPECT_EQ(read_all(dir / "out/results.csv"), foreign);

  // Rows of a point whose configuration changed (another duration) are refused too.
  ASSERT_EQ(cli({"study", study.string(), "--out", (dir / "old").string(), "--quiet"}).code, 0);
  std::string changed = kSmallStudy;
  changed.replace(changed.find("0.3"), 3, "0.4");
  const fs::path study2 = dir.write("small.toml", changed);
  const std::string before = read_all(dir / "old/results.csv");
  const Cli r2 = cli({"study", study2.string(), "--out", (dir / "old").string(), "--quiet"});
  EXPECT_EQ(r2.code, kExitBadInput);
  EXPECT_NE(r2.err.find("is not a point of this study"), std::string::npos) << r2.err;
  EXPECT_EQ(read_all(dir / "old/results.csv"), before);
}

TEST(Study, TwoShardsMergedEqualOneUnshardedRunRowForRow) {
  TempDir dir;
  const fs::path study = dir.write("small.toml", kSmallStudy);
  ASSERT_EQ(cli({"study", study.string(), "--out", (dir / "whole").string(), "--quiet"}).code, 0);
  const fs::path sharded = dir / "sharded";
  const Cli one = cli({"study", study.string(), "--out", sharded.string(), "--shard", "1/2", "--quiet"});
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(csv_rows(sharded / "results.shard-1-of-2.csv").size(), 7U);  // header + every other run

  // One shard alone is not the study.
  const Cli early = cli({"merge", study.string(), "--out", sharded.string(), "--quiet"});
  EXPECT_EQ(early.code, kExitBadInput);
  EXPECT_NE(early.err.find("6 of the study's 12 runs are in none"), std::string::npos) << early.err;
  const Cli twice = cli({"merge", study.string(), "--out", sharded.string(), "--quiet", "--results",
                         (sharded / "results.shard-1-of-2.csv").string(), (sharded / "results.shard-1-of-2.csv").string()});
  EXPECT_EQ(twice.code, kExitBadInput);
  EXPECT_NE(twice.err.find("is also in"), std::string::npos) << twice.err;

  ASSERT_EQ(cli({"study", study.string(), "--out", sharded.string(), "--shard", "2/2", "--quiet"}).code, 0);
  const Cli merged = cli({"merge", study.string(), "--out", sharded.string(), "--quiet"});
  ASSERT_EQ(merged.code, 0) << merged.err;
  EXPECT_EQ(read_all(sharded / "results.csv"), read_all(dir / "whole/results.csv"));
  EXPECT_EQ(read_all(sharded / "statistics.csv"), read_all(dir / "whole/statistics.csv"));

  const Cli bad = cli({"study", study.string(), "--out", sharded.string(), "--shard", "3/2"});
  EXPECT_EQ(bad.code, kExitBadInput);
  EXPECT_NE(bad.err.find("--shard 3/2"), std::string::npos) << bad.err;
}

TEST(Study, OneMethodGivesItsMeansAndNoComparison) {
  TempDir dir;
  const fs::path study = dir.write("one.toml", "methods = [\"baseline\"]\n" + std::string(kSmallStudy));
  const Cli r = cli({"study", study.string(), "--out", (dir / "out").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv_rows(dir / "out/results.csv");
  ASSERT_EQ(rows.size(), 7U);  // 2 rates x 3 seeds, baseline only
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(rows[i][2], "baseline");
  const auto st = csv_rows(dir / "out/statistics.csv");
  const auto& sh = st[0];
  double mean = 0;
  for (std::size_t i = 1; i <= 3; ++i) mean += std::stod(rows[i][column(rows[0], "rms_F")]) / 3;
  for (const auto& row : st)
    if (row.size() > 5 && row[column(sh, "metric")] == "F" && row[column(sh, "simulation.rate")] == "500") {
      EXPECT_NEAR(std::stod(row[column(sh, "baseline_mean")]), mean, 1e-12);
      EXPECT_EQ(row[column(sh, "improvement_of_means")], "");  // no comparison with one method
      EXPECT_EQ(row[column(sh, "n")], "3");
    }
}

TEST(Study, DivergedRunsAreKeptCountedAndLeftOutOfTheComparisons) {
  // At 200 Hz the paper's gains make the closed loop unstable from some initial weights.
  TempDir dir;
  const fs::path study = dir.write("slow.toml", "seeds = \"0-3\"\n[[axis]]\nkey = \"simulation.rate\"\nvalues = [200]\n");
  const Cli r = cli({"study", study.string(), "--out", (dir / "out").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv_rows(dir / "out/results.csv");
  ASSERT_EQ(rows.size(), 9U);
  const auto& h = rows[0];
  std::map<std::string, int> diverged;
  std::map<std::string, bool> seed_ok;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    bool bad = !(std::stod(rows[i][column(h, "rms_e")]) <= 1.0);
    for (const firmware::RmsInfo& ri : firmware::kRmsInfo)
      bad = bad || !std::isfinite(std::stod(rows[i][column(h, "rms_" + std::string(ri.name))]));
    diverged[rows[i][2]] += bad;
    seed_ok.try_emplace(rows[i][1], true);
    seed_ok[rows[i][1]] = seed_ok[rows[i][1]] && !bad;
  }
  ASSERT_GT(diverged["baseline"] + diverged["sslbpinn"], 0) << "no run diverged at 200 Hz: the test shows nothing";
  const int pairs = static_cast<int>(std::count_if(seed_ok.begin(), seed_ok.end(), [](const auto& p) { return p.second; }));
  const auto st = csv_rows(dir / "out/statistics.csv");
  const auto& sh = st[0];
  ASSERT_EQ(st.size(), 11U);
  for (std::size_t i = 1; i < st.size(); ++i) {
    EXPECT_EQ(st[i][column(sh, "diverged_baseline")], std::to_string(diverged["baseline"]));
    EXPECT_EQ(st[i][column(sh, "diverged_sslbpinn")], std::to_string(diverged["sslbpinn"]));
    EXPECT_EQ(st[i][column(sh, "n")], std::to_string(pairs));
  }
  EXPECT_NE(r.out.find("diverged: baseline " + std::to_string(diverged["baseline"])), std::string::npos) << r.out;
}

}  // namespace
