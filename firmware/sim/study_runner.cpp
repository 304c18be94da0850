// SPDX-License-Identifier: Apache-2.0
// The study's thread pool, its resume and shards, and the end of a study or a merge.
#include "study_runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <ostream>
#include <regex>
#include <set>
#include <system_error>
#include <thread>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "plot_script.hpp"
#include "run_pool.hpp"
#include "study_file.hpp"
#include "study_report.hpp"
#include "study_results.hpp"
#include "sslbpinn/firmware/cli_checks.hpp"
#include "sslbpinn/firmware/output_file.hpp"

#ifndef SSLBPINN_STUDY_PLOT_SCRIPT
#define SSLBPINN_STUDY_PLOT_SCRIPT "plot_study.py"
#endif

namespace sslbpinn::simapp {
namespace {

namespace fs = std::filesystem;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Shard {
  unsigned index = 1, count = 1;
};

Shard parse_shard(const std::string& text) {
  unsigned i = 0, n = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%u/%u%c", &i, &n, &tail) != 2 || n < 1 || n > 100000 || i < 1 || i > n)
    throw BadInput("--shard " + firmware::shorten_echo(text) + ": allowed: I/N with 1 <= I <= N <= 100000 (e.g. 2/4)");
  return {i, n};
}

fs::path results_file(const fs::path& dir, const Shard& sh) {
  if (sh.count == 1) return dir / "results.csv";
  return dir / ("results.shard-" + std::to_string(sh.index) + "-of-" + std::to_string(sh.count) + ".csv");
}

fs::path default_out(const fs::path& study) { return "study-" + study.stem().string(); }

void make_out_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw BadInput("--out " + dir.string() + ": cannot create the directory (" + ec.message() + ")");
}

std::string seconds_text(double s) {
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%.0f min %02.0f s", std::floor(s / 60), std::fmod(s, 60));
  else std::snprintf(buf, sizeof buf, "%.0f h %02.0f min", std::floor(s / 3600), std::floor(std::fmod(s, 3600) / 60));
  return buf;
}

// Runs done, elapsed time and the remaining time at the rate of this start's runs.
class Progress {
 public:
  Progress(std::ostream& err, std::size_t total, std::size_t done_before, bool quiet)
      : err_(err), total_(total), done_(done_before), before_(done_before), quiet_(quiet),
        tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()) {}

  void run_done() {
    ++done_;
    if (quiet_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const std::size_t now = done_ - before_;
    const double eta = elapsed / static_cast<double>(now) * static_cast<double>(total_ - done_);
    const std::size_t step = std::max<std::size_t>(1, total_ / 10);
    if (!tty_ && done_ != total_ && done_ % step != 0) return;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * static_cast<double>(done_) / static_cast<double>(total_));
    std::string bar = std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(kWidth - filled), '.');
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s[%s] %zu/%zu runs, %s, ETA %s   ", tty_ ? "\r" : "", bar.c_str(), done_, total_,
                  seconds_text(elapsed).c_str(), done_ == total_ ? "0 s" : seconds_text(eta).c_str());
    err_ << buf << (tty_ ? "" : "\n") << std::flush;
  }
  void finish() {
    if (!quiet_ && tty_ && done_ > before_) err_ << '\n';
  }

 private:
  std::ostream& err_;
  std::size_t total_, done_, before_;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_;
};

// Statistics, table and plots of a complete set of rows (a whole study, or merged shards).
int finish_study(const Study& s, const std::vector<StudyRow>& rows, const fs::path& dir,
                 const std::optional<PlotScript>& plot, std::ostream& out, std::ostream& err, bool quiet) {
  const std::vector<PointStatistics> st = study_statistics(s, rows);
  const fs::path stats = dir / "statistics.csv";
  write_statistics_csv(stats, s, st);
  print_study_table(out, s, st);
  if (!quiet) err << "results: " << (dir / "results.csv").string() << ", statistics: " << stats.string() << "\n";
  if (plot) {
    const fs::path png = dir / (s.file.stem().string() + ".png");
    std::string metrics;
    for (const std::string& m : s.plot.metrics) metrics += (metrics.empty() ? "" : ",") + m;
    std::vector<std::string> cmd = {plot->python.string(), plot->script.string(), stats.string(), png.string(),
                                    "--x", s.plot.x, "--metrics", metrics, "--title", s.title};
    if (s.plot.log_x) cmd.emplace_back("--log-x");
    if (spawn_wait(cmd) != 0) {
      err << "sslbpinn-sim: the plot script " << plot->script.string() << " failed\n";
      return kExitRunFailed;
    }
    if (!quiet) err << "plot: " << png.string() << "\n";
  }
  return 0;
}

// The parsed command line shared by study and merge.
struct Common {
  std::string file, out;
  bool plots = false, quiet = false;
};

void add_common(CLI::App& app, Common& c) {
  app.add_option("FILE", c.file, "the study file (TOML; docs/studies.md)")->required()->check(CLI::ExistingFile);
  app.add_option("--out", c.out, "directory of the results, statistics and plot (default: study-<FILE's stem>)")
      ->check(firmware::cli::path());
  app.add_flag("--plots", c.plots, "write DIR/<FILE's stem>.png (needs python3 with matplotlib)");
  app.add_flag("--quiet", c.quiet, "no progress on stderr");
}

