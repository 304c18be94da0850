// SPDX-License-Identifier: Apache-2.0
// The sslbpinn-sim command line: outputs, exact warm starts through weight files, bad input.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "sim_cli_run.hpp"
#include "experiment.hpp"
#include "process.hpp"
#include "report.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "temp_dir.hpp"
#include "sslbpinn/version.hpp"

namespace {

using namespace sslbpinn;
using namespace sslbpinn::simapp;
using sslbpinn::test::entries;
using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;

using sslbpinn::test::cli;
using sslbpinn::test::Cli;

void expect_bitwise_equal(const firmware::WeightSet& a, const firmware::WeightSet& b) {
  for (const auto& [x, y] : {std::pair{&a.M, &b.M}, std::pair{&a.C, &b.C}, std::pair{&a.F, &b.F}}) {
    ASSERT_EQ(x->size(), y->size());
    for (std::size_t i = 0; i < x->size(); ++i)
      ASSERT_EQ(std::bit_cast<std::uint64_t>((*x)[i]), std::bit_cast<std::uint64_t>((*y)[i])) << i;
  }
}

const firmware::WeightCounts kCounts = firmware::weight_counts(2, false);

TEST(SimCli, WeightsOutThenInReproducesTheRunBitForBit) {
  TempDir dir;
  const std::vector<std::string> common = {"--method", "sslbpinn", "--seeds", "3-3", "--duration", "0.5", "--quiet"};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  // A: seed 3's own draw. B: the same draw read from a file. Same noise (seed 3): the same run.
  firmware::write_weights(dir / "w0.toml", firmware::draw_initial_weights(3, 1.0, 2, false));
  const Cli a = cli(with({"--weights-out", (dir / "a.toml").string(), "--csv", (dir / "a.csv").string(),
                          "--summary-json", (dir / "a.json").string()}));
  ASSERT_EQ(a.code, 0) << a.err;
  const Cli b = cli(with({"--weights-in", (dir / "w0.toml").string(), "--weights-out", (dir / "b.toml").string(),
                          "--csv", (dir / "b.csv").string()}));
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(read_all(dir / "a.csv"), read_all(dir / "b.csv"));
  expect_bitwise_equal(firmware::read_weights(dir / "a.toml", kCounts), firmware::read_weights(dir / "b.toml", kCounts));

  // The file holds exactly the final weights of the run.
  firmware::RuntimeConfig cfg;
  cfg.simulation.duration = 0.5;
  RunRequest req;
  req.seed = 3;
  const RunResult ra = run_experiment(cfg, req);
  expect_bitwise_equal(firmware::read_weights(dir / "a.toml", kCounts), ra.final_weights);
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "a.json"));
  EXPECT_EQ(j["sslbpinn"]["runs"][0]["rms_C"].get<double>(), ra.metrics[Rms::C]);

  // Warm start from A's final weights: twice the same, and equal to the in-process continuation.
  const Cli c = cli(with({"--weights-in", (dir / "a.toml").string(), "--weights-out", (dir / "c.toml").string()}));
  const Cli d = cli(with({"--weights-in", (dir / "a.toml").string(), "--weights-out", (dir / "d.toml").string()}));
  ASSERT_EQ(c.code, 0) << c.err;
  ASSERT_EQ(d.code, 0) << d.err;
  const firmware::WeightSet wc = firmware::read_weights(dir / "c.toml", kCounts);
  expect_bitwise_equal(wc, firmware::read_weights(dir / "d.toml", kCounts));
  req.initial = ra.final_weights;
  expect_bitwise_equal(wc, run_experiment(cfg, req).final_weights);
  EXPECT_NE(wc.C, ra.final_weights.C);
}

