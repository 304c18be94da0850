// SPDX-License-Identifier: Apache-2.0
// The start plan of a configuration (see config_plan.hpp).
#include "sslbpinn/firmware/config_plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "sslbpinn/firmware/trajectory.hpp"

namespace sslbpinn::firmware {
namespace {

std::string printf_text(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string printf_text(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

std::string seconds_text(double s) { return s >= 1.0 ? printf_text("%.4g s", s) : printf_text("%.4g ms", s * 1e3); }

std::string or_none(const std::string& path) { return path.empty() ? "none" : path; }

}  // namespace

WeightCounts weight_counts(const FwConfig& c) {
  return weight_counts(static_cast<int>(c.joints.size()), c.runtime.controller.gravity_net, c.runtime.controller.network);
}

std::string format_plan(const FwConfig& c, const std::string& source) {
  std::string p = printf_text("configuration: %s\n", source.c_str());
  const LoopConfig& l = c.loop;
  const std::string sched = l.priority > 0 ? printf_text("SCHED_FIFO priority %d", l.priority) : "SCHED_OTHER";
  const std::string cpu = l.cpu >= 0 ? printf_text("CPU %d", l.cpu) : "any CPU";
  const std::string duration = l.duration > 0.0 ? format_double(l.duration) + " s" : "until SIGINT/SIGTERM";
  p += printf_text("loop: %s Hz (period %s), replies awaited %s into the period, %s, %s, memory %s, duration %s\n",
                   format_double(l.rate).c_str(), seconds_text(1.0 / l.rate).c_str(),
                   seconds_text(l.read_timeout / l.rate).c_str(), sched.c_str(), cpu.c_str(),
                   l.lock_memory ? "locked" : "not locked", duration.c_str());

  const ControllerSettings& cc = c.runtime.controller;
  const WeightCounts n = weight_counts(c);
  p += printf_text("controller: %s, %zu joints; weights M %zu, C %zu, F %zu, G %s; networks of %d hidden layers of "
                   "width %d, bias node %s\n",
                   cc.method == core::Method::sslbpinn ? "sslbpinn" : "baseline", c.joints.size(), n.M, n.C, n.F,
                   n.G > 0 ? std::to_string(n.G).c_str() : "off (options.gravity_net = false)", kNetworkHiddenLayers,
                   cc.network.width, std::string(to_string(cc.network.bias)).c_str());
  const std::string initial = c.weights.initial.empty()
                                  ? printf_text("U(-%s, %s) seed %llu", format_double(c.weights.init_bound).c_str(),
                                                format_double(c.weights.init_bound).c_str(),
                                                static_cast<unsigned long long>(c.weights.seed))
                                  : c.weights.initial;
  p += printf_text("initial weights: %s; saved to %s\n", initial.c_str(), or_none(c.weights.save).c_str());

  p += "joints:\n";
  p += printf_text("  %-12s %-8s %-8s %5s %5s %8s %10s %10s %12s %18s %10s\n", "name", "protocol", "bus", "motor",
                   "sign", "gear", "zero[rad]", "tau[N m]", "qd[rad/s]", "q[rad]", "e_max[rad]");
  for (const JointConfig& j : c.joints) {
    const std::string range =
        printf_text("[%s, %s]", format_double(j.position_min).c_str(), format_double(j.position_max).c_str());
    p += printf_text("  %-12s %-8s %-8s %5u %5s %8s %10s %10s %12s %18s %10s\n", j.name.c_str(),
                     std::string(to_string(j.protocol)).c_str(), c.bus.is_sim() ? "sim" : bus_of(c, j).c_str(), j.motor_id,
                     j.sign > 0 ? "+1" : "-1", format_double(j.gear_ratio).c_str(),
                     format_double(j.zero_offset).c_str(), format_double(j.torque_max).c_str(),
                     format_double(j.velocity_max).c_str(), range.c_str(),
                     j.tracking_error_max > 0.0 ? format_double(j.tracking_error_max).c_str() : "off");
  }
  if (!c.bus.is_sim()) {
    for (const JointConfig& j : c.joints)
      if (j.protocol == hal::MotorProtocol::mit) {
        const hal::MitLimits& r = j.limits;
        p += printf_text("  %s drive ranges (%s): p [%g, %g] rad, v [%g, %g] rad/s, t [%g, %g] N m\n", j.name.c_str(),
                         j.limits_name.c_str(), r.p_min, r.p_max, r.v_min, r.v_max, r.t_min, r.t_max);
      }
  }

  if (c.bus.is_sim()) {
    p += "bus: sim (the in-process plant, no CAN; the joints' bus keys are not used)\n";
    const sim::ArmModelConfig& m = c.runtime.plant;
    p += printf_text("plant: %s arm of %d joints\n", std::string(to_string(m.kind)).c_str(), m.joints());
  } else {
    for (const BusLoad& b : bus_loads(c))
      p += printf_text("%s\n", load_line(b, c).c_str());
  }

  const SafetyConfig& s = c.safety;
  p += printf_text("safety: stale after %d ticks or %s old, stall after %d missed periods, dt at most %d periods, "
                   "%d late ticks per %s, frozen after %d ticks (0 = off), on a safe stop: %s\n",
                   s.stale_ticks, seconds_text(static_cast<double>(feedback_max_age_ns(c)) * 1e-9).c_str(),
                   s.stall_periods, s.max_dt_periods, s.overrun_budget, seconds_text(s.overrun_window).c_str(),
                   s.frozen_ticks, std::string(to_string(s.on_safe_stop)).c_str());
  const std::string every = c.telemetry.csv.empty() ? "" : printf_text(" every %d ticks", c.telemetry.decimation);
  p += printf_text("telemetry: csv %s%s, status line %s\n", or_none(c.telemetry.csv).c_str(), every.c_str(),
                   c.telemetry.status ? "on" : "off");
  return p;
}

std::string format_trajectory_plan(const FwConfig& c, const std::vector<double>& from) {
  const TrajectoryConfig& tc = c.runtime.trajectory;
  const int n = static_cast<int>(c.joints.size());
  JointValues vmax{}, amax{};
  approach_limits(tc, n, vmax, amax);
  const bool approach = tc.approach.value_or(true);
  std::string p;
  if (tc.source == TrajectorySource::stream) {
    p += printf_text("trajectory: stream: set-points from udp %s, played at least %s behind the sender, a hold after %s "
                     "without one\n",
                     tc.udp.c_str(), seconds_text(tc.stream_delay).c_str(), seconds_text(tc.stream_timeout).c_str());
    p += "  the arm holds the pose measured at enable until the first set-point, then approaches it\n";
    return p;
  }
  const std::unique_ptr<Trajectory> t = make_trajectory(tc, joint_limits(c), "configuration");
  const TrajectorySummary s = summarize(*t, kPlanHorizon);
  std::string what(s.kind);
  if (tc.source == TrajectorySource::csv) what += " " + tc.file + (tc.after_end == AfterEnd::loop ? ", looped" : "");
  if (tc.source == TrajectorySource::waypoints) what += printf_text(" (%zu)", tc.waypoints.size());
  const std::string duration = std::isfinite(s.duration)
                                   ? printf_text("%s s, then holds its last pose", format_double(s.duration).c_str())
                                   : printf_text("no end (sampled over its first %g s)", kPlanHorizon);
  p += printf_text("trajectory: %s, %s\n", what.c_str(), duration.c_str());
  if (tc.source == TrajectorySource::hold) {
    p += "  the pose measured at enable, held (no approach needed)\n";
    return p;
  }
  p += printf_text("  %-12s %20s %16s %18s\n", "joint", "q range [rad]", "peak |qd| [rad/s]", "peak |qdd| [rad/s^2]");
  for (int j = 0; j < n; ++j) {
    const auto u = static_cast<std::size_t>(j);
    p += printf_text("  %-12s %20s %16.4g %18.4g\n", c.joints[u].name.c_str(),
                     printf_text("[%.4g, %.4g]", s.q_min[u], s.q_max[u]).c_str(), s.peak_velocity[u],
                     s.peak_acceleration[u]);
  }
  if (!approach) {
    p += "approach: off (trajectory.approach = false): the trajectory starts at the measured pose as it is\n";
    return p;
  }
  std::string limits;
  for (int j = 0; j < n; ++j)
    limits += printf_text("%s%s %g rad/s %g rad/s^2", j == 0 ? "" : ", ", c.joints[static_cast<std::size_t>(j)].name.c_str(),
                          vmax[static_cast<std::size_t>(j)], amax[static_cast<std::size_t>(j)]);
  p += printf_text("approach: from the measured pose to the trajectory's start within %s\n", limits.c_str());
  if (!from.empty()) {
    Setpoint a, b;
    for (int j = 0; j < n; ++j) a.q[static_cast<std::size_t>(j)] = from[static_cast<std::size_t>(j)];
    t->restart(a.q);
    t->sample(0.0, b);
    double far = 0.0;
    std::size_t which = 0;
    for (std::size_t j = 0; j < static_cast<std::size_t>(n); ++j)
      if (std::abs(b.q[j] - a.q[j]) > far) {
        far = std::abs(b.q[j] - a.q[j]);
        which = j;
      }
    const double T = quintic_duration(n, a, b, vmax, amax);
    p += printf_text("  from --from: %s s, %.4g rad at most (%s)\n", format_double(std::round(T * 1e3) / 1e3).c_str(),
                     far, c.joints[which].name.c_str());
  }
  return p;
}

}  // namespace sslbpinn::firmware
