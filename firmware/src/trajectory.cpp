// SPDX-License-Identifier: Apache-2.0
// The trajectory sources of [trajectory] but the stream: paper, hold, waypoints, csv (see
// trajectory_csv.cpp) and multisine; their limit checks at load, and the summary of a trajectory.
#include "sslbpinn/firmware/trajectory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "cubic_spline.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"
#include "trajectory_csv.hpp"
#include "trajectory_limits.hpp"

namespace sslbpinn::firmware {
namespace {

using detail::format_reported;
using detail::format_short;
using detail::position_allowed;
using detail::velocity_allowed;

std::size_t index(int j) noexcept { return static_cast<std::size_t>(j); }

std::string count_of_values(std::size_t k) { return std::to_string(k) + (k == 1 ? " value" : " values"); }
std::string count_of_lists(std::size_t k) { return std::to_string(k) + (k == 1 ? " list" : " lists"); }

// ---- paper ----------------------------------------------------------------------------------

// core::PaperTrajectory's q_d(t) on every joint: the same value, computed once.
class PaperSource final : public Trajectory {
 public:
  PaperSource(int joints, bool literal_typo)
      : Trajectory(joints), paper_(core::PaperTrajectory<1>::Options{.literal_typo = literal_typo}) {}
  void sample(double t, Setpoint& out) noexcept override {
    const core::DesiredSample<1> d = paper_.sample(t);
    for (int j = 0; j < joints(); ++j) {
      out.q[index(j)] = d.q(0);
      out.qd[index(j)] = d.qd(0);
      out.qdd[index(j)] = d.qdd(0);
    }
  }
  [[nodiscard]] double duration() const noexcept override { return kNever; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "paper"; }

 private:
  core::PaperTrajectory<1> paper_;
};

// For all t: |q| <= a env_max and |qd| <= a (w env_max + k) with env = 1 - exp(-k t) in [0, 1)
// and |env'| <= k; with the literal typo env is the constant 1 - exp(-k).
void check_paper(bool literal_typo, std::span<const JointLimitsView> limits, const std::string& source) {
  const core::PaperTrajectory<1>::Options o{};
  const double env_max = literal_typo ? 1.0 - std::exp(-o.envelope_rate) : 1.0;
  const double q_bound = o.amplitude * env_max;
  const double qd_bound = o.amplitude * (o.omega * env_max + (literal_typo ? 0.0 : o.envelope_rate));
  const std::string velocity_bound =
      literal_typo ? " rad/s (amplitude omega (1 - exp(-envelope rate)))" : " rad/s (amplitude (omega + envelope rate))";
  for (const JointLimitsView& l : limits) {
    const std::string value = "\"paper\", joint " + l.name + ": ";
    for (const double q : {q_bound, -q_bound}) {
      if (!detail::position_within(l, q))
        throw ConfigError(source, "trajectory.source",
                          value + "q reaches " + format_reported(q, l.position_min, l.position_max) +
                              " rad (the amplitude)",
                          position_allowed(l));
    }
    if (!detail::velocity_within(l, qd_bound))
      throw ConfigError(source, "trajectory.source",
                        value + "|qd| up to " + format_reported(qd_bound, 0.0, l.velocity_max) + velocity_bound,
                        velocity_allowed(l));
  }
}

// ---- hold -----------------------------------------------------------------------------------

class HoldSource final : public Trajectory {
 public:
  explicit HoldSource(int joints) noexcept : Trajectory(joints) {}
  void restart(const JointValues& measured) noexcept override { pose_ = measured; }
  void sample(double, Setpoint& out) noexcept override {
    for (int j = 0; j < joints(); ++j) {
      out.q[index(j)] = pose_[index(j)];
      out.qd[index(j)] = 0.0;
      out.qdd[index(j)] = 0.0;
    }
  }
  [[nodiscard]] double duration() const noexcept override { return kNever; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "hold"; }

