// SPDX-License-Identifier: Apache-2.0
// The csv trajectory source: the file's text parsed into rows, and the C2 spline through them
// (docs/trajectories.md). Separate from the file's reading so that the fuzz target
// (tests/fuzz/fuzz_trajectory_csv.cpp) drives the same code from memory.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/firmware/trajectory.hpp"

namespace sslbpinn::firmware {

// The data rows of a trajectory file, columns in the order of the joints' limits.
struct CsvRows {
  std::vector<double> t;               // [s] the time column as written, strictly increasing
  std::vector<int> line;               // 1-based line of each row in the file
  std::vector<std::vector<double>> q;  // [rad] q[joint][row]
};

// Parses `text`: '#' comment and blank lines skipped; a header of t and every joint's name once,
// in any order; at least two rows of finite numbers with increasing times. Throws ConfigError
// (source, "trajectory.file", "\"<file>\" line L ...", allowed) naming the line, joint and value.
[[nodiscard]] CsvRows parse_trajectory_csv(std::string_view text, std::span<const JointLimitsView> limits,
                                           const std::string& source, const std::string& file);

// The spline trajectory through `rows` (after_end hold: at rest at both ends; loop: periodic,
// the last row equal to the first), refused with ConfigError where a row or any point of the
// spline between rows leaves a joint's position or velocity limits.
[[nodiscard]] std::unique_ptr<Trajectory> make_csv_trajectory(const CsvRows& rows, AfterEnd after_end,
                                                              std::span<const JointLimitsView> limits,
                                                              const std::string& source, const std::string& file);

}  // namespace sslbpinn::firmware
