// The real-time loop (see control_loop.hpp).
#include "sslbpinn/firmware/control_loop.hpp"

#include <cmath>
#include <cstdio>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/firmware/config_plan.hpp"

namespace sslbpinn::firmware {
namespace {

using Ctl = core::Controller<2>;

template <typename Theta>
void copy_in(Theta& dst, const std::vector<double>& src) {
  for (Eigen::Index i = 0; i < dst.size(); ++i) dst(i) = src[static_cast<std::size_t>(i)];
}
template <typename Theta>
std::vector<double> copy_out(const Theta& src) {
  return std::vector<double>(src.data(), src.data() + src.size());
}

bool finite(const BackendFeedback& f) noexcept {
  return std::isfinite(f.q[0]) && std::isfinite(f.q[1]) && std::isfinite(f.qd[0]) && std::isfinite(f.qd[1]);
}

SafetySupervisor<kFwJoints>::Limits supervisor_limits(const FwConfig& c) {
  SafetySupervisor<kFwJoints>::Limits l;
  l.stale_ticks = c.safety.stale_ticks;
  l.overrun_budget = c.safety.overrun_budget;
  l.overrun_window_ticks = std::max<std::int64_t>(1, std::llround(c.safety.overrun_window * c.loop.rate));
  l.stall_periods = c.safety.stall_periods;
  l.frozen_ticks = c.safety.frozen_ticks;
  l.frozen_torque = c.safety.frozen_torque;
  l.jump_margin = c.safety.jump_margin;
  for (std::size_t j = 0; j < 2; ++j) {
    l.tracking_error_max[j] = c.joints[j].tracking_error_max;
    l.torque_max[j] = c.joints[j].torque_max;
    l.velocity_max[j] = c.joints[j].velocity_max;
    l.position_min[j] = c.joints[j].position_min;
    l.position_max[j] = c.joints[j].position_max;
    std::snprintf(l.names[j].data(), l.names[j].size(), "%s", c.joints[j].name.c_str());
  }
  return l;
}

}  // namespace

struct ControlLoop::Impl {
  FwConfig cfg;
  Backend* backend;
  hal::Clock* clock;
  Ctl controller;
  core::PaperTrajectory<2> trajectory;
  SafetySupervisor<kFwJoints> supervisor;
  LoopStats stats;
  TickRing ring;
  EventRing events;
  std::int64_t period_ns;
  std::int64_t read_timeout_ns;
  std::int64_t max_age_ns;        // older feedback is stale
  std::int64_t start_ns = 0;      // t = 0 of the trajectory
  std::int64_t tick = 0;
  std::int64_t prev_wake_ns = -1;
  std::uint64_t transitions_seen = 0;
  bool late = false;              // the previous tick overran
  bool just_enabled = false;      // the next read returns what the enable's confirmation took in
  bool stop_pending = false;
  std::string stop_log;

  explicit Impl(const FwConfig& c, Backend& b, hal::Clock& k)
      : cfg(c),
        backend(&b),
        clock(&k),
        controller(c.runtime.controller),
        trajectory(core::PaperTrajectory<2>::Options{.literal_typo = c.runtime.simulation.literal_typo}),
        supervisor(supervisor_limits(c)),
        period_ns(std::llround(1e9 / c.loop.rate)),
        read_timeout_ns(std::llround(c.loop.read_timeout * 1e9 / c.loop.rate)),
        max_age_ns(feedback_max_age_ns(c)) {}

