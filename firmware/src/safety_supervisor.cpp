// SPDX-License-Identifier: Apache-2.0
// The safety supervisor's transitions and checks (see safety_supervisor.hpp).
#include "sslbpinn/firmware/safety_supervisor.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <csignal>
#include <cstring>

#include <string.h>  // sigabbrev_np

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
    case StopReason::drive_fault: return "drive fault";
    case StopReason::stall: return "stall";
    case StopReason::feedback_saturated: return "feedback saturated";
    case StopReason::frozen_feedback: return "frozen feedback";
    case StopReason::position_jump: return "position jump";
    case StopReason::tracking_error: return "tracking error";
  }
  return "?";
}

std::string_view Transition::text() const noexcept { return {detail.data(), std::strlen(detail.data())}; }

template <std::size_t N>
SafetySupervisor<N>::SafetySupervisor(const Limits& limits) noexcept : limits_(limits) {
  if (limits_.overrun_budget > kMaxOverrunBudget) limits_.overrun_budget = kMaxOverrunBudget;
  for (std::size_t j = 0; j < N; ++j) {
    JointLabel& l = limits_.names[j];
    l.back() = '\0';
    if (l[0] == '\0') std::snprintf(l.data(), l.size(), "joint %zu", j);
  }
}

template <std::size_t N>
bool SafetySupervisor<N>::go(SupervisorState to, StopReason why, int joint, std::int64_t tick, const char* fmt,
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

template <std::size_t N>
bool SafetySupervisor<N>::begin_enable(std::int64_t tick) noexcept {
  if (state_ != SupervisorState::init) return false;
  return go(SupervisorState::enabling, StopReason::none, -1, tick, "enabling the drives");
}

template <std::size_t N>
bool SafetySupervisor<N>::enable_result(bool ok, std::int64_t tick, const char* detail) noexcept {
  if (state_ != SupervisorState::enabling) return false;
  stale_run_ = {};
  late_head_ = late_count_ = 0;
  have_prev_ = {};
  frozen_run_ = {};
  since_prev_ = {};
  prev_tau_ = {};
  if (ok) return go(SupervisorState::running, StopReason::none, -1, tick, "drives enabled: %s", detail);
  return go(SupervisorState::safe_stop, StopReason::enable_failed, -1, tick, "%s", detail);
}

template <std::size_t N>
bool SafetySupervisor<N>::stop(StopReason why, std::int64_t tick, const char* detail) noexcept {
  if (state_ != SupervisorState::running && state_ != SupervisorState::enabling && state_ != SupervisorState::init)
    return false;
  return go(SupervisorState::safe_stop, why, -1, tick, "%s", detail);
}

template <std::size_t N>
void SafetySupervisor<N>::disable_result(bool ok, std::int64_t tick, const char* detail) noexcept {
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

template <std::size_t N>
bool SafetySupervisor<N>::request_reenable(std::int64_t tick) noexcept {
  if (state_ != SupervisorState::safe_stop) return false;
  if (reason_ == StopReason::signal || reason_ == StopReason::shutdown) return false;
  return go(SupervisorState::enabling, StopReason::none, -1, tick, "re-enable requested after %s",
            to_string(reason_).data());
}

template <std::size_t N>
void SafetySupervisor<N>::notice(std::int64_t tick, const char* text) noexcept {
  // A notice changes nothing: a safe-stop keeps its reason.
  const StopReason keep = reason_;
  go(state_, StopReason::none, -1, tick, "%s", text);
  reason_ = keep;
}

namespace {
// "HUP", "RTMIN+3", ... (sigabbrev_np has no names for the real-time signals).
struct SignalName {
  char text[16];
};
SignalName signal_name(int sig) noexcept {
  SignalName n{};
  if (sig >= SIGRTMIN && sig <= SIGRTMAX) {
    std::snprintf(n.text, sizeof n.text, "RTMIN+%d", sig - SIGRTMIN);
  } else {
    const char* abbrev = sig > 0 ? sigabbrev_np(sig) : nullptr;
    std::snprintf(n.text, sizeof n.text, "%s", abbrev != nullptr ? abbrev : "?");
  }
  return n;
}
}  // namespace

template <std::size_t N>
bool SafetySupervisor<N>::check(const Input& in, std::int64_t tick) noexcept {
  if (state_ != SupervisorState::running) {
    if (in.stop_signal && (state_ == SupervisorState::enabling || state_ == SupervisorState::init))
      return go(SupervisorState::safe_stop, StopReason::signal, -1, tick, "SIG%s (%d) while %s",
                signal_name(in.signal_number).text, in.signal_number, to_string(state_).data());
    return false;
  }
  const Limits& L = limits_;
  // Order: what makes the other numbers meaningless first (a stall, no data, bad data, bus), then
  // limits. After a stall the readings and the command are from before it: nothing else counts.
  if (in.missed_periods > L.stall_periods)
    return go(SupervisorState::safe_stop, StopReason::stall, -1, tick,
              "the loop missed %lld periods (%.4g s since the previous tick; limit %lld periods)",
              static_cast<long long>(in.missed_periods), in.elapsed, static_cast<long long>(L.stall_periods));
  for (std::size_t j = 0; j < N; ++j) {
    stale_run_[j] = (in.stale_mask >> j & 1u) ? stale_run_[j] + 1 : 0;
    if (stale_run_[j] > L.stale_ticks)
      return go(SupervisorState::safe_stop, StopReason::stale_feedback, static_cast<int>(j), tick,
                "%s: no fresh feedback for %d ticks (limit %d)", L.names[j].data(), stale_run_[j], L.stale_ticks);
  }
  for (std::size_t j = 0; j < N; ++j) {
    const double v[3] = {in.q[j], in.qd[j], in.tau[j]};
    const char* names[3] = {"q", "qd", "tau"};
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(v[i]))
        return go(SupervisorState::safe_stop, StopReason::not_finite, static_cast<int>(j), tick,
                  "%s: %s = %g", L.names[j].data(), names[i], v[i]);
  }
  if (in.bus == hal::BusState::bus_off)
    return go(SupervisorState::safe_stop, StopReason::bus_off, -1, tick, "the CAN controller is bus-off");
  if (in.bus == hal::BusState::error_passive)
    return go(SupervisorState::safe_stop, StopReason::error_passive, -1, tick, "the CAN controller is error-passive");
  if (!in.fault.ok()) {
    const std::string_view what = in.fault.what();
    return go(SupervisorState::safe_stop,
              in.fault.error == hal::ActuatorError::drive_fault ? StopReason::drive_fault : StopReason::actuator_fault,
              in.fault.joint, tick, "%.*s", static_cast<int>(what.size()), what.data());
  }
  for (std::size_t j = 0; j < N; ++j)
    if ((in.saturated_mask >> j & 1u) != 0)
      return go(SupervisorState::safe_stop, StopReason::feedback_saturated, static_cast<int>(j), tick,
                "%s: q = %.4g rad, qd = %.4g rad/s: a reading at the end of the drive's range is a bound, "
                "not a value",
                L.names[j].data(), in.q[j], in.qd[j]);
  for (std::size_t j = 0; j < N; ++j) {
    if (std::abs(in.tau[j]) > L.torque_max[j])
      return go(SupervisorState::safe_stop, StopReason::torque_limit, static_cast<int>(j), tick,
                "%s: |tau| = %.4g N m > torque_max %.4g N m", L.names[j].data(), std::abs(in.tau[j]), L.torque_max[j]);
    if (std::abs(in.qd[j]) > L.velocity_max[j])
      return go(SupervisorState::safe_stop, StopReason::velocity_limit, static_cast<int>(j), tick,
                "%s: |qd| = %.4g rad/s > velocity_max %.4g rad/s", L.names[j].data(), std::abs(in.qd[j]), L.velocity_max[j]);
    if (in.q[j] < L.position_min[j] || in.q[j] > L.position_max[j])
      return go(SupervisorState::safe_stop, StopReason::position_limit, static_cast<int>(j), tick,
                "%s: q = %.4g rad outside [%.4g, %.4g] rad", L.names[j].data(), in.q[j], L.position_min[j], L.position_max[j]);
  }
  if (check_plausible(in, tick)) return true;
  // Sliding window: the late ticks among the last overrun_window_ticks ticks.
  constexpr int kRing = kMaxOverrunBudget + 1;
  while (late_count_ > 0 && tick - late_ticks_[static_cast<std::size_t>(late_head_)] >= L.overrun_window_ticks) {
    late_head_ = (late_head_ + 1) % kRing;
    --late_count_;
  }
  if (in.late) {
    late_ticks_[static_cast<std::size_t>((late_head_ + late_count_) % kRing)] = tick;
    ++late_count_;
    if (late_count_ > L.overrun_budget)
      return go(SupervisorState::safe_stop, StopReason::overrun_budget, -1, tick,
                "%d late ticks within the last %lld ticks (budget %d)", late_count_,
                static_cast<long long>(L.overrun_window_ticks), L.overrun_budget);
  }
  if (in.stop_signal)
    return go(SupervisorState::safe_stop, StopReason::signal, -1, tick, "SIG%s (%d) received",
              signal_name(in.signal_number).text, in.signal_number);
  if (in.shutdown) return go(SupervisorState::safe_stop, StopReason::shutdown, -1, tick, "end of the run");
  return false;
}

template <std::size_t N>
bool SafetySupervisor<N>::check_plausible(const Input& in, std::int64_t tick) noexcept {
  const Limits& L = limits_;
  for (std::size_t j = 0; j < N; ++j) {
    const auto jj = static_cast<int>(j);
    if ((in.stale_mask >> j & 1u) != 0) {
      since_prev_[j] += in.elapsed;  // a reading that did not come: the next is compared over the gap
      continue;
    }
    if (have_prev_[j]) {
      const double since = since_prev_[j] + in.elapsed;
      const double moved = std::abs(in.q[j] - prev_q_[j]);
      const double allowed = L.velocity_max[j] * since + L.jump_margin;
      if (moved > allowed)
        return go(SupervisorState::safe_stop, StopReason::position_jump, jj, tick,
                  "%s: q moved %.4g rad in %.4g s (velocity_max %.4g rad/s and jump_margin %.4g rad allow "
                  "%.4g rad)",
                  L.names[j].data(), moved, since, L.velocity_max[j], L.jump_margin, allowed);
      const bool same = in.q[j] == prev_q_[j] && in.qd[j] == prev_qd_[j];
      const bool loaded = std::abs(prev_tau_[j]) >= L.frozen_torque * L.torque_max[j] && prev_tau_[j] != 0.0;
      frozen_run_[j] = same && loaded ? frozen_run_[j] + 1 : 0;
      if (L.frozen_ticks > 0 && frozen_run_[j] > L.frozen_ticks)
        return go(SupervisorState::safe_stop, StopReason::frozen_feedback, jj, tick,
                  "%s: q = %.6g rad, qd = %.6g rad/s unchanged for %d readings under |tau| >= %.4g N m "
                  "(limit %d)",
                  L.names[j].data(), in.q[j], in.qd[j], frozen_run_[j], L.frozen_torque * L.torque_max[j], L.frozen_ticks);
    }
    prev_q_[j] = in.q[j];
    prev_qd_[j] = in.qd[j];
    since_prev_[j] = 0.0;
    have_prev_[j] = true;
    const double err = std::abs(in.q[j] - in.q_d[j]);
    if (L.tracking_error_max[j] > 0.0 && err > L.tracking_error_max[j])
      return go(SupervisorState::safe_stop, StopReason::tracking_error, jj, tick,
                "%s: |q - q_d| = %.4g rad > tracking_error_max %.4g rad (q = %.4g, q_d = %.4g)",
                L.names[j].data(), err,
                L.tracking_error_max[j], in.q[j], in.q_d[j]);
  }
  prev_tau_ = in.tau;
  return false;
}

template class SafetySupervisor<1>;
template class SafetySupervisor<2>;
template class SafetySupervisor<3>;
template class SafetySupervisor<4>;
template class SafetySupervisor<5>;
template class SafetySupervisor<6>;
template class SafetySupervisor<7>;
template class SafetySupervisor<8>;

}  // namespace sslbpinn::firmware
