// SPDX-License-Identifier: Apache-2.0
// Trajectory sources: the quintic segment and its shortest duration, every source's values,
// continuity and derivatives, the refusals at load (naming the row or waypoint, the joint and the
// value), the summary, and sample() without allocation.
#include "sslbpinn/firmware/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "counting_new.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "temp_dir.hpp"

namespace {

using namespace sslbpinn::firmware;
using sslbpinn::test::TempDir;
using sslbpinn::testing::g_allocations;
using sslbpinn::testing::g_counting;

const std::string kSource = "fw.toml";

std::vector<JointLimitsView> two_joints(double position_max = 3.2, double velocity_max = 20.0) {
  return {{"shoulder", -position_max, position_max, velocity_max}, {"elbow", -position_max, position_max, velocity_max}};
}

TrajectoryConfig config_of(TrajectorySource source) {
  TrajectoryConfig c;
  c.source = source;
  return c;
}

Setpoint at(Trajectory& tr, double t) {
  Setpoint p;
  tr.sample(t, p);
  return p;
}

// Runs `build`, which must throw ConfigError naming kSource and `key` whose message holds every
// part of `parts`.
void expect_refused(const std::function<void()>& build, const std::string& key,
                    std::initializer_list<std::string> parts) {
  try {
    build();
    ADD_FAILURE() << "accepted; expected a refusal of " << key;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), kSource) << e.what();
    EXPECT_EQ(e.key(), key) << e.what();
    for (const std::string& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
        << "'" << part << "' not in: " << e.what();
  }
}