  void publish_transitions() noexcept {
    if (supervisor.transitions() != transitions_seen) {
      transitions_seen = supervisor.transitions();
      events.push(supervisor.last_transition());
    }
  }
};

ControlLoop::ControlLoop(const FwConfig& config, Backend& backend, hal::Clock& clock)
    : impl_(std::make_unique<Impl>(config, backend, clock)) {}
ControlLoop::~ControlLoop() = default;

WeightCounts ControlLoop::weight_counts() const { return firmware::weight_counts(impl_->cfg); }

void ControlLoop::set_weights(const WeightSet& w) {
  Ctl::Weights cw;
  copy_in(cw.M, w.M);
  copy_in(cw.C, w.C);
  copy_in(cw.F, w.F);
  if (!w.G.empty()) copy_in(cw.G, w.G);
  impl_->controller.reset(cw);
}

WeightSet ControlLoop::weights() const {
  const Ctl::Weights& w = impl_->controller.weights();
  WeightSet s{copy_out(w.M), copy_out(w.C), copy_out(w.F), {}};
  if (impl_->cfg.runtime.controller.gravity_net) s.G = copy_out(w.G);
  return s;
}

bool ControlLoop::enable() {
  Impl& m = *impl_;
  if (m.supervisor.state() == SupervisorState::init) m.supervisor.begin_enable(m.tick);
  m.publish_transitions();
  const std::int64_t deadline = m.clock->now_ns() + std::llround(m.cfg.safety.enable_timeout * 1e9);
  const hal::ActuatorStatus st = m.backend->enable(deadline);
  char detail[224];
  std::snprintf(detail, sizeof detail, "%.*s", static_cast<int>(st.what().size()), st.what().data());
  m.supervisor.enable_result(st.ok(), m.tick, st.ok() ? m.backend->name().data() : detail);
  m.publish_transitions();
  m.stop_pending = !st.ok();
  m.just_enabled = st.ok();
  return st.ok();
}

void ControlLoop::tick(std::int64_t deadline_ns, std::int64_t wake_ns, std::int64_t periods, int stop_signal) noexcept {
  Impl& m = *impl_;
  if (m.tick == 0) m.start_ns = deadline_ns;
  m.stats.wakeup.record_ns(wake_ns - deadline_ns);
  if (m.prev_wake_ns >= 0) m.stats.record_period(wake_ns - m.prev_wake_ns, periods * m.period_ns);
  // Whole periods missed before this tick: skipped deadlines plus its own late wake-up (a process
  // stopped in its sleep wakes on time for a deadline long past).
  const std::int64_t missed = (periods - 1) + std::max<std::int64_t>(0, (wake_ns - deadline_ns) / m.period_ns);
  const double elapsed = static_cast<double>(m.prev_wake_ns >= 0 ? wake_ns - m.prev_wake_ns : m.period_ns) * 1e-9;
  m.prev_wake_ns = wake_ns;

  BackendFeedback fb;
  m.backend->read(deadline_ns + m.read_timeout_ns, fb);
  // Feedback that is fresh by the driver's count but was received too long ago (a reply that
  // missed its deadline and is read one tick late) is stale.
  // The first read after an enable returns the replies the enable sequence confirmed within its
  // own deadline; however late the loop resumes after it, they are not a missed reply.
  const std::int64_t read_end = m.clock->now_ns();
  if (!m.just_enabled)
    for (std::size_t j = 0; j < 2; ++j)
      if (fb.rx_time_ns[j] != 0 && read_end - fb.rx_time_ns[j] > m.max_age_ns) fb.stale_mask |= 1u << j;
  m.just_enabled = false;

  // The controller never integrates a long gap in one step: the state it would integrate over is
  // gone, and the weights would jump.
  const double dt = static_cast<double>(std::min<std::int64_t>(periods, m.cfg.safety.max_dt_periods) * m.period_ns) * 1e-9;
  // The in-process plant follows the clock, whatever the controller integrates.
  const double plant_dt = static_cast<double>(periods * m.period_ns) * 1e-9;
  const double t = static_cast<double>(deadline_ns - m.start_ns) * 1e-9;
  const core::DesiredSample<2> d = m.trajectory.sample(t);
  std::array<double, 2> tau{0.0, 0.0};
  const bool running = m.supervisor.state() == SupervisorState::running;
  if (running && fb.stale_mask != 0) m.stats.stale_ticks.fetch_add(1, std::memory_order_relaxed);
  // Non-finite feedback never reaches the controller (its weights would be lost for good); stale
  // feedback does, up to the supervisor's stale_ticks. After a stall nothing is computed.
  const bool stall = missed > m.cfg.safety.stall_periods;
  const bool step = running && finite(fb) && !stall;
  if (step) {
    core::JointState<2> js;
    js.q << fb.q[0], fb.q[1];
    js.qd << fb.qd[0], fb.qd[1];
    const core::Vec<2>& u = m.controller.step(js, d, dt);
    tau = {u(0), u(1)};
  }

  SafetySupervisor<kFwJoints>::Input in;
  in.q = fb.q;
  in.qd = fb.qd;
  in.tau = tau;
  in.q_d = {d.q(0), d.q(1)};
  in.stale_mask = fb.stale_mask;
  in.saturated_mask = fb.saturated_mask;
  in.bus = fb.bus;
  in.late = m.late;
  in.missed_periods = missed;
  in.elapsed = elapsed;
  in.fault = fb.fault;
  in.stop_signal = stop_signal != 0;
  in.signal_number = stop_signal;
  // The last tick of the run is the one whose period ends at the duration (time, not a tick count:
  // skipped periods do not stretch the run).
  in.shutdown = m.cfg.loop.duration > 0.0 && t + 1.5 * static_cast<double>(m.period_ns) * 1e-9 > m.cfg.loop.duration;
  if (m.supervisor.check(in, m.tick)) m.stop_pending = true;
  m.publish_transitions();

  if (m.supervisor.torque_allowed()) {
    m.backend->write(tau, plant_dt);
  } else if (m.stop_pending) {
    // The first thing a stop sends: zero torque (the disable follows in finish_safe_stop).
    tau = {0.0, 0.0};
    m.backend->write(tau, plant_dt);
  }

  TickRecord rec;
  rec.tick = m.tick;
  rec.t = t;
  rec.dt = dt;
  rec.q = fb.q;
  rec.qd = fb.qd;
  rec.tau = tau;
  rec.state = m.supervisor.state();
  rec.stepped = step;
  rec.stale_mask = fb.stale_mask;
  for (int j = 0; j < 2; ++j) {
    const auto u = static_cast<std::size_t>(j);
    rec.q_d[u] = d.q(j);
    rec.qd_d[u] = d.qd(j);
    rec.qdd_d[u] = d.qdd(j);
  }
  if (step) {
    const Ctl::Diagnostics& D = m.controller.diagnostics();
    for (int j = 0; j < 2; ++j) {
      const auto u = static_cast<std::size_t>(j);
      rec.e[u] = D.e(j);
      rec.r[u] = D.r(j);
      rec.phi_F[u] = D.phi_F(j);
      rec.phi_G[u] = D.phi_G(j);
    }
    for (int i = 0; i < 4; ++i) {
      rec.phi_M[static_cast<std::size_t>(i)] = D.phi_M(i);
      rec.phi_C[static_cast<std::size_t>(i)] = D.phi_C(i);
    }
    rec.etilde = D.etilde;
    rec.skew = D.skew_residual;
    const Ctl::Weights& w = m.controller.weights();
    rec.theta = {w.M.norm(), w.C.norm(), w.F.norm(), w.G.norm()};
  } else {
    for (int j = 0; j < 2; ++j) rec.e[static_cast<std::size_t>(j)] = fb.q[static_cast<std::size_t>(j)] - d.q(j);
  }
  m.ring.push(rec);

  ++m.tick;
  m.stats.ticks.store(static_cast<std::uint64_t>(m.tick), std::memory_order_relaxed);
  m.stats.compute.record_ns(m.clock->now_ns() - wake_ns);
}

void ControlLoop::finish_safe_stop() {
  Impl& m = *impl_;
  if (!m.stop_pending) return;
  m.stop_pending = false;
  const std::int64_t deadline = m.clock->now_ns() + std::llround(m.cfg.safety.disable_timeout * 1e9);
  const hal::ActuatorStatus st = m.backend->disable(deadline);
  char detail[224];
  std::snprintf(detail, sizeof detail, "%.*s", static_cast<int>(st.what().size()), st.what().data());
  m.supervisor.disable_result(st.ok(), m.tick, detail);
  m.publish_transitions();
  const StopReason r = m.supervisor.reason();
  if (r == StopReason::stale_feedback || r == StopReason::bus_off || r == StopReason::error_passive ||
      r == StopReason::actuator_fault || r == StopReason::stall || !st.ok())
    m.stop_log += m.backend->flush_tx_queue() + "\n";
}

void ControlLoop::run(LoopRequests& rq) {
  Impl& m = *impl_;
  std::int64_t deadline = m.clock->now_ns() + m.period_ns;
  std::int64_t periods = 1;
  for (;;) {
    m.clock->sleep_until(deadline);
    const std::int64_t wake = m.clock->now_ns();
    const bool stop = rq.stop.load(std::memory_order_relaxed);
    tick(deadline, wake, periods, stop ? std::max(1, rq.signal.load(std::memory_order_relaxed)) : 0);
    const SupervisorState s = m.supervisor.state();
    if (m.stop_pending) finish_safe_stop();
    if (s == SupervisorState::running && rq.reenable.exchange(false)) {
      // Only a request made in safe-stop counts: one remembered from now would restart the arm
      // after whatever stops it next.
      m.supervisor.notice(m.tick - 1, "re-enable request (SIGUSR1) while running: dropped");
      m.publish_transitions();
    }
    if (s == SupervisorState::safe_stop || s == SupervisorState::fault) {
      const StopReason r = m.supervisor.reason();
      // Holding in safe-stop still ends with the run's duration.
      const bool over = m.cfg.loop.duration > 0.0 &&
                        static_cast<double>(deadline + m.period_ns - m.start_ns) * 1e-9 >= m.cfg.loop.duration;
      if (s == SupervisorState::fault || m.cfg.safety.on_safe_stop == OnSafeStop::exit || r == StopReason::signal ||
          r == StopReason::shutdown || rq.stop.load() || over)
        break;
      if (rq.reenable.exchange(false) && m.supervisor.request_reenable(m.tick)) {
        m.publish_transitions();
        enable();
        if (rq.reenable.exchange(false)) {
          m.supervisor.notice(m.tick, "re-enable request (SIGUSR1) during the enable sequence: dropped");
          m.publish_transitions();
        }
      }
    }
    const std::int64_t end = m.clock->now_ns();
    periods = 1;
    m.late = false;
    if (end > deadline + m.period_ns) {
      // Late: count it and resume at the next period boundary after now.
      const std::int64_t behind = (end - deadline) / m.period_ns;
      periods = behind + 1;
      m.late = true;
      m.stats.overruns.fetch_add(1, std::memory_order_relaxed);
      m.stats.skipped_periods.fetch_add(static_cast<std::uint64_t>(behind), std::memory_order_relaxed);
    }
    deadline += periods * m.period_ns;
  }
}

const SafetySupervisor<kFwJoints>& ControlLoop::supervisor() const noexcept { return impl_->supervisor; }
LoopStats& ControlLoop::stats() noexcept { return impl_->stats; }
TickRing& ControlLoop::ticks() noexcept { return impl_->ring; }
EventRing& ControlLoop::events() noexcept { return impl_->events; }
std::int64_t ControlLoop::period_ns() const noexcept { return impl_->period_ns; }
std::int64_t ControlLoop::tick_count() const noexcept { return impl_->tick; }
const std::string& ControlLoop::stop_log() const noexcept { return impl_->stop_log; }
bool ControlLoop::stop_pending() const noexcept { return impl_->stop_pending; }

}  // namespace sslbpinn::firmware
