// SPDX-License-Identifier: Apache-2.0
// A study file: a base configuration, axes over any of its keys, seeds and methods; the grid of
// points it spans, each point's configuration built and checked before any run
// (docs/studies.md, "The study file").
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/core/controller_config.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"

namespace sslbpinn::simapp {

// A study file that cannot be run: names the file, the key or axis and the value.
struct StudyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One axis: one configuration key (or several set together) and its values.
struct StudyAxis {
  std::string name;                 // column name: `name`, or the key(s) joined by "+"
  std::vector<std::string> keys;    // "simulation.rate", or the pseudo-key "preset"
  std::vector<std::string> labels;  // one per value, as written in the file
  std::vector<std::string> texts;   // one per value: "key = value" lines, the text its points' ids hash
  std::vector<double> x;            // one per value: its position on a plot
};

struct StudyPoint {
  std::size_t index = 0;
  std::vector<std::size_t> values;  // per axis, the index of its value
  std::string id;                   // 16 hex digits: hash of every configuration text the point reads
  firmware::RuntimeConfig config;   // validated
};

struct StudyPlot {
  std::string x;  // the axis along x
  bool log_x = false;
  std::vector<std::string> metrics;  // names of run_metrics.hpp (e, tau, ftilde, ..., skew)
};

struct Study {
  std::filesystem::path file;
  std::string title;
  std::vector<std::uint64_t> seeds;
  std::vector<core::Method> methods;  // sslbpinn first
  std::vector<StudyAxis> axes;
  std::vector<StudyPoint> points;     // the grid, the last axis varying fastest
  StudyPlot plot;
  // A run whose RMS tracking error exceeds this [rad], or with a metric that is not finite, has
  // diverged: it is kept in the results, counted, and left out of the comparisons with its pair.
  double diverged_e = 1.0;

  // Text of a point's value on each axis, "simulation.rate = 500, preset = \"model\"".
  [[nodiscard]] std::string describe(const StudyPoint& p) const;
};

// Reads the study, builds and validates every point's configuration (the trajectory built and the
// seeds' initial weights checked against the projection, as sslbpinn-sim does for one run). Throws
// StudyError before any run for an unknown key, an empty or repeated axis, a value the
// configuration refuses (naming the axis and the value), a bad seed list or method.
[[nodiscard]] Study load_study(const std::filesystem::path& file);
// The same from the file's text; `file` names it in messages and anchors a relative `base`.
[[nodiscard]] Study parse_study(std::string_view text, const std::filesystem::path& file);

// One run of a study: the point, the seed and the method.
struct StudyRun {
  std::size_t point = 0;
  std::uint64_t seed = 0;
  core::Method method = core::Method::sslbpinn;
  friend bool operator==(const StudyRun&, const StudyRun&) = default;
};

// Every run, in the results file's order: by point, then seed, then method (sslbpinn first).
[[nodiscard]] std::vector<StudyRun> study_runs(const Study& s);

// The runs of shard `shard` (1-based) of `shards`: every shards-th run of study_runs, from the
// shard-th; the shards are disjoint and together hold every run.
[[nodiscard]] std::vector<StudyRun> shard_runs(const Study& s, unsigned shard, unsigned shards);

// Checks the initial weights of every seed against the configuration's projection ball (U(-b, b)
// with weights.init_bound = b), as every run draws them; throws ConfigError naming the seed.
void check_initial_weights(const firmware::RuntimeConfig& config, const std::vector<std::uint64_t>& seeds,
                           const std::string& source);

}  // namespace sslbpinn::simapp