 private:
  JointValues pose_{};
};

// ---- waypoints ------------------------------------------------------------------------------

class WaypointSource final : public Trajectory {
 public:
  WaypointSource(int joints, std::vector<double> times, std::vector<QuinticSegment> segments, const Setpoint& first,
                 const Setpoint& last)
      : Trajectory(joints), times_(std::move(times)), segments_(std::move(segments)), first_(first), last_(last) {}
  void sample(double t, Setpoint& out) noexcept override {
    if (!(t > times_.front())) {
      copy(first_, out);
    } else if (t >= times_.back()) {
      copy(last_, out);
    } else {
      const auto k = static_cast<std::size_t>(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
      segments_[k].sample(t - times_[k], out);
    }
  }
  [[nodiscard]] double duration() const noexcept override { return times_.back(); }
  [[nodiscard]] std::string_view kind() const noexcept override { return "waypoints"; }

 private:
  void copy(const Setpoint& p, Setpoint& out) const noexcept {
    for (int j = 0; j < joints(); ++j) {
      out.q[index(j)] = p.q[index(j)];
      out.qd[index(j)] = p.qd[index(j)];
      out.qdd[index(j)] = p.qdd[index(j)];
    }
  }

  std::vector<double> times_;  // [s] of the waypoints
  std::vector<QuinticSegment> segments_;  // from waypoint k to k + 1
  Setpoint first_, last_;
};

// The extreme q and qd of one joint on a segment and where they are (s from the segment's start).
// 64 samples, then bisection where qd changes sign (an extremum of q) or qdd does (of qd): the
// quintic's qd has at most 4 roots and qdd at most 3, so only extrema of two roots closer than
// 1/64 of the segment, whose values are within the samples' spread, can be missed.
Extremes segment_extremes(const QuinticSegment& seg, int joint) noexcept {
  constexpr int kSamples = 64;
  const std::size_t u = index(joint);
  const double T = seg.duration();
  Setpoint p;
  const auto at = [&](double s) {
    seg.sample(s, p);
    return std::array<double, 3>{p.q[u], p.qd[u], p.qdd[u]};
  };
  std::array<double, 3> prev = at(0.0);
  Extremes e = Extremes::at(0.0, prev[0], prev[1]);
  const auto consider = [&](double s, const std::array<double, 3>& v) { e.consider(s, v[0], v[1]); };
  // The root of derivative `d` (1: qd, 2: qdd) between a and b, where it changes sign.
  const auto refine = [&](double a, double b, std::size_t d) {
    double fa = at(a)[d];
    for (int i = 0; i < 60; ++i) {
      const double m = 0.5 * (a + b);
      const double fm = at(m)[d];
      if ((fm < 0.0) == (fa < 0.0)) {
        a = m;
        fa = fm;
      } else {
        b = m;
      }
    }
    const double s = 0.5 * (a + b);
    consider(s, at(s));
  };
  for (int i = 1; i <= kSamples; ++i) {
    const double s0 = T * (i - 1) / kSamples, s1 = T * i / kSamples;
    const std::array<double, 3> cur = at(s1);
    consider(s1, cur);
    for (std::size_t d = 1; d <= 2; ++d)
      if ((prev[d] < 0.0) != (cur[d] < 0.0)) refine(s0, s1, d);
    prev = cur;
  }
  return e;
}

std::unique_ptr<Trajectory> make_waypoints(const std::vector<Waypoint>& waypoints,
                                           std::span<const JointLimitsView> limits, const std::string& source) {
  const std::string key = "trajectory.waypoints";
  const int n = static_cast<int>(limits.size());
  const auto refuse = [&](const std::string& value, const std::string& allowed) {
    throw ConfigError(source, key, value, allowed);
  };
  if (waypoints.empty()) refuse("no waypoints", "at least one [[trajectory.waypoints]]");
  const std::string joints_text = detail::joint_list(limits);
  std::vector<Setpoint> points(waypoints.size());
  std::vector<double> times(waypoints.size());
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    const std::string name = "waypoint " + std::to_string(i + 1);
    if (!std::isfinite(w.t) || w.t < 0.0) refuse(name + ": t = " + format_double(w.t) + " s", "a finite t >= 0 s");
    if (i > 0 && !(w.t > times[i - 1]))
      refuse(name + ": t = " + format_double(w.t) + " s, not after waypoint " + std::to_string(i) + "'s t = " +
                 format_double(times[i - 1]) + " s",
             "strictly increasing times");
    times[i] = w.t;
    if (w.q.size() != limits.size())
      refuse(name + ": q has " + count_of_values(w.q.size()), "one per joint: " + joints_text);
    if (!w.qd.empty() && w.qd.size() != limits.size())
      refuse(name + ": qd has " + count_of_values(w.qd.size()),
             "none (at rest) or one per joint: " + joints_text);
    const bool at_end = i == 0 || i + 1 == waypoints.size();
    for (std::size_t j = 0; j < limits.size(); ++j) {
      const JointLimitsView& l = limits[j];
      const std::string at = name + ", joint " + l.name + ": ";
      const double q = w.q[j], qd = w.qd.empty() ? 0.0 : w.qd[j];
      if (!std::isfinite(q)) refuse(at + "q = " + format_double(q), "a finite position [rad]");
      if (!std::isfinite(qd)) refuse(at + "qd = " + format_double(qd), "a finite velocity [rad/s]");
      if (!detail::position_within(l, q)) refuse(at + "q = " + format_double(q) + " rad", position_allowed(l));
      if (!detail::velocity_within(l, qd)) refuse(at + "qd = " + format_double(qd) + " rad/s", velocity_allowed(l));
      if (at_end && qd != 0.0)
        refuse(at + "qd = " + format_double(qd) + " rad/s (the " + (i == 0 ? "first" : "last") + " waypoint)",
               "the first and the last waypoint at rest: no qd, or qd = 0");
      points[i].q[j] = q;
      points[i].qd[j] = qd;
    }
  }
  std::vector<QuinticSegment> segments;
  segments.reserve(waypoints.size() - 1);
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    segments.emplace_back(n, points[i], points[i + 1], times[i + 1] - times[i]);
    for (int j = 0; j < n; ++j) {
      const JointLimitsView& l = limits[index(j)];
      const Extremes e = segment_extremes(segments.back(), j);
      const std::string at =
          "between waypoints " + std::to_string(i + 1) + " and " + std::to_string(i + 2) + ", joint " + l.name + ": ";
      const auto t_of = [&](double s) { return " at t = " + format_short(times[i] + s) + " s"; };
      if (!detail::position_within(l, e.q_max))
        refuse(at + "q reaches " + format_reported(e.q_max, l.position_min, l.position_max) + " rad" + t_of(e.s_q_max),
               position_allowed(l));
      if (!detail::position_within(l, e.q_min))
        refuse(at + "q reaches " + format_reported(e.q_min, l.position_min, l.position_max) + " rad" + t_of(e.s_q_min),
               position_allowed(l));
      if (!detail::velocity_within(l, e.qd_max))
        refuse(at + "qd reaches " + format_reported(e.qd_max, -l.velocity_max, l.velocity_max) + " rad/s" +
                   t_of(e.s_qd_max),
               velocity_allowed(l));
      if (!detail::velocity_within(l, e.qd_min))
        refuse(at + "qd reaches " + format_reported(e.qd_min, -l.velocity_max, l.velocity_max) + " rad/s" +
                   t_of(e.s_qd_min),
               velocity_allowed(l));
    }
  }
  return std::make_unique<WaypointSource>(n, std::move(times), std::move(segments), points.front(), points.back());
}

// ---- multisine ------------------------------------------------------------------------------

struct SineTerm {
  double amplitude, omega, phase;  // [rad], [rad/s], [rad]
};

class MultisineSource final : public Trajectory {
 public:
  MultisineSource(int joints, const JointValues& centre, std::vector<std::vector<SineTerm>> terms)
      : Trajectory(joints), centre_(centre), terms_(std::move(terms)) {}
  void sample(double t, Setpoint& out) noexcept override {
    for (int j = 0; j < joints(); ++j) {
      double q = centre_[index(j)], qd = 0.0, qdd = 0.0;
      for (const SineTerm& k : terms_[index(j)]) {
        const double arg = k.omega * t + k.phase;
        const double s = std::sin(arg), c = std::cos(arg);
        q += k.amplitude * s;
        qd += k.amplitude * k.omega * c;
        qdd -= k.amplitude * k.omega * k.omega * s;
      }
      out.q[index(j)] = q;
      out.qd[index(j)] = qd;
      out.qdd[index(j)] = qdd;
    }
  }
  [[nodiscard]] double duration() const noexcept override { return kNever; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "multisine"; }

