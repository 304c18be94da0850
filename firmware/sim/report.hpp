// SPDX-License-Identifier: Apache-2.0
// What a set of runs produces: the printed table, the summary JSON, per-run CSV traces and the
// decimated CSV the plot script reads.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "experiment.hpp"
#include "sslbpinn/firmware/tick_csv.hpp"

namespace sslbpinn::simapp {

struct Summary {
  std::vector<core::Method> methods;
  std::vector<std::uint64_t> seeds;
  std::string preset;       // "model" (as stated) or "paper-levels"
  std::string config_file;  // empty: built-in defaults
  std::string weights_in;   // empty: U(-b, b) from the seed
  bool per_entry_table = false;
  firmware::RuntimeConfig config;
  std::vector<RunResult> runs;  // metrics only (traces dropped)
  double wall_seconds = 0.0;
  unsigned threads = 1;
};

// A directory (one that exists, or a path ending in '/'): <method>_seed<k><extension_in_directory>
// inside it, for one run or many. Otherwise FILE itself for a single run, and
// <stem>_<method>_seed<k><ext> beside it for several.
[[nodiscard]] bool names_directory(const std::filesystem::path& base);
[[nodiscard]] std::filesystem::path run_path(const std::filesystem::path& base, core::Method method,
                                             std::uint64_t seed, bool single_run,
                                             std::string_view extension_in_directory = "");

// Column names of the per-tick CSV (one name per column, the summary's names without "rms_").
[[nodiscard]] firmware::CsvLayout trace_layout(const firmware::RuntimeConfig& config);
// The files are replaced atomically (firmware/output_file.hpp); errors are ConfigError naming them.
void write_trace_csv(const std::filesystem::path& file, const RunResult& run, const firmware::CsvLayout& layout);

// Block means of the norms of the first seed's runs (one row per block), for plot_results.py's
// time plots.
void write_plot_csv(const std::filesystem::path& file, const std::vector<RunResult>& runs);
// Per block, over the seeds both methods ran: mean and sd of baseline - SS-LbPINN of |M - Phi_M|,
// |C - Phi_C|, |F - Phi_F| and |f~| (averaged qdd); a few hundred KB for any number of seeds.
void write_seed_band_csv(const std::filesystem::path& file, const std::vector<RunResult>& runs);

void write_summary_json(const std::filesystem::path& file, const Summary& s);

// The paper's values beside ours (mean +- sd over seeds) and the improvements.
void print_table(std::ostream& out, const Summary& s);

}  // namespace sslbpinn::simapp
