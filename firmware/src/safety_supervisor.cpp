// The safety supervisor's transitions and checks (see safety_supervisor.hpp).
#include "sslbpinn/firmware/safety_supervisor.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace sslbpinn::firmware {

std::string_view to_string(SupervisorState s) noexcept {
  switch (s) {
    case SupervisorState::init: return "init";
    case SupervisorState::enabling: return "enabling";
    case SupervisorState::running: return "running";
    case SupervisorState::safe_stop: return "safe-stop";
    case SupervisorState::fault: return "fault";
  }
  return "?";
}

std::string_view to_string(StopReason r) noexcept {
  switch (r) {
    case StopReason::none: return "none";
    case StopReason::stale_feedback: return "stale feedback";
    case StopReason::not_finite: return "not finite";
    case StopReason::torque_limit: return "torque limit";
    case StopReason::velocity_limit: return "velocity limit";
    case StopReason::position_limit: return "position limit";
    case StopReason::bus_off: return "bus-off";
    case StopReason::error_passive: return "error-passive";
    case StopReason::overrun_budget: return "overrun budget";
    case StopReason::signal: return "signal";
    case StopReason::shutdown: return "shutdown";
    case StopReason::enable_failed: return "enable failed";
    case StopReason::disable_failed: return "disable failed";
    case StopReason::actuator_fault: return "actuator fault";
  }
  return "?";
}

std::string_view Transition::text() const noexcept { return {detail.data(), std::strlen(detail.data())}; }

bool SafetySupervisor::go(SupervisorState to, StopReason why, int joint, std::int64_t tick, const char* fmt,
                          ...) noexcept {
  last_ = Transition{};
  last_.tick = tick;
  last_.from = state_;
  last_.to = to;
  last_.reason = why;
  last_.joint = joint;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(last_.detail.data(), last_.detail.size(), fmt, ap);
  va_end(ap);
  state_ = to;
  // A fault after a stop keeps the stop's reason (what went wrong first); the transition names both.
  if (to == SupervisorState::safe_stop || (to == SupervisorState::fault && reason_ == StopReason::none)) reason_ = why;
  ++transitions_;
  return true;
}

bool SafetySupervisor::begin_enable(std::int64_t tick) noexcept {
  if (state_ != SupervisorState::init) return false;
  return go(SupervisorState::enabling, StopReason::none, -1, tick, "enabling the drives");
}

bool SafetySupervisor::enable_result(bool ok, std::int64_t tick, const char* detail) noexcept {
  if (state_ != SupervisorState::enabling) return false;
  stale_run_ = {};
  window_overruns_ = 0;
  window_start_ = tick;
  if (ok) return go(SupervisorState::running, StopReason::none, -1, tick, "drives enabled: %s", detail);
  return go(SupervisorState::safe_stop, StopReason::enable_failed, -1, tick, "%s", detail);
}

bool SafetySupervisor::stop(StopReason why, std::int64_t tick, const char* detail) noexcept {
  if (state_ != SupervisorState::running && state_ != SupervisorState::enabling && state_ != SupervisorState::init)
    return false;
  return go(SupervisorState::safe_stop, why, -1, tick, "%s", detail);
}

void SafetySupervisor::disable_result(bool ok, std::int64_t tick, const char* detail) noexcept {
  if (state_ != SupervisorState::safe_stop || ok) return;
  // Drives that stopped answering cannot confirm the disable: that is the stop's premise, not a
  // second failure. The zero-torque command and the disable went out; the state stays safe-stop,
  // and a re-enable runs the whole enable sequence, which succeeds only once the drives answer.
  if (reason_ == StopReason::stale_feedback) {
    go(SupervisorState::safe_stop, StopReason::stale_feedback, -1, tick,
       "disable not confirmed (%s): the drives are unreachable", detail);
    return;
  }
  go(SupervisorState::fault, StopReason::disable_failed, -1, tick, "after %s: %s",
     to_string(reason_).data(), detail);
}