 private:
  JointValues centre_;
  std::vector<std::vector<SineTerm>> terms_;  // per joint
};

std::unique_ptr<Trajectory> make_multisine(const TrajectoryConfig& c, std::span<const JointLimitsView> limits,
                                           const std::string& source) {
  const std::size_t n = limits.size();
  const std::string joints_text = detail::joint_list(limits);
  const auto lists = count_of_lists;
  const auto values = count_of_values;
  if (c.amplitudes.size() != n)
    throw ConfigError(source, "trajectory.amplitudes", lists(c.amplitudes.size()), "one list per joint: " + joints_text);
  if (c.frequencies.size() != n)
    throw ConfigError(source, "trajectory.frequencies", lists(c.frequencies.size()),
                      "one list per joint: " + joints_text);
  if (!c.phases.empty() && c.phases.size() != n)
    throw ConfigError(source, "trajectory.phases", lists(c.phases.size()),
                      "none (zeros) or one list per joint: " + joints_text);
  if (!c.centre.empty() && c.centre.size() != n)
    throw ConfigError(source, "trajectory.centre", values(c.centre.size()),
                      "none (zeros) or one per joint: " + joints_text);
  JointValues centre{};
  std::vector<std::vector<SineTerm>> terms(n);
  for (std::size_t j = 0; j < n; ++j) {
    const JointLimitsView& l = limits[j];
    const std::string joint = "joint " + l.name;
    const std::vector<double>& amp = c.amplitudes[j];
    const std::size_t count = amp.size();
    if (c.frequencies[j].size() != count)
      throw ConfigError(source, "trajectory.frequencies", joint + ": " + values(c.frequencies[j].size()),
                        "as many as its amplitudes: " + std::to_string(count));
    if (!c.phases.empty() && c.phases[j].size() != count)
      throw ConfigError(source, "trajectory.phases", joint + ": " + values(c.phases[j].size()),
                        "as many as its amplitudes: " + std::to_string(count));
    centre[j] = c.centre.empty() ? 0.0 : c.centre[j];
    if (!std::isfinite(centre[j]))
      throw ConfigError(source, "trajectory.centre", joint + ": " + format_double(centre[j]), "a finite position [rad]");
    double amplitude_sum = 0.0, velocity_sum = 0.0;
    for (std::size_t k = 0; k < count; ++k) {
      const std::string term = joint + ", term " + std::to_string(k + 1) + ": ";
      const double a = amp[k], f = c.frequencies[j][k], phase = c.phases.empty() ? 0.0 : c.phases[j][k];
      if (!std::isfinite(a))
        throw ConfigError(source, "trajectory.amplitudes", term + format_double(a), "a finite amplitude [rad]");
      if (!std::isfinite(f) || !(f > 0.0))
        throw ConfigError(source, "trajectory.frequencies", term + format_double(f) + " Hz",
                          "a finite frequency > 0 Hz");
      if (!std::isfinite(phase))
        throw ConfigError(source, "trajectory.phases", term + format_double(phase), "a finite phase [rad]");
      const double omega = 2.0 * std::numbers::pi * f;
      terms[j].push_back({a, omega, phase});
      amplitude_sum += std::abs(a);
      velocity_sum += std::abs(a) * omega;
    }
    // Bounds for all t: |q - centre| <= sum |A|, |qd| <= sum |A| 2 pi f.
    const std::string key = count > 0 ? "trajectory.amplitudes" : "trajectory.centre";
    const double highest = centre[j] + amplitude_sum, lowest = centre[j] - amplitude_sum;
    const std::string sum = format_short(amplitude_sum);
    if (!detail::position_within(l, highest))
      throw ConfigError(source, key,
                        joint + ": the centre " + format_double(centre[j]) + " rad + the sum of the amplitudes " +
                            sum + " rad = " + format_reported(highest, l.position_min, l.position_max) + " rad",
                        position_allowed(l));
    if (!detail::position_within(l, lowest))
      throw ConfigError(source, key,
                        joint + ": the centre " + format_double(centre[j]) + " rad - the sum of the amplitudes " +
                            sum + " rad = " + format_reported(lowest, l.position_min, l.position_max) + " rad",
                        position_allowed(l));
    if (!detail::velocity_within(l, velocity_sum))
      throw ConfigError(source, key,
                        joint + ": the sum of the amplitudes times 2 pi f = " +
                            format_reported(velocity_sum, 0.0, l.velocity_max) + " rad/s",
                        velocity_allowed(l));
  }
  return std::make_unique<MultisineSource>(static_cast<int>(n), centre, std::move(terms));
}

// ---- csv ------------------------------------------------------------------------------------

std::unique_ptr<Trajectory> make_csv(const TrajectoryConfig& c, std::span<const JointLimitsView> limits,
                                     const std::string& source) {
  if (c.file.empty()) throw ConfigError(source, "trajectory.file", "\"\"", "the path of a CSV file");
  const std::filesystem::path given(c.file);
  const std::filesystem::path path = given.is_relative() ? c.base_dir / given : given;
  std::string text;
  try {
    text = read_text_file(path);
  } catch (const ConfigError& e) {
    std::string value = "\"";
    value += shorten_echo(c.file);
    value += "\" (";
    value += shorten_echo(path.string(), kMaxPathEcho);
    value += ") ";
    value += e.value();
    throw ConfigError(ConfigError::Composed{}, source, "trajectory.file", value, e.allowed());
  }
  return make_csv_trajectory(parse_trajectory_csv(text, limits, source, c.file), c.after_end, limits, source, c.file);
}

}  // namespace