// Parses, then runs `body`; every refusal before a run is exit code 2, a failure after it 1.
template <typename Body>
int guarded(CLI::App& app, const std::vector<std::string>& args, std::ostream& out, std::ostream& err, Body body) {
  std::vector<const char*> argv;
  argv.push_back(args[0].c_str());
  for (std::size_t i = 2; i < args.size(); ++i) argv.push_back(args[i].c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    err << "sslbpinn-sim " << args[1] << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    return body();
  } catch (const BadInput& e) {
    err << "sslbpinn-sim " << args[1] << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const PlotError& e) {
    err << "sslbpinn-sim " << args[1] << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const firmware::LockBusy& e) {
    err << "sslbpinn-sim " << args[1] << ": " << e.what() << "\n";
    return kExitRunFailed;
  } catch (const std::exception& e) {
    err << "sslbpinn-sim " << args[1] << ": " << e.what() << "\n";
    return kExitRunFailed;
  }
}

Study load_or_refuse(const std::string& file) {
  try {
    return load_study(file);
  } catch (const StudyError& e) {
    throw BadInput(e.what());
  }
}

std::string run_name(const Study& s, const StudyRun& r) {
  return s.describe(s.points[r.point]) + ", seed " + std::to_string(r.seed) + ", " +
         std::string(firmware::to_string(r.method));
}

}  // namespace

int run_study_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"sslbpinn-sim study: runs every point of a study's grid for each seed and method, on all cores,\n"
               "appending one row per finished run to DIR/results.csv (a stopped study resumes where it was and\n"
               "never repeats a finished run), then writes DIR/statistics.csv and prints the comparison.",
               "sslbpinn-sim study"};
  Common c;
  std::string shard_text;
  unsigned jobs = std::max(1u, std::thread::hardware_concurrency());
  add_common(app, c);
  app.add_option("--shard", shard_text,
                 "I/N: run only every N-th run from the I-th, into DIR/results.shard-I-of-N.csv (join with merge)");
  app.add_option("--jobs", jobs, "worker threads (default: all cores)")
      ->check(firmware::cli::integer_in(1, 1024))
      ->capture_default_str();
  app.footer("Exit codes: 0 success, 1 a run or an output failed, 2 bad input (the study file, the command line).\n"
             "Every point's configuration is built and checked before the first run.");
  return guarded(app, args, out, err, [&]() -> int {
    const Shard shard = shard_text.empty() ? Shard{} : parse_shard(shard_text);
    const Study s = load_or_refuse(c.file);
    const fs::path dir = c.out.empty() ? default_out(c.file) : fs::path(c.out);
    std::optional<PlotScript> plot;
    if (c.plots && shard.count == 1)
      plot = find_plot_script(SSLBPINN_STUDY_PLOT_SCRIPT, "SSLBPINN_STUDY_PLOT_SCRIPT", "--plots");
    make_out_dir(dir);
    const fs::path file = results_file(dir, shard);
    const firmware::OutputClaim claim =
        firmware::OutputClaim::claim(file, "--out", "command line", firmware::OutputKind::replaced);
    const std::vector<StudyRun> plan = shard_runs(s, shard.index, shard.count);
    ResultsRead done;
    try {
      done = read_results(file, s);
    } catch (const StudyError& e) {
      throw BadInput(e.what());
    }
    std::set<std::tuple<std::size_t, std::uint64_t, int>> finished;
    for (const StudyRow& r : done.rows) {
      if (std::find(plan.begin(), plan.end(), r.run) == plan.end())
        throw BadInput(file.string() + ": holds the run " + run_name(s, r.run) + ", which is not one of shard " +
                       std::to_string(shard.index) + "/" + std::to_string(shard.count) + "'s runs");
      finished.emplace(r.run.point, r.run.seed, static_cast<int>(r.run.method));
    }
    std::vector<StudyRun> todo;
    for (const StudyRun& r : plan)
      if (!finished.contains({r.point, r.seed, static_cast<int>(r.method)})) todo.push_back(r);

    if (!c.quiet) {
      err << s.title << ": " << s.points.size() << " point(s) x " << s.seeds.size() << " seed(s) x " << s.methods.size()
          << " method(s) = " << study_runs(s).size() << " runs";
      if (shard.count > 1) err << "; shard " << shard.index << "/" << shard.count << ": " << plan.size() << " runs";
      err << "\n";
      if (!done.rows.empty() || done.partial_row)
        err << "resuming from " << file.string() << ": " << done.rows.size() << " run(s) done, " << todo.size()
            << " to run" << (done.partial_row ? " (an unfinished last row is dropped and its run done again)" : "")
            << "\n";
    }
    std::vector<StudyRow> rows = done.rows;
    {
      ResultsAppender appender(file, s, done.complete_bytes);
      Progress progress(err, plan.size(), done.rows.size(), c.quiet);
      std::mutex mu;
      bool append_failed = false;
      const std::optional<PoolFailure> failure = run_pool(todo.size(), jobs, [&](std::size_t i) {
        RunRequest rq;
        rq.method = todo[i].method;
        rq.seed = todo[i].seed;
        const RunResult r = run_experiment(s.points[todo[i].point].config, rq);
        // A run that diverged is a result like any other (statistics count it apart).
        StudyRow row{todo[i], r.metrics};
        const std::string text = row_text(s, row);
        std::lock_guard lock(mu);
        if (append_failed) return;  // after a failed append the file ends in a partial row
        try {
          appender.append(text);
        } catch (...) {
          append_failed = true;
          throw;
        }
        rows.push_back(row);
        progress.run_done();
      });
      progress.finish();
      if (failure) {
        try {
          std::rethrow_exception(failure->error);
        } catch (const std::exception& e) {
          err << "sslbpinn-sim study: run " << run_name(s, todo[failure->index]) << " failed: " << e.what() << "; the " << rows.size()
              << " finished run(s) are kept in " << file.string() << " and a new start resumes from them\n";
        }
        return kExitRunFailed;
      }
    }
    // Every run is in: the file in the study's order, the same whatever order the runs finished in.
    rows = in_order(std::move(rows), plan);
    write_results(file, s, rows);
    if (shard.count > 1) {
      if (!c.quiet)
        err << "shard " << shard.index << "/" << shard.count << " done: " << rows.size() << " runs in " << file.string()
            << "; when every shard is done: sslbpinn-sim merge " << c.file << " --out " << dir.string() << "\n";
      return 0;
    }
    return finish_study(s, rows, dir, plot, out, err, c.quiet);
  });
}