TEST(SimCli, SeveralRunsWriteOneFilePerRunAndASummary) {
  TempDir dir;
  const Cli r = cli({"--seeds", "0,2", "--duration", "0.3", "--rate", "500", "--csv", (dir / "t.csv").string(),
                     "--weights-out", (dir / "w.toml").string(), "--summary-json", (dir / "s.json").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* m : {"sslbpinn", "baseline"})
    for (int s : {0, 2}) {
      const std::string stem = std::string("_") + m + "_seed" + std::to_string(s);
      const std::string csv = read_all(dir / ("t" + stem + ".csv"));
      EXPECT_EQ(csv.substr(0, csv.find('\n') + 1), firmware::csv_header(trace_layout(firmware::RuntimeConfig{})));
      EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 151);  // header + 150 ticks
      EXPECT_NO_THROW((void)firmware::read_weights(dir / ("w" + stem + ".toml"), kCounts));
    }
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "s.json"));
  for (const char* m : {"sslbpinn", "baseline"}) {
    ASSERT_EQ(j[m]["runs"].size(), 2u);
    EXPECT_EQ(j[m]["runs"][1]["seed"], 2);
    for (const char* k : {"rms_e", "rms_tau", "rms_ftilde", "rms_ftilde_avg", "rms_ftilde_des", "rms_M", "rms_C",
                          "rms_F", "rms_Etilde", "rms_skew", "projection_hits", "max_theta_norm"}) {
      EXPECT_TRUE(j[m]["runs"][0][k].is_number()) << m << " " << k;
      EXPECT_TRUE(j[m]["mean"][k].is_number()) << m << " " << k;
      EXPECT_TRUE(j[m]["sd"][k].is_number()) << m << " " << k;
    }
    const double rms_m = j[m]["runs"][0]["rms_M"].get<double>();
    EXPECT_DOUBLE_EQ(j[m]["runs"][0]["per_entry"]["rms_M"].get<double>(), rms_m / 2.0);
    const double mean_c = (j[m]["runs"][0]["rms_C"].get<double>() + j[m]["runs"][1]["rms_C"].get<double>()) / 2.0;
    EXPECT_DOUBLE_EQ(j[m]["mean"]["rms_C"].get<double>(), mean_c);
  }
  const double b = j["baseline"]["mean"]["rms_F"], s = j["sslbpinn"]["mean"]["rms_F"];
  EXPECT_DOUBLE_EQ(j["improvement_percent"]["rms_F"].get<double>(), (b - s) / b * 100.0);
  EXPECT_EQ(j["settings"]["simulation"]["rate"], 500.0);
  EXPECT_EQ(j["paper"]["baseline"]["rms_C"], 6.469);
  EXPECT_NE(r.out.find("paper (1 draw)"), std::string::npos);
  EXPECT_NE(r.out.find("|C - Phi_C|_F"), std::string::npos);
  EXPECT_NE(r.err.find("[4/4]"), std::string::npos);  // progress
}

TEST(SimCli, TheSummaryComparesThePairedSeeds) {
  TempDir dir;
  const Cli r = cli({"--seeds", "0-4", "--duration", "0.3", "--quiet", "--summary-json", (dir / "s.json").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "s.json"));
  EXPECT_EQ(j["version"], std::string(kVersion));
  for (const char* k : {"rms_C", "rms_F", "rms_M", "rms_e"}) {
    // Recomputed from the runs: per-seed improvements, their mean and t interval, better and worse.
    std::vector<double> imp;
    int better = 0, worse = 0;
    for (std::size_t i = 0; i < 5; ++i) {
      const double b = j["baseline"]["runs"][i][k].get<double>(), a = j["sslbpinn"]["runs"][i][k].get<double>();
      imp.push_back((b - a) / b * 100.0);
      better += a < b;
      worse += a > b;
    }
    double mean = 0, ss = 0;
    for (double v : imp) mean += v / 5;
    for (double v : imp) ss += (v - mean) * (v - mean);
    const double half = 2.776445 * std::sqrt(ss / 4) / std::sqrt(5.0);  // t(0.975, 4)
    const auto& per_seed = j["improvement_percent_per_seed"];
    EXPECT_NEAR(per_seed["mean"][k].get<double>(), mean, 1e-9) << k;
    EXPECT_NEAR(per_seed["ci95_low"][k].get<double>(), mean - half, 1e-5) << k;
    EXPECT_NEAR(per_seed["ci95_high"][k].get<double>(), mean + half, 1e-5) << k;
    EXPECT_EQ(j["paired_seeds"]["better"][k].get<int>(), better) << k;
    EXPECT_EQ(j["paired_seeds"]["worse"][k].get<int>(), worse) << k;
    EXPECT_TRUE(j["paired_seeds"]["wilcoxon_p"][k].is_number()) << k;
    EXPECT_TRUE(j["paired_seeds"]["sign_p"][k].is_number()) << k;
  }
  EXPECT_NE(r.out.find("per seed [95% CI]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/5 "), std::string::npos) << r.out;  // the better column
}