bool SafetySupervisor::request_reenable(std::int64_t tick) noexcept {
  if (state_ != SupervisorState::safe_stop) return false;
  if (reason_ == StopReason::signal || reason_ == StopReason::shutdown) return false;
  return go(SupervisorState::enabling, StopReason::none, -1, tick, "re-enable requested after %s",
            to_string(reason_).data());
}

bool SafetySupervisor::check(const Input& in, std::int64_t tick) noexcept {
  if (state_ != SupervisorState::running) {
    if (in.stop_signal && (state_ == SupervisorState::enabling || state_ == SupervisorState::init))
      return go(SupervisorState::safe_stop, StopReason::signal, -1, tick, "SIGINT/SIGTERM while %s",
                to_string(state_).data());
    return false;
  }
  const Limits& L = limits_;
  // Order: what makes the other numbers meaningless first (no data, bad data, bus), then limits.
  for (std::size_t j = 0; j < N; ++j) {
    stale_run_[j] = (in.stale_mask >> j & 1u) ? stale_run_[j] + 1 : 0;
    if (stale_run_[j] > L.stale_ticks)
      return go(SupervisorState::safe_stop, StopReason::stale_feedback, static_cast<int>(j), tick,
                "joint %zu: no fresh feedback for %d ticks (limit %d)", j, stale_run_[j], L.stale_ticks);
  }
  for (std::size_t j = 0; j < N; ++j) {
    const double v[3] = {in.q[j], in.qd[j], in.tau[j]};
    const char* names[3] = {"q", "qd", "tau"};
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(v[i]))
        return go(SupervisorState::safe_stop, StopReason::not_finite, static_cast<int>(j), tick,
                  "joint %zu: %s = %g", j, names[i], v[i]);
  }
  if (in.bus == hal::BusState::bus_off)
    return go(SupervisorState::safe_stop, StopReason::bus_off, -1, tick, "the CAN controller is bus-off");
  if (in.bus == hal::BusState::error_passive)
    return go(SupervisorState::safe_stop, StopReason::error_passive, -1, tick, "the CAN controller is error-passive");
  if (in.actuator_fault)
    return go(SupervisorState::safe_stop, StopReason::actuator_fault, -1, tick, "the motor driver reported a fault");
  for (std::size_t j = 0; j < N; ++j) {
    if (std::abs(in.tau[j]) > L.torque_max[j])
      return go(SupervisorState::safe_stop, StopReason::torque_limit, static_cast<int>(j), tick,
                "joint %zu: |tau| = %.4g N m > torque_max %.4g N m", j, std::abs(in.tau[j]), L.torque_max[j]);
    if (std::abs(in.qd[j]) > L.velocity_max[j])
      return go(SupervisorState::safe_stop, StopReason::velocity_limit, static_cast<int>(j), tick,
                "joint %zu: |qd| = %.4g rad/s > velocity_max %.4g rad/s", j, std::abs(in.qd[j]), L.velocity_max[j]);
    if (in.q[j] < L.position_min[j] || in.q[j] > L.position_max[j])
      return go(SupervisorState::safe_stop, StopReason::position_limit, static_cast<int>(j), tick,
                "joint %zu: q = %.4g rad outside [%.4g, %.4g] rad", j, in.q[j], L.position_min[j], L.position_max[j]);
  }
  if (tick - window_start_ >= L.overrun_window_ticks) {
    window_start_ = tick;
    window_overruns_ = 0;
  }
  if (in.late && ++window_overruns_ > L.overrun_budget)
    return go(SupervisorState::safe_stop, StopReason::overrun_budget, -1, tick,
              "%d late ticks within %lld ticks (budget %d)", window_overruns_,
              static_cast<long long>(L.overrun_window_ticks), L.overrun_budget);
  if (in.stop_signal)
    return go(SupervisorState::safe_stop, StopReason::signal, -1, tick, "SIGINT/SIGTERM received");
  if (in.shutdown) return go(SupervisorState::safe_stop, StopReason::shutdown, -1, tick, "end of the run");
  return false;
}

}  // namespace sslbpinn::firmware