int run_merge_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"sslbpinn-sim merge: joins the results of a study's shards (sslbpinn-sim study --shard I/N) into\n"
               "DIR/results.csv, the same file one unsharded run writes, then its statistics and plot.",
               "sslbpinn-sim merge"};
  Common c;
  std::vector<std::string> inputs;
  add_common(app, c);
  app.add_option("--results", inputs, "the shards' results files (default: DIR/results.shard-*-of-*.csv)")
      ->check(CLI::ExistingFile);
  app.footer("Every run of the study must be in exactly one of the files.\n"
             "Exit codes: 0 success, 1 an output failed, 2 bad input (missing, repeated or foreign runs).");
  return guarded(app, args, out, err, [&]() -> int {
    const Study s = load_or_refuse(c.file);
    const fs::path dir = c.out.empty() ? default_out(c.file) : fs::path(c.out);
    std::vector<fs::path> files(inputs.begin(), inputs.end());
    if (files.empty()) {
      std::error_code ec;
      const std::regex shard_name(R"(results\.shard-[0-9]+-of-[0-9]+\.csv)");
      for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
        if (std::regex_match(e.path().filename().string(), shard_name)) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      if (files.empty())
        throw BadInput("no shard results in " + dir.string() + " (results.shard-I-of-N.csv); allowed: --results FILE ...");
    }
    std::optional<PlotScript> plot;
    if (c.plots) plot = find_plot_script(SSLBPINN_STUDY_PLOT_SCRIPT, "SSLBPINN_STUDY_PLOT_SCRIPT", "--plots");
    make_out_dir(dir);
    std::vector<StudyRow> rows;
    std::map<std::tuple<std::size_t, std::uint64_t, int>, fs::path> owner;
    for (const fs::path& f : files) {
      ResultsRead r;
      try {
        r = read_results(f, s);
      } catch (const StudyError& e) {
        throw BadInput(e.what());
      }
      if (r.partial_row)
        throw BadInput(f.string() + ": ends in an unfinished row (its shard was stopped); run the shard again to finish it");
      for (const StudyRow& row : r.rows) {
        const auto [it, fresh] = owner.emplace(std::tuple(row.run.point, row.run.seed, static_cast<int>(row.run.method)), f);
        if (!fresh)
          throw BadInput(f.string() + ": the run " + run_name(s, row.run) + " is also in " + it->second.string() +
                         "; allowed: each run in one shard");
        rows.push_back(row);
      }
    }
    const std::vector<StudyRun> all = study_runs(s);
    std::size_t missing = 0;
    std::string first_missing;
    for (const StudyRun& r : all)
      if (!owner.contains({r.point, r.seed, static_cast<int>(r.method)}) && missing++ == 0) first_missing = run_name(s, r);
    if (missing > 0)
      throw BadInput(std::to_string(missing) + " of the study's " + std::to_string(all.size()) +
                     " runs are in none of the " + std::to_string(files.size()) + " file(s), the first: " + first_missing +
                     " (a shard not run or not finished?)");
    const fs::path file = dir / "results.csv";
    const firmware::OutputClaim claim =
        firmware::OutputClaim::claim(file, "--out", "command line", firmware::OutputKind::replaced);
    rows = in_order(std::move(rows), all);
    write_results(file, s, rows);
    if (!c.quiet) err << "merged " << files.size() << " file(s): " << rows.size() << " runs\n";
    return finish_study(s, rows, dir, plot, out, err, c.quiet);
  });
}

}  // namespace sslbpinn::simapp
