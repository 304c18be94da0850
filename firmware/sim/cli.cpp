// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim's flags, the thread pool over the runs, and where each output goes.
#include "cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "experiment.hpp"
#include "plot_script.hpp"
#include "report.hpp"
#include "run_pool.hpp"
#include "seeds.hpp"
#include "study_file.hpp"
#include "study_runner.hpp"
#include "sslbpinn/firmware/cli_checks.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "sslbpinn/version.hpp"

#ifndef SSLBPINN_PLOT_SCRIPT
#define SSLBPINN_PLOT_SCRIPT "plot_results.py"
#endif

namespace sslbpinn::simapp {
namespace {

namespace fs = std::filesystem;
using firmware::ConfigError;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Checks and locks the file of every run (run_path) before the first run starts.
void claim_run_outputs(const std::string& base, const char* flag, const char* extension,
                       const std::vector<std::pair<core::Method, std::uint64_t>>& runs,
                       std::vector<firmware::OutputClaim>& claims) {
  if (base.empty()) return;
  const bool single = runs.size() == 1;
  std::error_code ec;
  const fs::file_status st = fs::status(base, ec);
  // /dev/full and the like: one run gets a clear refusal from the claim; several runs would
  // otherwise make files such as /dev/full_sslbpinn_seed0.
  if (!single && fs::exists(st) && !fs::is_regular_file(st) && !fs::is_directory(st))
    throw BadInput(std::string(flag) + " " + base + ": not a regular file; allowed with several runs: a directory (" +
                   "DIR/, files <method>_seed<k>" + extension + " in it) or a file name FILE" + extension +
                   " (files FILE_<method>_seed<k>" + extension + " beside it)");
  for (const auto& [method, seed] : runs)
    claims.push_back(firmware::OutputClaim::claim(run_path(base, method, seed, single, extension), flag,
                                                  "command line", firmware::OutputKind::replaced));
}

}  // namespace

int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() >= 2 && args[1] == "study") return run_study_cli(args, out, err);
  if (args.size() >= 2 && args[1] == "merge") return run_merge_cli(args, out, err);
  CLI::App app{"sslbpinn-sim: the SS-LbPINN paper's two-link simulation (or a planar arm of 1 to 8 links: [plant] model = "
      "\"planar\", firmware/config/three-link.toml) and its metrics (docs/math.md, section 6).\n"
               "Runs SS-LbPINN and the baseline closed loop for each seed, prints the paper's table beside\n"
               "ours (mean +- sd over seeds) and writes the optional outputs.",
               "sslbpinn-sim"};
  std::string method = "both", seeds_text = "100", config_file, weights_in, weights_out, csv, summary_json,
              preset = "model", plots_dir;
  double duration = 0, rate = 0, snr_db = 0;
  unsigned jobs = std::max(1u, std::thread::hardware_concurrency());
  bool no_noise = false, quiet = false;

  app.add_option("--method", method, "sslbpinn, baseline or both")
      ->check(CLI::IsMember({"sslbpinn", "baseline", "both"}))
      ->capture_default_str();
  app.add_option("--seeds", seeds_text, "N (seeds 0..N-1), a range a-b, or a list like 0,3,7-9")
      ->capture_default_str();
  auto* o_duration = app.add_option("--duration", duration, "simulated time [s] (default 50)")
                         ->check(firmware::cli::number_in(firmware::kSimDurationRange));
  auto* o_rate = app.add_option("--rate", rate, "controller rate [Hz] (default 1000)")
                     ->check(firmware::cli::number_in(firmware::kSimRateRange));
  auto* o_snr = app.add_option("--snr-db", snr_db, "measurement noise SNR [dB] (default 60)")
                    ->check(firmware::cli::number_in(firmware::kSnrDbRange));
  auto* o_nonoise = app.add_flag("--no-noise", no_noise, "noise-free measurements");
  o_snr->excludes(o_nonoise);
  const CLI::Validator path = firmware::cli::path();
  app.add_option("--config", config_file, "TOML file: [gains] [projection] [options] [plant] [simulation]")
      ->check(path);
  app.add_option("--weights-in", weights_in, "initial weights (TOML [weights]); the seed then drives only noise")
      ->check(path);
  app.add_option("--weights-out", weights_out,
                 "final weights (TOML); several runs: <stem>_<method>_seed<k><ext>; DIR/: DIR/<method>_seed<k>.toml")
      ->check(path);
  app.add_option("--csv", csv, "per-tick trace; several runs: <stem>_<method>_seed<k><ext>; DIR/: DIR/<method>_seed<k>.csv")
      ->check(path);
  app.add_option("--summary-json", summary_json, "metrics per method and seed, across-seed statistics")
      ->check(path);
  app.add_option("--preset", preset,
                 "model: the plant as stated (default); paper-levels: no Coulomb friction (fs1 = fs2 = 0) and "
                 "per-entry RMS in the table")
      ->check(CLI::IsMember({"model", "paper-levels"}))
      ->capture_default_str();
  app.add_option("--plots", plots_dir, "directory for PNG plots (needs /usr/bin/python3 with matplotlib)")
      ->check(path);
  app.add_option("--jobs", jobs, "worker threads (default: all cores)")
      ->check(firmware::cli::integer_in(1, 1024))
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress on stderr");
  app.set_version_flag("--version", std::string(kVersion), "print the version and exit");

  app.footer(
      "Precedence: built-in defaults < --config < --preset < flags (see firmware/config/paper.toml).\n"
      "Initial weights: U(-1, 1) from std::mt19937_64(seed), drawn in the order M, C, F, G, the same for\n"
      "both methods; the noise uses a separate stream (splitmix64 of the seed). With --weights-in every\n"
      "run starts from the file and the seed drives only the noise.\n"
      "--csv columns: t, q1, q2, qd1, qd2, q_d1, q_d2, e1, e2, r1, r2, tau1, tau2, theta_M, theta_C, theta_F,\n"
      "then e, tau, ftilde, ftilde_avg, ftilde_des, M, C, F (norms), Etilde, skew (signed); the summary's\n"
      "rms_<name> is the RMS of column <name>. One run: exactly FILE; several: <stem>_<method>_seed<k><ext>;\n"
      "a directory (DIR/): DIR/<method>_seed<k>.csv (.toml). Outputs are checked and locked before the first\n"
      "run and replaced atomically (temporary file, fsync, rename); devices and FIFOs are refused.\n"
      "Exit codes: 0 success, 1 a run or an output failed, 2 bad input.\n"
      "Studies (sweeps over configuration keys, seeds and methods, with statistics; docs/studies.md):\n"
      "  sslbpinn-sim study FILE.toml [--out DIR] [--shard I/N] [--jobs J] [--plots]   (--help for more)\n"
      "  sslbpinn-sim merge FILE.toml [--out DIR] [--plots] [--results SHARD.csv ...]");

  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::CallForVersion&) {
    out << "sslbpinn-sim " << kVersion << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    err << "sslbpinn-sim: " << e.what() << "\n";
    return kExitBadInput;
  }

  Summary summary;
  std::vector<firmware::OutputClaim> claims;  // every output file, locked until the program ends
  std::optional<firmware::WeightSet> initial;
  fs::path python, script;
  try {
    // Defaults, then the config file, then the preset, then the flags; validated once, after them.
    firmware::RuntimeConfig cfg;
    if (!config_file.empty()) cfg = firmware::read_config_file(config_file);
    const bool overridden = preset == "paper-levels" || *o_duration || *o_rate || *o_snr || no_noise;
    if (preset == "paper-levels") {
      if (cfg.plant.kind != sim::ArmModelKind::two_link)
        throw BadInput("--preset paper-levels: the paper's two-link arm (plant.model = \"two-link\"), not plant.model = \"" +
                       std::string(firmware::to_string(cfg.plant.kind)) + "\"");
      cfg.plant.two_link.fs1 = cfg.plant.two_link.fs2 = 0.0;
    }
    if (*o_duration) cfg.simulation.duration = duration;
    if (*o_rate) cfg.simulation.rate = rate;
    if (*o_snr) {
      cfg.simulation.snr_db = snr_db;
      cfg.simulation.noise = true;
    }
    if (no_noise) cfg.simulation.noise = false;
    const std::string source = config_file.empty() ? std::string("command line")
                               : overridden        ? config_file + " with the command line"
                                                   : config_file;
    firmware::validate(cfg, source);
    check_trajectory(cfg, source);

    try {
      summary.seeds = parse_seeds(seeds_text);
    } catch (const std::invalid_argument& e) {
      throw BadInput(e.what());
    }
    if (method == "sslbpinn" || method == "both") summary.methods.push_back(core::Method::sslbpinn);
    if (method == "baseline" || method == "both") summary.methods.push_back(core::Method::baseline);
    // The initial weights, read or drawn, must lie inside the projection's ball.
    if (!weights_in.empty()) {
      initial = firmware::read_weights(weights_in, firmware::weight_counts(cfg.plant.joints(), cfg.controller.gravity_net,
                                                                                   cfg.controller.network));
      firmware::check_within_projection(*initial, cfg.controller, weights_in);
    } else {
      check_initial_weights(cfg, summary.seeds, source);
    }

    std::vector<std::pair<core::Method, std::uint64_t>> runs;
    for (std::uint64_t s : summary.seeds)
      for (core::Method m : summary.methods) runs.emplace_back(m, s);
    claim_run_outputs(weights_out, "--weights-out", ".toml", runs, claims);
    claim_run_outputs(csv, "--csv", ".csv", runs, claims);
    if (!summary_json.empty())
      claims.push_back(firmware::OutputClaim::claim(summary_json, "--summary-json", "command line",
                                                    firmware::OutputKind::replaced));
    if (!plots_dir.empty()) {
      try {
        const PlotScript ps = find_plot_script(SSLBPINN_PLOT_SCRIPT, "SSLBPINN_PLOT_SCRIPT", "--plots");
        python = ps.python;
        script = ps.script;
      } catch (const PlotError& e) {
        throw BadInput(e.what());
      }
      std::error_code ec;
      fs::create_directories(plots_dir, ec);
      if (ec || !fs::is_directory(plots_dir))
        throw BadInput("--plots " + plots_dir + ": cannot create the directory (" + ec.message() + ")");
    }
    summary.config = cfg;
  } catch (const ConfigError& e) {
    err << "sslbpinn-sim: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const BadInput& e) {
    err << "sslbpinn-sim: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const firmware::LockBusy& e) {
    err << "sslbpinn-sim: " << e.what() << "\n";
    return kExitRunFailed;
  } catch (const std::system_error& e) {  // a lock that could not be made
    err << "sslbpinn-sim: " << e.what() << "\n";
    return kExitRunFailed;
  }
  summary.preset = preset;
  summary.config_file = config_file;
  summary.weights_in = weights_in;
  summary.per_entry_table = preset == "paper-levels";

  // One job per (seed, method); results land in their slot, so the order never depends on timing.
  struct Job {
    core::Method method;
    std::uint64_t seed;
  };
  std::vector<Job> jobs_list;
  for (std::uint64_t s : summary.seeds)
    for (core::Method m : summary.methods) jobs_list.push_back({m, s});
  const bool single = jobs_list.size() == 1;
  // Plot rows are means over 10 ms blocks (5000 points for 50 s).
  const long plot_block = std::max(1L, std::lround(0.01 * summary.config.simulation.rate));
  summary.runs.resize(jobs_list.size());
  summary.threads = static_cast<unsigned>(std::min<std::size_t>(jobs, jobs_list.size()));

  std::mutex mu;
  std::size_t done = 0;
  const bool tty = isatty(STDERR_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  const std::string provenance_base = "sslbpinn-sim final weights: " +
                                      firmware::format_double(summary.config.simulation.duration) + " s at " +
                                      firmware::format_double(summary.config.simulation.rate) + " Hz, preset " + preset;

  const auto job = [&](std::size_t i) {
        RunRequest req;
        req.method = jobs_list[i].method;
        req.seed = jobs_list[i].seed;
        req.initial = initial;
        req.trace = !csv.empty();
        req.plot_block_ticks = plots_dir.empty() ? 0 : plot_block;
        RunResult r = run_experiment(summary.config, req);
        if (!csv.empty())
          write_trace_csv(run_path(csv, r.method, r.seed, single, ".csv"), r, trace_layout(summary.config));
        r.trace = {};
        r.trace.shrink_to_fit();
        if (!weights_out.empty())
          firmware::write_weights(run_path(weights_out, r.method, r.seed, single, ".toml"), r.final_weights,
                                  provenance_base + ", method " + std::string(firmware::to_string(r.method)) +
                                      ", seed " + std::to_string(r.seed) +
                                      (weights_in.empty() ? "" : ", initial weights " + weights_in));
        std::lock_guard lock(mu);
        summary.runs[i] = std::move(r);
        ++done;
        if (!quiet) {
          char buf[160];
          std::snprintf(buf, sizeof buf, "%s[%zu/%zu] %-8s seed %llu done in %.2f s", tty ? "\r" : "", done,
                        jobs_list.size(), std::string(firmware::to_string(jobs_list[i].method)).c_str(),
                        static_cast<unsigned long long>(jobs_list[i].seed), summary.runs[i].wall_seconds);
          err << buf << (tty ? "" : "\n") << std::flush;
        }
  };
  const std::optional<PoolFailure> failure = run_pool(jobs_list.size(), summary.threads, job);
  if (!quiet && tty) err << "\n";
  summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (failure) {
    try {
      std::rethrow_exception(failure->error);
    } catch (const std::exception& e) {
      err << "sslbpinn-sim: run failed: " << e.what() << "\n";
    }
    return kExitRunFailed;
  }

  print_table(out, summary);
  try {
    if (!summary_json.empty()) write_summary_json(summary_json, summary);
    if (!plots_dir.empty()) {
      const fs::path data = fs::path(plots_dir) / "plot_data.csv";
      write_plot_csv(data, summary.runs);
      write_seed_band_csv(fs::path(plots_dir) / "plot_seeds.csv", summary.runs);
      std::vector<std::string> cmd = {python.string(), script.string(), data.string(), plots_dir,
                                      "--preset", preset};
      if (spawn_wait(cmd) != 0) {
        err << "sslbpinn-sim: the plot script " << script.string() << " failed\n";
        return kExitRunFailed;
      }
      if (!quiet) err << "plots written to " << plots_dir << "\n";
    }
  } catch (const std::exception& e) {
    err << "sslbpinn-sim: " << e.what() << "\n";
    return kExitRunFailed;
  }
  for (const RunResult& r : summary.runs)
    for (double v : r.metrics.rms)
      if (!std::isfinite(v)) {
        err << "sslbpinn-sim: a metric is not finite (method " << firmware::to_string(r.method) << ", seed "
            << r.seed << ")\n";
        return kExitRunFailed;
      }
  return 0;
}

}  // namespace sslbpinn::simapp
