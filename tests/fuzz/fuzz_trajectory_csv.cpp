// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the csv trajectory source (firmware/src/trajectory_csv.cpp), from the file's text
// to the spline and its limit checks.
//
// Input: one character giving the joint count ('1' to '3', any other byte modulo 3, plus one;
// the joints are shoulder, elbow and wrist), one giving what follows the last row ('l': loop,
// anything else: hold), then the file's text, e.g. "2h" + "t,shoulder,elbow\n0,0,0\n1,0.5,0\n".
// Properties: the text is either refused with a ConfigError naming the configuration file, the
// key trajectory.file and the file, or it yields rows of finite values at increasing times and a
// trajectory that passes through every row and whose every sample is finite, within the joints'
// position and velocity limits, and moves no faster than the velocity limit between samples
// (no jump anywhere, in particular at the knots and at a loop's wrap).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "trajectory_csv.hpp"

namespace fw = sslbpinn::firmware;

namespace {

constexpr const char* kSource = "fuzz.toml";
constexpr const char* kFile = "fuzz.csv";
constexpr double kPositionMax = 3.2, kVelocityMax = 20.0;

void check_error(const fw::ConfigError& e) {
  FUZZ_CHECK(e.file() == kSource, "error names file '%s'", e.file().c_str());
  FUZZ_CHECK(e.key() == "trajectory.file", "error names key '%s'", e.key().c_str());
  FUZZ_CHECK(e.value().starts_with("\"fuzz.csv\" "), "error does not name the csv file: %s", e.what());
  FUZZ_CHECK(!e.allowed().empty(), "incomplete error: %s", e.what());
}

void check_sample(const fw::Setpoint& p, int joints, double t) {
  for (int j = 0; j < joints; ++j) {
    const auto u = static_cast<std::size_t>(j);
    FUZZ_CHECK(std::isfinite(p.q[u]) && std::isfinite(p.qd[u]) && std::isfinite(p.qdd[u]),
               "joint %d at t = %.17g: q %g qd %g qdd %g", j, t, p.q[u], p.qd[u], p.qdd[u]);
    // The checks are analytic; sampling may round a value at the limit past it by a few ulps.
    FUZZ_CHECK(std::abs(p.q[u]) <= kPositionMax * (1 + 1e-12), "joint %d at t = %.17g: q = %.17g", j, t, p.q[u]);
    FUZZ_CHECK(std::abs(p.qd[u]) <= kVelocityMax * (1 + 1e-9), "joint %d at t = %.17g: qd = %.17g", j, t, p.qd[u]);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const int joints = data[0] >= '1' && data[0] <= '3' ? data[0] - '0' : data[0] % 3 + 1;
  const fw::AfterEnd after_end = data[1] == 'l' ? fw::AfterEnd::loop : fw::AfterEnd::hold;
  const std::string_view text(reinterpret_cast<const char*>(data) + 2, size - 2);
  const std::array<const char*, 3> names = {"shoulder", "elbow", "wrist"};
  std::vector<fw::JointLimitsView> limits;
  for (int j = 0; j < joints; ++j)
    limits.push_back({names[static_cast<std::size_t>(j)], -kPositionMax, kPositionMax, kVelocityMax});

  fw::CsvRows rows;
  try {
    rows = fw::parse_trajectory_csv(text, limits, kSource, kFile);
  } catch (const fw::ConfigError& e) {
    check_error(e);
    return 0;
  }
  const std::size_t count = rows.t.size();
  FUZZ_CHECK(count >= 2 && rows.line.size() == count && rows.q.size() == limits.size(), "%zu rows", count);
  for (std::size_t i = 0; i < count; ++i) {
    FUZZ_CHECK(std::isfinite(rows.t[i]), "row %zu: t = %g", i, rows.t[i]);
    FUZZ_CHECK(i == 0 || (rows.t[i] > rows.t[i - 1] && rows.line[i] > rows.line[i - 1]), "row %zu out of order", i);
    for (const std::vector<double>& q : rows.q) FUZZ_CHECK(q.size() == count && std::isfinite(q[i]), "row %zu", i);
  }

  std::unique_ptr<fw::Trajectory> tr;
  try {
    tr = fw::make_csv_trajectory(rows, after_end, limits, kSource, kFile);
  } catch (const fw::ConfigError& e) {
    check_error(e);
    return 0;
  }
  const double end = rows.t.back() - rows.t.front();
  FUZZ_CHECK(after_end == fw::AfterEnd::loop ? tr->duration() == fw::kNever : tr->duration() == end,
             "duration %g, rows span %g s", tr->duration(), end);
  fw::Setpoint p, next;
  // Through every row (the last of a loop within the closure tolerance).
  for (std::size_t i = 0; i < count; ++i) {
    const double t = rows.t[i] - rows.t.front();
    tr->sample(t, p);
    check_sample(p, joints, t);
    for (int j = 0; j < joints; ++j) {
      const auto u = static_cast<std::size_t>(j);
      FUZZ_CHECK(std::abs(p.q[u] - rows.q[u][i]) <= 1e-9, "row %zu joint %d: q = %.17g, the row %.17g", i, j, p.q[u],
                 rows.q[u][i]);
    }
  }
  // A grid over the rows and past the end, each with a neighbour a small step later: no sample
  // moves faster than velocity_max.
  constexpr int kGrid = 512;
  const double span = std::isfinite(1.25 * end) ? 1.25 * end : end, dt = std::max(end * 1e-7, 1e-9);
  for (int k = 0; k <= kGrid; ++k) {
    const double t = span / kGrid * k;
    tr->sample(t, p);
    tr->sample(t + dt, next);
    check_sample(p, joints, t);
    for (int j = 0; j < joints; ++j) {
      const auto u = static_cast<std::size_t>(j);
      const double step = (t + dt) - t;
      FUZZ_CHECK(std::abs(next.q[u] - p.q[u]) <= kVelocityMax * step * (1 + 1e-6) + 1e-12,
                 "joint %d jumps by %.17g between t = %.17g and %.17g", j, next.q[u] - p.q[u], t, t + dt);
    }
  }
  return 0;
}