TEST(SimCli, PresetRemovesCoulombFrictionAndPrintsPerEntry) {
  TempDir dir;
  const Cli r = cli({"--preset", "paper-levels", "--seeds", "1", "--duration", "0.2", "--quiet", "--no-noise",
                     "--summary-json", (dir / "s.json").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "s.json"));
  EXPECT_EQ(j["settings"]["plant"]["fs1"], 0.0);
  EXPECT_EQ(j["settings"]["plant"]["fs2"], 0.0);
  EXPECT_EQ(j["settings"]["plant"]["fd1"], 5.3);
  EXPECT_TRUE(j["settings"]["simulation"]["snr_db"].is_null());
  EXPECT_NE(r.out.find("per entry"), std::string::npos);
  EXPECT_NE(r.out.find("without Coulomb"), std::string::npos);
}

TEST(SimCli, BadInputStopsWithCodeTwoAndSaysWhy) {
  TempDir dir;
  const auto expect_bad = [](std::vector<std::string> args, std::initializer_list<const char*> parts) {
    const Cli r = cli(std::move(args));
    EXPECT_EQ(r.code, kExitBadInput) << r.err;
    for (const char* p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
  };
  expect_bad({"--seeds", "3-1"}, {"--seeds \"3-1\"", "allowed"});
  expect_bad({"--method", "best"}, {"--method", "best"});
  expect_bad({"--duration", "-1"}, {"--duration", "-1", "a number in (0, 1e7] [s]"});
  expect_bad({"--rate", "nan"}, {"--rate"});
  expect_bad({"--snr-db", "60", "--no-noise"}, {"--no-noise"});
  expect_bad({"--frobnicate"}, {"frobnicate"});
  expect_bad({"--config", "/nonexistent/c.toml"}, {"/nonexistent/c.toml", "does not exist"});
  const std::string cfg = dir.write("c.toml", "[gains]\nk2 = -0.5\n").string();
  expect_bad({"--config", cfg}, {cfg.c_str(), "gains.k2", "-0.5", "a number in [0, 1e6]"});
  const std::string w = dir.write("w.toml", "[weights]\nM = [1.0]\nC = [1.0]\nF = [1.0]\n").string();
  expect_bad({"--weights-in", w}, {w.c_str(), "weights.M", "1 values", "exactly 165"});
  expect_bad({"--csv", "/nonexistent/dir/t.csv"}, {"--csv", "/nonexistent/dir"});
  ::setenv("SSLBPINN_PYTHON", "/nonexistent/python3", 1);
  expect_bad({"--plots", (dir / "p").string()}, {"/nonexistent/python3", "matplotlib"});
  ::unsetenv("SSLBPINN_PYTHON");
}

// Every flag's message states the flag, the value and the real range; every refusal is code 2.
TEST(SimCli, BadFlagValuesNameTheFlagValueAndRange) {
  struct Case {
    std::vector<std::string> args;
    std::string message;  // the whole message line
  };
  const std::string seeds_allowed =
      "; allowed: a count N (seeds 0..N-1, N in [1, 100000]), a range a-b (a <= b), or a comma list of seeds and "
      "ranges, e.g. 0,3,7-9; each seed an integer in [0, 18446744073709551615]";
  const Case cases[] = {
      {{"--seeds", "-5"}, "sslbpinn-sim: --seeds \"-5\": \"-5\" is negative or a range without its start" + seeds_allowed},
      {{"--seeds", "2.5"}, "sslbpinn-sim: --seeds \"2.5\": \"2.5\" is not an integer" + seeds_allowed},
      {{"--seeds", "3-"}, "sslbpinn-sim: --seeds \"3-\": range \"3-\" has no end" + seeds_allowed},
      {{"--duration", "nan"}, "sslbpinn-sim: --duration: nan; allowed: a number in (0, 1e7] [s]"},
      {{"--duration", "1e308"}, "sslbpinn-sim: --duration: 1e308; allowed: a number in (0, 1e7] [s]"},
      {{"--duration", "-1"}, "sslbpinn-sim: --duration: -1; allowed: a number in (0, 1e7] [s]"},
      {{"--rate", "0"}, "sslbpinn-sim: --rate: 0; allowed: a number in (0, 1e6] [Hz]"},
      {{"--rate", "fast"}, "sslbpinn-sim: --rate: fast; allowed: a number in (0, 1e6] [Hz]"},
      {{"--snr-db", "-1000"}, "sslbpinn-sim: --snr-db: -1000; allowed: a number in [0, 200] [dB]"},
      {{"--jobs", "0"}, "sslbpinn-sim: --jobs: 0; allowed: an integer in [1, 1024]"},
      {{"--jobs", "-1"}, "sslbpinn-sim: --jobs: -1; allowed: an integer in [1, 1024]"},
      {{"--csv", ""}, "sslbpinn-sim: --csv: \"\"; allowed: a file path"},
      {{"--duration", "0.0001"},
       "sslbpinn-sim: command line: simulation.duration = 1e-04; allowed: duration * rate in [1, 1e9] ticks (rate "
       "1000 Hz)"},
  };
  for (const Case& c : cases) {
    const Cli r = cli(c.args);
    EXPECT_EQ(r.code, kExitBadInput) << c.args[0];
    EXPECT_EQ(r.err, c.message + "\n");
  }
}

// Initial weights outside the projection's ball are refused, from a file and from the U(-b, b) draw.
TEST(SimCli, InitialWeightsOutsideTheProjectionBallAreRefused) {
  TempDir dir;
  firmware::WeightSet w = firmware::draw_initial_weights(0, 1.0, 2, false);
  w.F.assign(w.F.size(), 5.0);  // |theta_F| = 5 sqrt(149) = 61.03 > 50
  const std::string file = (dir / "w.toml").string();
  firmware::write_weights(file, w);
  Cli r = cli({"--weights-in", file, "--seeds", "1", "--duration", "0.1", "--quiet"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find(file + ": weights.F = |theta_F| = 61.0"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("allowed: |theta_F| <= projection.theta_bar_F = 50"), std::string::npos) << r.err;

  // U(-10, 10) over 165 values: |theta_M| is about 10 sqrt(165 / 3) = 74 > 50.
  const std::string cfg = dir.write("c.toml", "[simulation]\nweight_init_bound = 10.0\n").string();
  r = cli({"--config", cfg, "--seeds", "4-5", "--duration", "0.1", "--quiet"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("weights drawn U(-b, b) with weights.init_bound = b = 10, seed 4: weights.M = "
                       "|theta_M| = "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("projection.theta_bar_M = 50"), std::string::npos) << r.err;
  // A larger ball admits the same draw.
  const std::string wide =
      dir.write("wide.toml", "[simulation]\nweight_init_bound = 10.0\n[projection]\ntheta_bar_M = 200\n"
                             "theta_bar_C = 200\ntheta_bar_F = 200\n").string();
  r = cli({"--config", wide, "--seeds", "4-5", "--duration", "0.05", "--quiet", "--method", "baseline"});
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(SimCli, PlotsArePngFiles) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "no /usr/bin/python3 with matplotlib";
  TempDir dir;
  const Cli r = cli({"--seeds", "2", "--duration", "1", "--quiet", "--plots", (dir / "plots").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"tracking_error.png", "approximation_errors.png", "ftilde.png", "etilde.png"}) {
    const std::string png = read_all(dir / "plots" / f);
    ASSERT_GT(png.size(), 1000u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
  }
  // The time plots' data: the first seed's runs only (100 blocks of 10 ms each); the band over seeds.
  const std::string data = read_all(dir / "plots" / "plot_data.csv");
  EXPECT_EQ(std::count(data.begin(), data.end(), '\n'), 1 + 2 * 100);
  EXPECT_EQ(data.find("\nsslbpinn,1,"), std::string::npos);
  EXPECT_EQ(data.find("\nbaseline,1,"), std::string::npos);
  EXPECT_NE(data.find("\nbaseline,0,"), std::string::npos);
  const std::string bands = read_all(dir / "plots" / "plot_seeds.csv");
  EXPECT_EQ(std::count(bands.begin(), bands.end(), '\n'), 1 + 100);
  EXPECT_NE(bands.find("\n0.01,2,"), std::string::npos) << bands.substr(0, 200);
  EXPECT_EQ(read_all(dir / "plots" / "improvement_over_seeds.png").substr(1, 3), "PNG");
}

TEST(SimCli, ADirectoryGetsOneFilePerRunInside) {
  TempDir dir;
  std::filesystem::create_directories(dir / "csv");
  std::filesystem::create_directories(dir / "w");
  // "csv/" with its slash, "w" an existing directory without one.
  const Cli r = cli({"--seeds", "0,1", "--duration", "0.1", "--rate", "500", "--quiet", "--csv",
                     (dir / "csv").string() + "/", "--weights-out", (dir / "w").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(entries(dir / "csv"), (std::vector<std::string>{"baseline_seed0.csv", "baseline_seed1.csv",
                                                             "sslbpinn_seed0.csv", "sslbpinn_seed1.csv"}));
  EXPECT_EQ(entries(dir / "w"), (std::vector<std::string>{"baseline_seed0.toml", "baseline_seed1.toml",
                                                           "sslbpinn_seed0.toml", "sslbpinn_seed1.toml"}));
  const std::string csv = read_all(dir / "csv" / "baseline_seed1.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 51);  // header + 50 ticks
  EXPECT_NO_THROW((void)firmware::read_weights(dir / "w" / "sslbpinn_seed1.toml", kCounts));
  // One run into a directory: the same name scheme.
  std::filesystem::create_directories(dir / "one");
  ASSERT_EQ(cli({"--method", "sslbpinn", "--seeds", "3-3", "--duration", "0.1", "--quiet", "--csv",
                 (dir / "one").string() + "/"}).code, 0);
  EXPECT_EQ(entries(dir / "one"), std::vector<std::string>{"sslbpinn_seed3.csv"});
}

TEST(SimCli, DevicesAndDirectoriesAreRefusedBeforeTheRuns) {
  TempDir dir;
  // --duration 1000 s: had any run started, the test would take minutes and print progress.
  const auto refused = [](std::vector<std::string> args, std::initializer_list<std::string> parts) {
    for (const char* a : {"--duration", "1000"}) args.emplace_back(a);
    const Cli r = cli(std::move(args));
    EXPECT_EQ(r.code, kExitBadInput) << r.err;
    EXPECT_EQ(r.err.find("done in"), std::string::npos) << r.err;
    for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
  };
  refused({"--seeds", "2", "--weights-out", "/dev/full"},
          {"--weights-out /dev/full", "not a regular file", "a directory (DIR/"});
  for (const char* odd : {"/dev/full_sslbpinn_seed0", "/dev/full_baseline_seed1"})
    EXPECT_FALSE(std::filesystem::exists(odd)) << odd;
  refused({"--seeds", "2", "--csv", "/dev/null"}, {"--csv /dev/null", "not a regular file"});
  refused({"--method", "sslbpinn", "--seeds", "1", "--weights-out", "/dev/full"},
          {"--weights-out = \"/dev/full\"", "a character device"});
  refused({"--seeds", "1", "--summary-json", dir.path().string()}, {"--summary-json", "is a directory"});
  refused({"--seeds", "2", "--csv", (dir / "missing").string() + "/"}, {"--csv", "does not exist"});
  refused({"--seeds", "1", "--csv", "/proc/sys/t.csv"}, {"--csv", "cannot create a file in /proc/sys"});
  refused({"--method", "sslbpinn", "--seeds", "1", "--csv", (dir / "x").string(), "--summary-json", (dir / "x").string()},
          {"--summary-json", "the file of another output"});
  EXPECT_TRUE(entries(dir.path()).empty());
}

TEST(SimCli, AnOutputAnotherProcessWritesIsRefused) {
  TempDir dir;
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const auto c = firmware::OutputClaim::claim(dir / "s.json", "--summary-json", "", firmware::OutputKind::replaced);
    (void)!::write(ready[1], "x", 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  const Cli r = cli({"--seeds", "1", "--duration", "1000", "--summary-json", (dir / "s.json").string()});
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ::close(ready[0]);
  ::close(ready[1]);
  EXPECT_EQ(r.code, kExitRunFailed) << r.err;
  EXPECT_NE(r.err.find("--summary-json = \"" + (dir / "s.json").string() + "\" is in use by"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pid " + std::to_string(pid)), std::string::npos) << r.err;
}

TEST(SimCli, FullDiskKeepsThePreviousSummary) {
  TempDir dir;
  sslbpinn::test::SmallTmpfs fs(dir / "small", 64 * 1024);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << ")";
  const std::vector<std::string> args = {"--method", "sslbpinn", "--seeds", "1", "--duration", "0.1", "--quiet",
                                         "--summary-json", (fs.path() / "s.json").string()};
  ASSERT_EQ(cli(args).code, 0);
  const std::string before = read_all(fs.path() / "s.json");
  ASSERT_GT(before.size(), 1000u);
  fs.fill();
  const Cli r = cli(args);
  EXPECT_EQ(r.code, kExitRunFailed);
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_EQ(read_all(fs.path() / "s.json"), before);
  EXPECT_EQ(entries(fs.path()), (std::vector<std::string>{"filler", "s.json"}));
}

}  // namespace

namespace {
// The shipped three-link configuration: the same program on a planar arm of three joints, its
// per-joint settings in the summary, the CSV named per joint.
TEST(SimCli, ThreeLinkConfigurationRunsThePlanarArm) {
  TempDir dir;
  const std::filesystem::path config = std::filesystem::path(SSLBPINN_FW_CONFIG_DIR) / "three-link.toml";
  const std::vector<std::string> args = {"--config", config.string(), "--seeds", "1", "--duration", "0.5",
                                         "--method", "sslbpinn", "--quiet", "--summary-json",
                                         (dir / "s.json").string(), "--csv", (dir / "t.csv").string()};
  const Cli r = cli(args);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("SS-LbPINN planar 3-link simulation"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "s.json"));
  EXPECT_EQ(j["settings"]["plant"]["model"], "planar");
  EXPECT_EQ(j["settings"]["plant"]["links"].size(), 3u);
  EXPECT_EQ(j["settings"]["gains"]["xi"].size(), 3u);
  EXPECT_EQ(j["settings"]["simulation"]["q0"][2], 0.2);
  const double e = j["sslbpinn"]["runs"][0]["rms_e"];
  EXPECT_GT(e, 0.01);
  EXPECT_LT(e, 0.3);
  const std::string csv = read_all(dir / "t.csv");
  EXPECT_EQ(csv.rfind("t,q_joint1,q_joint2,q_joint3,qd_joint1", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 501);  // header + 500 ticks
}
}  // namespace