std::unique_ptr<Trajectory> make_trajectory(const TrajectoryConfig& config, std::span<const JointLimitsView> limits,
                                            const std::string& source) {
  if (limits.empty() || limits.size() > static_cast<std::size_t>(kMaxConfigJoints))
    throw std::invalid_argument("make_trajectory: 1 to 8 joints, not " + std::to_string(limits.size()));
  const int n = static_cast<int>(limits.size());
  switch (config.source) {
    case TrajectorySource::paper:
      check_paper(config.literal_typo, limits, source);
      return std::make_unique<PaperSource>(n, config.literal_typo);
    case TrajectorySource::hold:
      return std::make_unique<HoldSource>(n);
    case TrajectorySource::waypoints:
      return make_waypoints(config.waypoints, limits, source);
    case TrajectorySource::csv:
      return make_csv(config, limits, source);
    case TrajectorySource::multisine:
      return make_multisine(config, limits, source);
    case TrajectorySource::stream:
      break;
  }
  throw std::invalid_argument(
      "make_trajectory: source = \"stream\" is built by make_stream_trajectory (setpoint_stream.hpp)");
}

TrajectorySummary summarize(Trajectory& trajectory, double horizon, double step) {
  if (!(step > 0.0) || !std::isfinite(step)) throw std::invalid_argument("summarize: step > 0, not " + format_double(step));
  const double end = std::min(trajectory.duration(), horizon);
  if (!(end >= 0.0) || !std::isfinite(end))
    throw std::invalid_argument("summarize: a finite horizon >= 0, not " + format_double(horizon));
  TrajectorySummary s;
  s.kind = std::string(trajectory.kind());
  s.duration = trajectory.duration();
  const int n = trajectory.joints();
  s.q_min.fill(0.0);
  s.q_max.fill(0.0);
  Setpoint p;
  const auto steps = static_cast<long long>(std::floor(end / step));
  for (long long i = 0; i <= steps + 1; ++i) {
    // Every step, then the end itself.
    const double t = i <= steps ? std::min(static_cast<double>(i) * step, end) : end;
    trajectory.sample(t, p);
    for (int j = 0; j < n; ++j) {
      const std::size_t u = index(j);
      if (i == 0) {
        s.q_min[u] = s.q_max[u] = p.q[u];
      } else {
        s.q_min[u] = std::min(s.q_min[u], p.q[u]);
        s.q_max[u] = std::max(s.q_max[u], p.q[u]);
      }
      s.peak_velocity[u] = std::max(s.peak_velocity[u], std::abs(p.qd[u]));
      s.peak_acceleration[u] = std::max(s.peak_acceleration[u], std::abs(p.qdd[u]));
    }
  }
  return s;
}

}  // namespace sslbpinn::firmware