// The largest change of q, qd and qdd of any joint across [t - dt/2, t + dt/2].
struct Jump {
  double q = 0.0, qd = 0.0, qdd = 0.0;
};
Jump jump_at(Trajectory& tr, double t, double dt = 1e-6) {
  const Setpoint a = at(tr, t - 0.5 * dt), b = at(tr, t + 0.5 * dt);
  Jump j;
  for (int k = 0; k < tr.joints(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    j.q = std::max(j.q, std::abs(b.q[u] - a.q[u]));
    j.qd = std::max(j.qd, std::abs(b.qd[u] - a.qd[u]));
    j.qdd = std::max(j.qdd, std::abs(b.qdd[u] - a.qdd[u]));
  }
  return j;
}

// Continuous at t: over 1e-6 s, q moves at most 10 rad/s, qd 100 rad/s^2 and qdd 1000 rad/s^3
// times 1e-6 s (every test trajectory's velocity, acceleration and jerk stay below these); a jump
// of 1e-3 in any of them fails.
void expect_continuous(Trajectory& tr, double t) {
  const Jump j = jump_at(tr, t);
  EXPECT_LT(j.q, 1e-5) << "q jumps at t = " << t;
  EXPECT_LT(j.qd, 1e-4) << "qd jumps at t = " << t;
  EXPECT_LT(j.qdd, 1e-3) << "qdd jumps at t = " << t;
}

// qd and qdd against central differences of q and qd at t (step 1e-5 s: truncation ~1e-10 times
// the jerk, rounding ~1e-11). Not at a knot, where the jerk of a spline or quintic jumps: the test
// times below are off the knots by more than the step.
void expect_derivatives_match(Trajectory& tr, double t, double tol = 1e-6) {
  constexpr double h = 1e-5;
  const Setpoint p = at(tr, t), lo = at(tr, t - h), hi = at(tr, t + h);
  for (int k = 0; k < tr.joints(); ++k) {
    const auto u = static_cast<std::size_t>(k);
    EXPECT_NEAR(p.qd[u], (hi.q[u] - lo.q[u]) / (2 * h), tol) << "joint " << k << " t = " << t;
    EXPECT_NEAR(p.qdd[u], (hi.qd[u] - lo.qd[u]) / (2 * h), tol) << "joint " << k << " t = " << t;
  }
}

// The number after `prefix` in the message of the ConfigError `build` throws.
double reported_number(const std::function<void()>& build, const std::string& prefix) {
  try {
    build();
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    const std::size_t at = m.find(prefix);
    if (at == std::string::npos) {
      ADD_FAILURE() << "'" << prefix << "' not in: " << m;
      return std::nan("");
    }
    return std::stod(m.substr(at + prefix.size()));
  }
  ADD_FAILURE() << "accepted; expected a refusal";
  return std::nan("");
}

// ---- QuinticSegment and quintic_duration ------------------------------------------------------

Setpoint state(double q, double qd, double qdd) {
  Setpoint s;
  s.q[0] = q;
  s.qd[0] = qd;
  s.qdd[0] = qdd;
  return s;
}

TEST(QuinticSegment, EndStatesExactlyAndDerivativesOfItsPolynomial) {
  const Setpoint from = state(0.3, -0.2, 0.5), to = state(1.1, 0.4, -0.3);
  const double T = 1.7;
  const QuinticSegment seg(1, from, to, T);
  Setpoint p;
  seg.sample(0.0, p);
  EXPECT_EQ(p.q[0], 0.3);
  EXPECT_EQ(p.qd[0], -0.2);
  EXPECT_EQ(p.qdd[0], 0.5);
  seg.sample(T, p);
  EXPECT_EQ(p.q[0], 1.1);
  EXPECT_EQ(p.qd[0], 0.4);
  EXPECT_EQ(p.qdd[0], -0.3);
  // The polynomial itself reaches the end states (not only the clamp at s >= T).
  seg.sample(T * (1 - 1e-12), p);
  EXPECT_NEAR(p.q[0], 1.1, 1e-9);
  EXPECT_NEAR(p.qd[0], 0.4, 1e-9);
  EXPECT_NEAR(p.qdd[0], -0.3, 1e-9);
  seg.sample(1e-12, p);
  EXPECT_NEAR(p.q[0], 0.3, 1e-9);
  EXPECT_NEAR(p.qd[0], -0.2, 1e-9);
  EXPECT_NEAR(p.qdd[0], 0.5, 1e-9);
  constexpr double h = 1e-5;
  for (double s = 0.05; s < T; s += 0.1) {
    Setpoint lo, hi;
    seg.sample(s, p);
    seg.sample(s - h, lo);
    seg.sample(s + h, hi);
    EXPECT_NEAR(p.qd[0], (hi.q[0] - lo.q[0]) / (2 * h), 1e-7) << s;
    EXPECT_NEAR(p.qdd[0], (hi.qd[0] - lo.qd[0]) / (2 * h), 1e-7) << s;
  }
}

// Peak |qd| and |qdd| of a one-joint quintic sampled at 20000 points.
std::pair<double, double> peaks(const Setpoint& from, const Setpoint& to, double T) {
  const QuinticSegment seg(1, from, to, T);
  double v = 0.0, a = 0.0;
  Setpoint p;
  for (int i = 0; i <= 20000; ++i) {
    seg.sample(T * i / 20000.0, p);
    v = std::max(v, std::abs(p.qd[0]));
    a = std::max(a, std::abs(p.qdd[0]));
  }
  return {v, a};
}

void expect_near_minimal(const Setpoint& from, const Setpoint& to, double vmax, double amax) {
  JointValues v{}, a{};
  v[0] = vmax;
  a[0] = amax;
  const double T = quintic_duration(1, from, to, v, a);
  ASSERT_GT(T, 0.0);
  const auto [v_at, a_at] = peaks(from, to, T);
  // The search checks 200 points per segment: between them a peak may be higher by ~1e-4.
  EXPECT_LE(v_at, vmax * (1 + 1e-4));
  EXPECT_LE(a_at, amax * (1 + 1e-4));
  const auto [v_short, a_short] = peaks(from, to, 0.98 * T);
  EXPECT_TRUE(v_short > vmax || a_short > amax) << "0.98 T = " << 0.98 * T << " is within the limits too";
}

TEST(QuinticDuration, RestToRestMatchesTheClosedFormWithinOnePercent) {
  JointValues v{}, a{};
  // Velocity-bound: 15 h / (8 vmax) = 4.5 s against sqrt(10 h / (sqrt 3 amax)) = 2.63 s.
  v[0] = 0.5;
  a[0] = 1.0;
  EXPECT_NEAR(quintic_duration(1, state(0, 0, 0), state(1.2, 0, 0), v, a), 4.5, 0.045);
  // Acceleration-bound: sqrt(10 / (sqrt 3 0.5)) = 3.398 s against 15 / 80 s.
  v[0] = 10.0;
  a[0] = 0.5;
  const double ta = std::sqrt(10.0 / (std::sqrt(3.0) * 0.5));
  EXPECT_NEAR(quintic_duration(1, state(0, 0, 0), state(-1.0, 0, 0), v, a), ta, 0.01 * ta);
}

TEST(QuinticDuration, KeepsTheLimitsAndIsNearMinimal) {
  expect_near_minimal(state(0, 0, 0), state(1.2, 0, 0), 0.5, 1.0);
  expect_near_minimal(state(0, 0, 0), state(-1.0, 0, 0), 10.0, 0.5);
  expect_near_minimal(state(0.2, 0.1, 0), state(1.0, 0, 0), 0.6, 1.5);
  expect_near_minimal(state(0, 0, 0), state(0.5, 0.3, 0.2), 0.5, 1.0);
}

TEST(QuinticDuration, EqualStatesTakeNoTime) {
  JointValues v{}, a{};
  v.fill(0.5);
  a.fill(1.0);
  Setpoint s;
  s.q = {0.4, -1.0};
  EXPECT_EQ(quintic_duration(2, s, s, v, a), 0.0);
}

// ---- paper and hold --------------------------------------------------------------------------

TEST(PaperSource, BitIdenticalToCorePaperTrajectoryOnEveryJoint) {
  for (const bool typo : {false, true}) {
    TrajectoryConfig c;
    c.source = TrajectorySource::paper;
    c.literal_typo = typo;
    const auto limits = two_joints();
    const auto tr = make_trajectory(c, limits, kSource);
    const sslbpinn::core::PaperTrajectory<2> core_paper(
        sslbpinn::core::PaperTrajectory<2>::Options{.literal_typo = typo});
    EXPECT_EQ(tr->kind(), "paper");
    EXPECT_EQ(tr->duration(), kNever);
    for (int i = 0; i <= 20000; ++i) {
      const double t = i * 0.00731;
      const Setpoint p = at(*tr, t);
      const auto d = core_paper.sample(t);
      for (int j = 0; j < 2; ++j) {
        EXPECT_EQ(p.q[static_cast<std::size_t>(j)], d.q(j)) << t;
        EXPECT_EQ(p.qd[static_cast<std::size_t>(j)], d.qd(j)) << t;
        EXPECT_EQ(p.qdd[static_cast<std::size_t>(j)], d.qdd(j)) << t;
      }
    }
  }
}

TEST(PaperSource, RefusedWhereItsBoundLeavesTheLimits) {
  TrajectoryConfig c;
  c.source = TrajectorySource::paper;
  // |q| <= 3 pi / 8 = 1.178 rad, |qd| <= 3 pi / 8 (pi / 2 + 0.1) = 1.968 rad/s.
  expect_refused([&] { (void)make_trajectory(c, two_joints(1.0), kSource); }, "trajectory.source",
                 {"\"paper\"", "joint shoulder", "q reaches 1.1781 rad", "[-1, 1] rad"});
  expect_refused([&] { (void)make_trajectory(c, two_joints(3.2, 1.9), kSource); }, "trajectory.source",
                 {"\"paper\"", "joint shoulder", "1.96836", "velocity_max = 1.9"});
  EXPECT_NO_THROW((void)make_trajectory(c, two_joints(3.2, 1.97), kSource));
  auto low = two_joints();
  low[1].position_min = -1.0;
  expect_refused([&] { (void)make_trajectory(c, low, kSource); }, "trajectory.source",
                 {"joint elbow", "q reaches -1.1781 rad", "[-1, 3.2] rad"});
  // The literal typo's constant envelope 1 - exp(-0.1) keeps |q| within 0.112 rad.
  c.literal_typo = true;
  EXPECT_NO_THROW((void)make_trajectory(c, two_joints(0.2, 0.2), kSource));
}

TEST(HoldSource, ZerosBeforeARestartThenTheRestartPoseAtRest) {
  TrajectoryConfig c;
  c.source = TrajectorySource::hold;
  const auto limits = two_joints();
  const auto tr = make_trajectory(c, limits, kSource);
  EXPECT_EQ(tr->kind(), "hold");
  EXPECT_EQ(tr->duration(), kNever);
  Setpoint p = at(*tr, 3.0);
  EXPECT_EQ(p.q[0], 0.0);
  EXPECT_EQ(p.q[1], 0.0);
  JointValues pose{};
  pose[0] = 0.25;
  pose[1] = -1.5;
  tr->restart(pose);
  for (const double t : {0.0, 0.5, 1e6}) {
    p = at(*tr, t);
    EXPECT_EQ(p.q[0], 0.25);
    EXPECT_EQ(p.q[1], -1.5);
    EXPECT_EQ(p.qd[0], 0.0);
    EXPECT_EQ(p.qd[1], 0.0);
    EXPECT_EQ(p.qdd[0], 0.0);
    EXPECT_EQ(p.qdd[1], 0.0);
  }
  pose[0] = 1.0;
  tr->restart(pose);
  EXPECT_EQ(at(*tr, 0.0).q[0], 1.0);
}

TEST(Sources, StreamIsNotBuiltHereAndTheJointCountIsChecked) {
  TrajectoryConfig c;
  c.source = TrajectorySource::stream;
  EXPECT_THROW((void)make_trajectory(c, two_joints(), kSource), std::invalid_argument);
  c.source = TrajectorySource::hold;
  EXPECT_THROW((void)make_trajectory(c, std::vector<JointLimitsView>{}, kSource), std::invalid_argument);
  EXPECT_THROW((void)make_trajectory(c, std::vector<JointLimitsView>(9), kSource), std::invalid_argument);
}

// ---- waypoints -------------------------------------------------------------------------------

Waypoint wp(double t, std::vector<double> q, std::vector<double> qd = {}) { return {t, std::move(q), std::move(qd)}; }

TrajectoryConfig waypoints_config(std::vector<Waypoint> w) {
  TrajectoryConfig c;
  c.source = TrajectorySource::waypoints;
  c.waypoints = std::move(w);
  return c;
}

TEST(WaypointSource, PassesEveryWaypointAtItsVelocityAndHoldsBeforeAndAfter) {
  const auto c = waypoints_config({wp(0.5, {0.0, 0.0}), wp(2.0, {0.5, -0.3}, {0.2, 0.1}), wp(3.5, {1.0, 0.2})});
  const auto limits = two_joints();
  const auto tr = make_trajectory(c, limits, kSource);
  EXPECT_EQ(tr->kind(), "waypoints");
  EXPECT_EQ(tr->duration(), 3.5);
  const struct {
    double t;
    double q0, q1, qd0, qd1;
  } expected[] = {{0.0, 0, 0, 0, 0}, {0.5, 0, 0, 0, 0}, {2.0, 0.5, -0.3, 0.2, 0.1}, {3.5, 1.0, 0.2, 0, 0},
                  {10.0, 1.0, 0.2, 0, 0}};
  for (const auto& e : expected) {
    const Setpoint p = at(*tr, e.t);
    EXPECT_NEAR(p.q[0], e.q0, 1e-12) << e.t;
    EXPECT_NEAR(p.q[1], e.q1, 1e-12) << e.t;
    EXPECT_NEAR(p.qd[0], e.qd0, 1e-12) << e.t;
    EXPECT_NEAR(p.qd[1], e.qd1, 1e-12) << e.t;
    EXPECT_NEAR(p.qdd[0], 0.0, 1e-12) << e.t;
    EXPECT_NEAR(p.qdd[1], 0.0, 1e-12) << e.t;
  }
  // Between waypoints it moves: the middle of the first segment is neither end.
  EXPECT_GT(at(*tr, 1.25).q[0], 0.05);
  EXPECT_LT(at(*tr, 1.25).q[0], 0.45);
  for (const double t : {0.5, 2.0, 3.5}) expect_continuous(*tr, t);
  for (double t = 0.6123; t < 3.5; t += 0.1301) expect_derivatives_match(*tr, t);
}

TEST(WaypointSource, OneWaypointIsHeld) {
  const auto limits = two_joints();
  const auto tr = make_trajectory(waypoints_config({wp(0.0, {0.3, -0.2})}), limits, kSource);
  EXPECT_EQ(tr->duration(), 0.0);
  const Setpoint p = at(*tr, 5.0);
  EXPECT_EQ(p.q[0], 0.3);
  EXPECT_EQ(p.q[1], -0.2);
  EXPECT_EQ(p.qd[0], 0.0);
}

TEST(WaypointSource, RefusalsNameTheWaypointTheJointAndTheValue) {
  const auto limits = two_joints();
  const std::string key = "trajectory.waypoints";
  const auto refused = [&](std::vector<Waypoint> w, std::initializer_list<std::string> parts) {
    expect_refused([&] { (void)make_trajectory(waypoints_config(w), limits, kSource); }, key, parts);
  };
  refused({}, {"no waypoints", "at least one"});
  refused({wp(-1.0, {0, 0})}, {"waypoint 1", "t = -1 s", "t >= 0"});
  refused({wp(0.0, {0, 0}), wp(1.0, {0, 0}), wp(1.0, {0, 0})}, {"waypoint 3", "t = 1 s", "waypoint 2's t = 1 s",
                                                                 "strictly increasing"});
  refused({wp(0.0, {0, 0}), wp(std::nan(""), {0, 0})}, {"waypoint 2", "t = nan"});
  refused({wp(0.0, {0, 0}), wp(1.0, {0, 0, 0})}, {"waypoint 2", "q has 3 values", "2 (shoulder, elbow)"});
  refused({wp(0.0, {0, 0}), wp(1.0, {0, 0}, {0.1}), wp(2.0, {0, 0})}, {"waypoint 2", "qd has 1 value", "none (at rest) or one per joint"});
  refused({wp(0.0, {0, std::numeric_limits<double>::infinity()})}, {"waypoint 1", "joint elbow", "q = inf"});
  refused({wp(0.0, {0, 3.4}), wp(1.0, {0, 0})}, {"waypoint 1", "joint elbow", "q = 3.4 rad", "[-3.2, 3.2] rad"});
  refused({wp(0.0, {0, 0}), wp(1.0, {0, 0}, {0, 25}), wp(2.0, {0, 0})},
          {"waypoint 2", "joint elbow", "qd = 25 rad/s", "velocity_max = 20"});
  refused({wp(0.0, {0, 0}, {0.1, 0}), wp(1.0, {0, 0})}, {"waypoint 1", "joint shoulder", "qd = 0.1", "first"});
  refused({wp(0.0, {0, 0}), wp(1.0, {0, 0}, {0, -0.2})}, {"waypoint 2", "joint elbow", "qd = -0.2", "last"});
}

// The largest q and |qd| of joint j of `tr` sampled every 1e-5 s over [t0, t1].
std::pair<double, double> sampled_peaks(Trajectory& tr, std::size_t j, double t0, double t1) {
  double q = -1e300, v = 0.0;
  for (double t = t0; t <= t1; t += 1e-5) {
    const Setpoint p = at(tr, t);
    q = std::max(q, p.q[j]);
    v = std::max(v, std::abs(p.qd[j]));
  }
  return {q, v};
}

TEST(WaypointSource, RefusedWhereTheSegmentBetweenWaypointsLeavesTheLimits) {
  // From 3.0 rad moving up at 3 rad/s back to 3.0 rad at rest: the segment overshoots 3.0.
  const auto c = waypoints_config({wp(0.0, {0, 0}), wp(1.0, {0, 3.0}, {0, 3.0}), wp(2.0, {0, 3.0})});
  const auto wide = two_joints(10.0, 100.0);
  const auto tr = make_trajectory(c, wide, kSource);
  const auto [q_peak, v_peak] = sampled_peaks(*tr, 1, 1.0, 2.0);
  ASSERT_GT(q_peak, 3.2);
  ASSERT_LT(q_peak, 3.9);
  const auto narrow = [&] { (void)make_trajectory(c, two_joints(3.2, 100.0), kSource); };
  expect_refused(narrow, "trajectory.waypoints", {"between waypoints 2 and 3", "joint elbow", "q reaches", "[-3.2, 3.2] rad"});
  // The extremum found by bisection is the densely sampled one.
  EXPECT_NEAR(reported_number(narrow, "q reaches "), q_peak, 1e-5);
  // 0 to 3 rad at rest in 1 s: peak qd 15 h / (8 T) = 5.625 rad/s at t = 0.5 s.
  const auto fast = waypoints_config({wp(0.0, {0, 0}), wp(1.0, {3.0, 0})});
  expect_refused([&] { (void)make_trajectory(fast, two_joints(3.2, 5.5), kSource); }, "trajectory.waypoints",
                 {"between waypoints 1 and 2", "joint shoulder", "qd reaches 5.625 rad/s at t = 0.5 s",
                  "velocity_max = 5.5"});
  EXPECT_NO_THROW((void)make_trajectory(fast, two_joints(3.2, 5.63), kSource));
}

// ---- csv -------------------------------------------------------------------------------------

TrajectoryConfig csv_config(const TempDir& dir, const std::string& text, AfterEnd after_end = AfterEnd::hold) {
  dir.write("traj.csv", text);
  TrajectoryConfig c;
  c.source = TrajectorySource::csv;
  c.file = "traj.csv";
  c.base_dir = dir.path();
  c.after_end = after_end;
  return c;
}

// Columns in the other order than the joints, comments, blank lines, spaces and a CRLF line.
const char* const kFiveRows =
    "# a test trajectory\n"
    "t, elbow, shoulder\n"
    "\n"
    "1.0, 0.0, 0.1\n"
    "  # between the rows\n"
    "1.5, 0.4, -0.3\r\n"
    "2.25, -0.2, 0.6\n"
    "3.0, 0.3, 0.2\n"
    "4.0,0.1,0.5\n";
const double kFiveT[] = {1.0, 1.5, 2.25, 3.0, 4.0};
const double kFiveShoulder[] = {0.1, -0.3, 0.6, 0.2, 0.5};
const double kFiveElbow[] = {0.0, 0.4, -0.2, 0.3, 0.1};

TEST(CsvSource, HoldEndPassesEveryRowAtRestAtBothEndsAndIsC2) {
  const TempDir dir;
  const auto limits = two_joints();
  const auto tr = make_trajectory(csv_config(dir, kFiveRows), limits, kSource);
  EXPECT_EQ(tr->kind(), "csv");
  EXPECT_EQ(tr->duration(), 3.0);  // from the first row's t = 1 to the last's t = 4
  for (std::size_t i = 0; i < 5; ++i) {
    const Setpoint p = at(*tr, kFiveT[i] - 1.0);
    EXPECT_NEAR(p.q[0], kFiveShoulder[i], 1e-12) << "row " << i;
    EXPECT_NEAR(p.q[1], kFiveElbow[i], 1e-12) << "row " << i;
  }
  for (const double t : {0.0, 3.0, 7.0}) {
    const Setpoint p = at(*tr, t);
    EXPECT_NEAR(p.qd[0], 0.0, 1e-12) << t;
    EXPECT_NEAR(p.qd[1], 0.0, 1e-12) << t;
    EXPECT_NEAR(p.qdd[0], 0.0, 1e-12) << t;
    EXPECT_NEAR(p.qdd[1], 0.0, 1e-12) << t;
  }
  EXPECT_EQ(at(*tr, 7.0).q[0], 0.5);
  // Continuous at every row, at the free knots in the middle of the first and the last interval,
  // and where the hold begins.
  for (const double t : {0.25, 0.5, 1.25, 2.0, 2.5, 3.0}) expect_continuous(*tr, t);
  for (double t = 0.0123; t < 3.0; t += 0.0701) expect_derivatives_match(*tr, t);
}

TEST(CsvSource, TwoAndThreeRowsAtRestAtBothEnds) {
  const TempDir dir;
  const auto limits = two_joints();
  for (const char* text : {"t,shoulder,elbow\n0,0,0\n2,1,-1\n", "t,shoulder,elbow\n0,0,0\n1,1,-0.5\n2,0.2,0.3\n"}) {
    const auto tr = make_trajectory(csv_config(dir, text), limits, kSource);
    EXPECT_EQ(tr->duration(), 2.0);
    const Setpoint end = at(*tr, 2.0 - 1e-9);
    EXPECT_NEAR(end.qd[0], 0.0, 1e-7);
    EXPECT_NEAR(end.qdd[0], 0.0, 1e-6);
    EXPECT_NEAR(at(*tr, 0.0).qd[1], 0.0, 1e-12);
    for (double t = 0.0; t <= 2.0; t += 1.0 / 6.0) expect_continuous(*tr, t);
    for (double t = 0.0123; t < 2.0; t += 0.0501) expect_derivatives_match(*tr, t);
  }
  const auto tr = make_trajectory(csv_config(dir, "t,shoulder,elbow\n0,0,0\n2,1,-1\n"), limits, kSource);
  EXPECT_NEAR(at(*tr, 1.0).q[0], 0.5, 1e-12);  // symmetric about the middle
  EXPECT_NEAR(at(*tr, 2.0).q[1], -1.0, 1e-12);
}

TEST(CsvSource, LoopIsPeriodicAndC2AcrossTheWrap) {
  const TempDir dir;
  const auto limits = two_joints();
  for (const char* text : {"t,shoulder,elbow\n0,0,0.2\n0.5,0.8,0\n1.2,-0.4,0.5\n2,0,0.2\n",
                           "t,shoulder,elbow\n0,0.1,0\n1,0.9,-0.5\n2,0.1,0\n"}) {
    const auto tr = make_trajectory(csv_config(dir, text, AfterEnd::loop), limits, kSource);
    EXPECT_EQ(tr->duration(), kNever);
    for (double t = 0.0; t < 2.0; t += 0.093) {
      const Setpoint a = at(*tr, t), b = at(*tr, t + 2.0), c = at(*tr, t + 20.0);
      EXPECT_NEAR(a.q[0], b.q[0], 1e-12);
      EXPECT_NEAR(a.qd[1], b.qd[1], 1e-12);
      EXPECT_NEAR(a.qdd[0], c.qdd[0], 1e-9);
    }
    for (const double t : {2.0, 4.0, 1.0, 0.5}) expect_continuous(*tr, t);
    for (double t = 0.0123; t < 4.0; t += 0.0701) expect_derivatives_match(*tr, t);
    // It moves through the wrap: a periodic spline has no reason to stop at the first row.
    EXPECT_GT(std::abs(at(*tr, 0.0).qd[0]) + std::abs(at(*tr, 0.0).qdd[0]), 0.01);
  }
  const auto tr =
      make_trajectory(csv_config(dir, "t,shoulder,elbow\n0,0,0.2\n0.5,0.8,0\n1.2,-0.4,0.5\n2,0,0.2\n", AfterEnd::loop),
                      limits, kSource);
  EXPECT_EQ(at(*tr, 0.5).q[0], 0.8);
  EXPECT_EQ(at(*tr, 1.2).q[1], 0.5);
  EXPECT_EQ(at(*tr, 2.0).q[1], 0.2);
}

TEST(CsvSource, ParseRefusalsNameTheLineTheJointAndTheValue) {
  const TempDir dir;
  const auto limits = two_joints();
  const std::string key = "trajectory.file";
  const auto refused = [&](const std::string& text, std::initializer_list<std::string> parts) {
    expect_refused([&] { (void)make_trajectory(csv_config(dir, text), limits, kSource); }, key, parts);
  };
  refused("t,shoulder,elbow\n0,0,0\n1,0,0\n1,0.1,0\n", {"\"traj.csv\" line 4", "t = 1 s", "t = 1 s at line 3",
                                                          "strictly increasing"});
  refused("t,shoulder,elbow\n0,0,0\n1,0,nan\n", {"line 3, joint elbow", "q = nan", "finite"});
  refused("t,shoulder,elbow\n0,0,0\n1,0,inf\n", {"line 3, joint elbow", "q = inf"});
  refused("t,shoulder,elbow\n0,0,0\n1,0.x,0\n", {"line 3, joint shoulder", "\"0.x\" is not a number"});
  refused("t,shoulder,elbow\n0,0,0\n1e999,0,0\n", {"line 3", "t = \"1e999\" is out of range"});
  refused("t,shoulder,elbow\n0,0,0\n1,,0\n", {"line 3, joint shoulder", "q = \"\" is not a number"});
  refused("t,shoulder,elbow\n0,0,0\n", {"has 1 data row", "at least two rows"});
  refused("t,shoulder,elbow\n-1e300,0,0\n1e300,0,0\n", {"line 3", "t = 1e+300 s", "at most 1e+09 s"});
  refused("# nothing\n\n", {"has no header"});
  refused("t,shoulder,elbow\n0,0,0\n1,0\n", {"line 3 has 2 columns", "3 columns"});
  refused("t,shoulder,elbow\n0,0,0\n1,0,0,0\n", {"line 3 has 4 columns"});
  refused("time,shoulder,elbow\n0,0,0\n1,0,0\n", {"line 1", "the first column is \"time\"", "shoulder, elbow"});
  refused("t,shoulder\n0,0\n1,0\n", {"line 1", "no column for joint elbow"});
  refused("t,shoulder,wrist,elbow\n0,0,0,0\n1,0,0,0\n", {"line 1", "column 3 \"wrist\" is not a joint"});
  refused("t,shoulder,elbow,shoulder\n0,0,0,0\n1,0,0,0\n", {"line 1", "column 4 \"shoulder\" repeats column 2"});
  // Rows outside the limits, and the last row of a loop not back at the first.
  refused("t,shoulder,elbow\n0,0,0\n0.5,0,1\n1,0,3.4\n", {"line 4, joint elbow", "q = 3.4 rad", "[-3.2, 3.2] rad"});
  expect_refused(
      [&] { (void)make_trajectory(csv_config(dir, "t,shoulder,elbow\n0,0,0\n1,0.5,0\n2,0,1e-6\n", AfterEnd::loop),
                                  limits, kSource); },
      key, {"line 4, joint elbow", "q = 1e-06 rad", "the first row's 0 rad", "1e-9"});
  TrajectoryConfig missing = csv_config(dir, "");
  missing.file = "missing.csv";
  expect_refused([&] { (void)make_trajectory(missing, limits, kSource); }, key,
                 {"\"missing.csv\"", (dir.path() / "missing.csv").string(), "does not exist"});
}

TEST(CsvSource, RefusedWhereTheSplineBetweenRowsLeavesTheLimits) {
  const TempDir dir;
  // Two rows at 3.0 rad between rows at 0: the spline overshoots 3.0 between lines 4 and 5.
  const std::string text = "t,shoulder,elbow\n0,0,0\n1,0,0\n2,0,3.0\n3,0,3.0\n4,0,0\n5,0,0\n";
  const auto tr = make_trajectory(csv_config(dir, text), two_joints(10.0, 100.0), kSource);
  const auto [q_peak, v_peak] = sampled_peaks(*tr, 1, 2.0, 3.0);
  ASSERT_GT(q_peak, 3.05);
  const auto narrow = [&] { (void)make_trajectory(csv_config(dir, text), two_joints(3.05, 100.0), kSource); };
  expect_refused(narrow, "trajectory.file", {"\"traj.csv\" between lines 4 and 5", "joint elbow", "q reaches",
                                             "at t = 2.5 s", "[-3.05, 3.05] rad"});
  // The analytic extremum is the densely sampled one.
  EXPECT_NEAR(reported_number(narrow, "q reaches "), q_peak, 1e-5);
  const auto [q_rising, v_between] = sampled_peaks(*tr, 1, 1.0, 2.0);
  (void)q_rising;
  const auto slow = [&] { (void)make_trajectory(csv_config(dir, text), two_joints(3.2, 0.9 * v_between), kSource); };
  expect_refused(slow, "trajectory.file", {"between lines 3 and 4", "joint elbow", "qd reaches", "rad/s at t = "});
  EXPECT_NEAR(reported_number(slow, "qd reaches "), v_between, 1e-5);
  EXPECT_NO_THROW((void)make_trajectory(csv_config(dir, text), two_joints(q_peak + 1e-6, v_between * 1.001),
                                        kSource));
}

// ---- multisine -------------------------------------------------------------------------------

TrajectoryConfig multisine_config() {
  TrajectoryConfig c;
  c.source = TrajectorySource::multisine;
  c.centre = {0.2, -0.1};
  c.amplitudes = {{0.3, 0.1}, {}};
  c.frequencies = {{0.5, 2.0}, {}};
  c.phases = {{0.0, 1.0}, {}};
  return c;
}

TEST(MultisineSource, FollowsItsFormulaAndDerivatives) {
  const auto limits = two_joints();
  const auto tr = make_trajectory(multisine_config(), limits, kSource);
  EXPECT_EQ(tr->kind(), "multisine");
  EXPECT_EQ(tr->duration(), kNever);
  const double pi = std::numbers::pi;
  for (double t = 0.0; t < 10.0; t += 0.037) {
    const Setpoint p = at(*tr, t);
    const double w1 = 2 * pi * 0.5, w2 = 2 * pi * 2.0;
    EXPECT_NEAR(p.q[0], 0.2 + 0.3 * std::sin(w1 * t) + 0.1 * std::sin(w2 * t + 1.0), 1e-14);
    EXPECT_NEAR(p.qd[0], 0.3 * w1 * std::cos(w1 * t) + 0.1 * w2 * std::cos(w2 * t + 1.0), 1e-13);
    EXPECT_NEAR(p.qdd[0], -0.3 * w1 * w1 * std::sin(w1 * t) - 0.1 * w2 * w2 * std::sin(w2 * t + 1.0), 1e-12);
    EXPECT_EQ(p.q[1], -0.1);
    EXPECT_EQ(p.qd[1], 0.0);
    expect_continuous(*tr, t);
  }
  // No phases: zeros. No centre: zeros.
  TrajectoryConfig c = multisine_config();
  c.phases.clear();
  c.centre.clear();
  const auto plain = make_trajectory(c, limits, kSource);
  EXPECT_NEAR(at(*plain, 0.3).q[0], 0.3 * std::sin(pi * 0.3) + 0.1 * std::sin(4 * pi * 0.3), 1e-14);
  EXPECT_EQ(at(*plain, 0.3).q[1], 0.0);
}

TEST(MultisineSource, RefusalsNameTheJointTermAndValue) {
  const auto limits = two_joints();
  const auto refused = [&](const TrajectoryConfig& c, const std::string& key,
                           std::initializer_list<std::string> parts) {
    expect_refused([&] { (void)make_trajectory(c, limits, kSource); }, key, parts);
  };
  TrajectoryConfig c = multisine_config();
  c.amplitudes = {{0.3, 0.1}};
  refused(c, "trajectory.amplitudes", {"1 list", "2 (shoulder, elbow)"});
  c = multisine_config();
  c.frequencies[0] = {0.5};
  refused(c, "trajectory.frequencies", {"joint shoulder", "1 value", "as many as its amplitudes: 2"});
  c = multisine_config();
  c.phases[0] = {0.0, 1.0, 2.0};
  refused(c, "trajectory.phases", {"joint shoulder", "3 values"});
  c = multisine_config();
  c.centre = {0.0};
  refused(c, "trajectory.centre", {"1 value"});
  c = multisine_config();
  c.frequencies[0][1] = 0.0;
  refused(c, "trajectory.frequencies", {"joint shoulder, term 2", "0 Hz", "> 0 Hz"});
  c.frequencies[0][1] = -1.0;
  refused(c, "trajectory.frequencies", {"term 2", "-1 Hz"});
  c.frequencies[0][1] = std::nan("");
  refused(c, "trajectory.frequencies", {"term 2", "nan Hz"});
  c = multisine_config();
  c.amplitudes[0][0] = std::numeric_limits<double>::infinity();
  refused(c, "trajectory.amplitudes", {"joint shoulder, term 1", "inf"});
  // centre 0.2 + 0.3 + 0.1 = 0.6 rad against 0.55; 0.2 - 0.4 = -0.2 fits.
  c = multisine_config();
  expect_refused([&] { (void)make_trajectory(c, two_joints(0.55), kSource); }, "trajectory.amplitudes",
                 {"joint shoulder", "the sum of the amplitudes 0.4 rad = 0.6 rad", "[-0.55, 0.55] rad"});
  // 0.3 pi + 0.1 4 pi = 0.7 pi = 2.199 rad/s.
  expect_refused([&] { (void)make_trajectory(c, two_joints(3.2, 2.1), kSource); }, "trajectory.amplitudes",
                 {"joint shoulder", "the sum of the amplitudes times 2 pi f = 2.19911 rad/s", "velocity_max = 2.1"});
  EXPECT_NO_THROW((void)make_trajectory(c, two_joints(0.61, 2.2), kSource));
  c.centre = {0.2, 4.0};
  refused(c, "trajectory.centre", {"joint elbow", "the centre 4 rad"});
}

// ---- summary and allocation ------------------------------------------------------------------

TEST(Summary, SamplesOverTheDurationOrTheHorizon) {
  // Rest to rest from 0 to 1 rad in 2 s: peak qd 15 / 16 at t = 1 s, peak qdd 10 / (sqrt 3 4).
  const auto limits = two_joints();
  const auto tr = make_trajectory(waypoints_config({wp(0.0, {0, 0.5}), wp(2.0, {1.0, 0.5})}), limits, kSource);
  const TrajectorySummary s = summarize(*tr, 100.0);
  EXPECT_EQ(s.kind, "waypoints");
  EXPECT_EQ(s.duration, 2.0);
  EXPECT_EQ(s.q_min[0], 0.0);
  EXPECT_EQ(s.q_max[0], 1.0);
  EXPECT_EQ(s.q_min[1], 0.5);
  EXPECT_EQ(s.q_max[1], 0.5);
  EXPECT_NEAR(s.peak_velocity[0], 15.0 / 16.0, 1e-12);
  EXPECT_NEAR(s.peak_acceleration[0], 10.0 / (std::sqrt(3.0) * 4.0), 1e-5);
  EXPECT_EQ(s.peak_velocity[1], 0.0);
  // A horizon shorter than the duration: half the way.
  const TrajectorySummary half = summarize(*tr, 1.0);
  EXPECT_NEAR(half.q_max[0], 0.5, 1e-12);
  const auto hold = make_trajectory(config_of(TrajectorySource::hold), limits, kSource);
  EXPECT_EQ(summarize(*hold, 1.0).duration, kNever);
  EXPECT_THROW((void)summarize(*hold, kNever), std::invalid_argument);
}

TEST(Allocation, CountingOperatorNewSeesAnAllocation) {
  // Guards the guard: without the counting operator new the test below could not fail.
  g_allocations = 0;
  g_counting = true;
  auto* p = new std::vector<double>(100);
  g_counting = false;
  delete p;
  EXPECT_GE(g_allocations.load(), 1U);
}

TEST(Allocation, SampleAllocatesNothingInAnySource) {
  const TempDir dir;
  const auto limits = two_joints();
  std::vector<std::unique_ptr<Trajectory>> sources;
  sources.push_back(make_trajectory(TrajectoryConfig{}, limits, kSource));
  sources.push_back(make_trajectory(config_of(TrajectorySource::hold), limits, kSource));
  sources.push_back(make_trajectory(
      waypoints_config({wp(0.5, {0.0, 0.0}), wp(2.0, {0.5, -0.3}, {0.2, 0.1}), wp(3.5, {1.0, 0.2})}), limits, kSource));
  sources.push_back(make_trajectory(csv_config(dir, kFiveRows), limits, kSource));
  sources.push_back(make_trajectory(csv_config(dir, "t,shoulder,elbow\n0,0,0.2\n0.5,0.8,0\n2,0,0.2\n", AfterEnd::loop),
                                    limits, kSource));
  sources.push_back(make_trajectory(multisine_config(), limits, kSource));
  JointValues pose{};
  pose[0] = 0.1;
  Setpoint p;
  double sum = 0.0;
  g_allocations = 0;
  g_counting = true;
  for (auto& s : sources) {
    s->restart(pose);
    for (int i = 0; i < 20000; ++i) {
      s->sample(i * 3.7e-4, p);
      sum += p.q[0] + p.qd[1] + p.qdd[0];
    }
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0U);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
