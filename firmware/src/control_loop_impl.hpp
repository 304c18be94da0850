// SPDX-License-Identifier: Apache-2.0
// ControlLoopN<N, Bias, Width>: the loop of control_loop.hpp for N joints and networks of that shape.
// Included by the generated translation units only (control_loop_n.cpp.in for the paper's shape and
// each N, control_loop_shape.cpp.in for the other shapes), so each compiles once and in parallel.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/trajectory.hpp"
#include "sslbpinn/sim_hal/sim_actuators.hpp"

namespace sslbpinn::firmware {

// The run metrics' norms at the simulated plant's true state (docs/math.md, section 6):
// f~ = (M - Phi_M) qdd + (C - Phi_C) qd + (F - Phi_F) + (G - Phi_G), with the plant's qdd, its
// trailing mean and qdd_d.
template <int N, typename Ctl>
class TruthProbe {
 public:
  using Vec = core::Vec<N>;
  using Mat = core::Mat<N>;

  TruthProbe(const sim::SimActuators<N>& arm, double window_s, double rate)
      : arm_(&arm), qdd_mean_(static_cast<std::size_t>(std::max(1L, std::lround(window_s * rate))), N) {}

  void evaluate(const Vec& tau, const core::DesiredSample<N>& d, const typename Ctl::Diagnostics& D,
                RmsValues& n) noexcept {
    const Vec& q = arm_->true_q();
    const Vec& qd = arm_->true_qd();
    const auto& plant = arm_->plant();
    const sim::ArmModel<N>& model = plant.plant();
    const Vec qdd = plant.acceleration(q, qd, tau);
    const std::vector<double>& avg = qdd_mean_.push(qdd.data());
    const Vec qdd_avg = Eigen::Map<const Vec>(avg.data());
    const Mat dM = model.M(q) - core::unvec<N>(D.phi_M);
    const Mat dC = model.C(q, qd) - core::unvec<N>(D.phi_C);
    const Vec dF = model.F(qd) - D.phi_F;
    const Vec rest = dC * qd + dF + (model.G(q) - D.phi_G);
    const Vec e = q - d.q;
    n[static_cast<std::size_t>(Rms::e)] = e.norm();
    n[static_cast<std::size_t>(Rms::tau)] = tau.norm();
    n[static_cast<std::size_t>(Rms::ftilde)] = (dM * qdd + rest).norm();
    n[static_cast<std::size_t>(Rms::ftilde_avg)] = (dM * qdd_avg + rest).norm();
    n[static_cast<std::size_t>(Rms::ftilde_des)] = (dM * d.qdd + rest).norm();
    n[static_cast<std::size_t>(Rms::M)] = dM.norm();
    n[static_cast<std::size_t>(Rms::C)] = dC.norm();
    n[static_cast<std::size_t>(Rms::F)] = dF.norm();
    n[static_cast<std::size_t>(Rms::Etilde)] = std::abs(D.etilde);
    n[static_cast<std::size_t>(Rms::skew)] = std::abs(D.skew_residual);
  }

 private:
  const sim::SimActuators<N>* arm_;
  TrailingMean qdd_mean_;
};

template <int N, core::BiasNode Bias = core::BiasNode::appended, int Width = 7>
class ControlLoopN final : public ControlLoop {
 public:
  using Ctl = core::Controller<N, Bias, core::TanhKind::fast, Width>;
  using Supervisor = SafetySupervisor<static_cast<std::size_t>(N)>;
  static constexpr NetworkShape kShape{Bias, Width};
  // weight_counts (weights_file.hpp) computes kappa by formula, for shapes not compiled too.
  static_assert(network_params(kShape, N, N * N) == Ctl::NetM::kParams &&
                network_params(kShape, 2 * N, N * N) == Ctl::NetC::kParams &&
                network_params(kShape, N, N) == Ctl::NetF::kParams && network_params(kShape, N, N) == Ctl::NetG::kParams);

  ControlLoopN(const FwConfig& c, hal::JointActuators& a, hal::Clock& k, const LoopOptions& o)
      : cfg_(c),
        actuators_(&a),
        clock_(&k),
        sink_(o.sink),
        controller_(std::make_unique<Ctl>(controller_config<N>(c.runtime.controller))),
        owned_trajectory_(o.trajectory != nullptr ? nullptr : own_trajectory(c, o.limp)),
        trajectory_(o.trajectory != nullptr ? o.trajectory : owned_trajectory_.get()),
        // On unless switched off (sslbpinn-sim switches it off for the paper's set-up: loop_config).
        approach_on_(c.runtime.trajectory.approach.value_or(true)),
        limp_(o.limp),
        supervisor_(limits(c, o.limp)),
        period_ns_(std::llround(1e9 / c.loop.rate)),
        period_s_(1.0 / c.loop.rate),
        read_timeout_ns_(std::llround(c.loop.read_timeout * 1e9 / c.loop.rate)),
        max_age_ns_(feedback_max_age_ns(c)) {
    if (c.runtime.controller.algebraic_loop == core::AlgebraicLoop::exact_solve) {
      loop_ws_ = std::make_unique<typename Ctl::LoopSolveWorkspace>();
      controller_->attach_loop_solve_workspace(loop_ws_.get());
    }
    if (const auto* sim = dynamic_cast<const sim::SimActuators<N>*>(&a))
      truth_.emplace(*sim, c.runtime.simulation.qdd_average_window, c.loop.rate);
  }

  [[nodiscard]] int joints() const noexcept override { return N; }

  void set_weights(const WeightSet& w) override {
    typename Ctl::Weights cw;
    copy_in(cw.M, w.M);
    copy_in(cw.C, w.C);
    copy_in(cw.F, w.F);
    if (!w.G.empty()) copy_in(cw.G, w.G);
    controller_->reset(cw);
  }
  [[nodiscard]] WeightSet weights() const override {
    const typename Ctl::Weights& w = controller_->weights();
    WeightSet s{copy_out(w.M), copy_out(w.C), copy_out(w.F), {}};
    if (cfg_.runtime.controller.gravity_net) s.G = copy_out(w.G);
    return s;
  }
  [[nodiscard]] WeightCounts weight_counts() const noexcept override {
    return firmware::weight_counts(N, cfg_.runtime.controller.gravity_net, kShape);
  }
  [[nodiscard]] std::array<double, 4> theta_norms() const noexcept override {
    const typename Ctl::Weights& w = controller_->weights();
    return {w.M.norm(), w.C.norm(), w.F.norm(), cfg_.runtime.controller.gravity_net ? w.G.norm() : 0.0};
  }
  [[nodiscard]] ControllerCounts controller_counts() const noexcept override {
    const typename Ctl::Counters& c = controller_->counters();
    return {static_cast<long>(c.M.active + c.C.active + c.F.active + c.G.active),
            static_cast<long>(c.M.clipped + c.C.clipped + c.F.clipped + c.G.clipped),
            static_cast<long>(c.loop_not_contracting)};
  }

  bool enable() override {
    if (supervisor_.state() == SupervisorState::init) supervisor_.begin_enable(tick_);
    publish_transitions();
    const std::int64_t deadline = clock_->now_ns() + std::llround(cfg_.safety.enable_timeout * 1e9);
    const hal::ActuatorStatus st = actuators_->enable(deadline);
    char detail[224];
    std::snprintf(detail, sizeof detail, "%.*s", static_cast<int>(st.what().size()), st.what().data());
    supervisor_.enable_result(st.ok(), tick_, st.ok() ? actuators_->name().data() : detail);
    publish_transitions();
    stop_pending_ = !st.ok();
    just_enabled_ = st.ok();
    // Every enable starts the motion again from the pose the next read measures.
    if (st.ok()) phase_ = Phase::start;
    return st.ok();
  }

  void tick(std::int64_t deadline_ns, std::int64_t wake_ns, std::int64_t periods, int stop_signal) noexcept override {
    if (tick_ == 0) start_ns_ = deadline_ns;
    stats_.wakeup.record_ns(wake_ns - deadline_ns);
    if (prev_wake_ns_ >= 0) stats_.record_period(wake_ns - prev_wake_ns_, periods * period_ns_);
    // Whole periods missed before this tick: skipped deadlines plus its own late wake-up (a process
    // stopped in its sleep wakes on time for a deadline long past).
    const std::int64_t missed = (periods - 1) + std::max<std::int64_t>(0, (wake_ns - deadline_ns) / period_ns_);
    const double elapsed = static_cast<double>(prev_wake_ns_ >= 0 ? wake_ns - prev_wake_ns_ : period_ns_) * 1e-9;
    prev_wake_ns_ = wake_ns;

    const hal::ActuatorStatus read = actuators_->read_until(deadline_ns + read_timeout_ns_);
    // Feedback that is fresh by the driver's count but was received too long ago (a reply that
    // missed its deadline and is read one tick late) is stale. The first read after an enable
    // returns the replies the enable sequence confirmed within its own deadline; however late the
    // loop resumes after it, they are not a missed reply.
    const std::int64_t read_end = clock_->now_ns();
    typename Supervisor::Input in;
    bool finite = true;
    for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
      const hal::JointFeedback& f = actuators_->feedback(j);
      in.q[j] = f.position;
      in.qd[j] = f.velocity;
      finite = finite && std::isfinite(f.position) && std::isfinite(f.velocity);
      const bool old = !just_enabled_ && f.rx_time_ns != 0 && read_end - f.rx_time_ns > max_age_ns_;
      if (!f.fresh || old) in.stale_mask |= 1u << j;
      if (f.saturated) in.saturated_mask |= 1u << j;
    }
    just_enabled_ = false;

    // The controller never integrates a long gap in one step: the state it would integrate over is
    // gone, and the weights would jump. Its dt is a whole number of periods of 1 / rate, and t the
    // deadline's period count times the period, so a loop on a virtual clock computes the offline
    // simulation's numbers to the bit.
    const double dt = static_cast<double>(std::min<std::int64_t>(periods, cfg_.safety.max_dt_periods)) * period_s_;
    const double t = static_cast<double>((deadline_ns - start_ns_) / period_ns_) * period_s_;
    const bool running = supervisor_.state() == SupervisorState::running;
    if (running && phase_ == Phase::start && finite && !limp_) begin_motion(in.q, deadline_ns);
    const core::DesiredSample<N> d = desired(deadline_ns, running);
    core::Vec<N> tau = core::Vec<N>::Zero();
    if (running && in.stale_mask != 0) stats_.stale_ticks.fetch_add(1, std::memory_order_relaxed);
    // Non-finite feedback never reaches the controller (its weights would be lost for good); stale
    // feedback does, up to the supervisor's stale_ticks. After a stall nothing is computed.
    const bool stall = missed > cfg_.safety.stall_periods;
    const bool step = running && finite && !stall && !limp_;

    TickRecord& rec = record_;
    rec = TickRecord{};
    rec.joints = N;
    if (step) {
      rec.theta = theta_norms();
      core::JointState<N> js;
      for (int j = 0; j < N; ++j) {
        js.q(j) = in.q[static_cast<std::size_t>(j)];
        js.qd(j) = in.qd[static_cast<std::size_t>(j)];
      }
      tau = controller_->step(js, d, dt);
      if (truth_) {
        truth_->evaluate(tau, d, controller_->diagnostics(), rec.truth);
        rec.has_truth = true;
      }
    }

    for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
      in.tau[j] = tau(static_cast<int>(j));
      in.q_d[j] = d.q(static_cast<int>(j));
    }
    in.bus = actuators_->bus_state();
    in.late = late_;
    in.missed_periods = missed;
    in.elapsed = elapsed;
    if (read.error != hal::ActuatorError::none && read.error != hal::ActuatorError::no_reply) in.fault = read;
    in.stop_signal = stop_signal != 0;
    in.signal_number = stop_signal;
    // The last tick of the run is the one whose period ends at the duration (time, not a tick count:
    // skipped periods do not stretch the run).
    in.shutdown = cfg_.loop.duration > 0.0 && t + 1.5 * period_s_ > cfg_.loop.duration;
    if (supervisor_.check(in, tick_)) stop_pending_ = true;
    publish_transitions();

    if (supervisor_.torque_allowed() || stop_pending_) {
      // The first thing a stop sends: zero torque (the disable follows in finish_safe_stop).
      if (!supervisor_.torque_allowed()) tau.setZero();
      actuators_->command_torque(std::span<const double>(tau.data(), static_cast<std::size_t>(N)));
      actuators_->write();
    }

    rec.tick = tick_;
    rec.t = t;
    rec.dt = dt;
    rec.state = supervisor_.state();
    rec.stepped = step;
    rec.approach = phase_ == Phase::approach || trajectory_->approaching();
    rec.stale_mask = in.stale_mask;
    for (int j = 0; j < N; ++j) {
      const auto u = static_cast<std::size_t>(j);
      rec.q[u] = in.q[u];
      rec.qd[u] = in.qd[u];
      rec.tau[u] = tau(j);
      rec.q_d[u] = d.q(j);
      rec.qd_d[u] = d.qd(j);
      rec.qdd_d[u] = d.qdd(j);
      rec.e[u] = in.q[u] - d.q(j);
    }
    if (step) {
      const typename Ctl::Diagnostics& D = controller_->diagnostics();
      for (int j = 0; j < N; ++j) rec.r[static_cast<std::size_t>(j)] = D.r(j);
      rec.etilde = D.etilde;
      rec.skew = D.skew_residual;
    }
    if (sink_ != nullptr) {
      sink_->record(rec);
    } else {
      ring_.push(rec);
    }

    ++tick_;
    stats_.ticks.store(static_cast<std::uint64_t>(tick_), std::memory_order_relaxed);
    stats_.compute.record_ns(clock_->now_ns() - wake_ns);
  }

  void finish_safe_stop() override {
    if (!stop_pending_) return;
    stop_pending_ = false;
    const std::int64_t deadline = clock_->now_ns() + std::llround(cfg_.safety.disable_timeout * 1e9);
    const hal::ActuatorStatus st = actuators_->disable(deadline);
    char detail[224];
    std::snprintf(detail, sizeof detail, "%.*s", static_cast<int>(st.what().size()), st.what().data());
    supervisor_.disable_result(st.ok(), tick_, detail);
    publish_transitions();
    const StopReason r = supervisor_.reason();
    if (r == StopReason::stale_feedback || r == StopReason::bus_off || r == StopReason::error_passive ||
        r == StopReason::actuator_fault || r == StopReason::stall || !st.ok())
      stop_log_ += actuators_->flush_tx_queue() + "\n";
  }

  void run(LoopRequests& rq) override {
    std::int64_t deadline = clock_->now_ns() + period_ns_;
    std::int64_t periods = 1;
    for (;;) {
      clock_->sleep_until(deadline);
      const std::int64_t wake = clock_->now_ns();
      const bool stop = rq.stop.load(std::memory_order_relaxed);
      tick(deadline, wake, periods, stop ? std::max(1, rq.signal.load(std::memory_order_relaxed)) : 0);
      const SupervisorState s = supervisor_.state();
      if (stop_pending_) finish_safe_stop();
      if (s == SupervisorState::running && rq.reenable.exchange(false)) {
        // Only a request made in safe-stop counts: one remembered from now would restart the arm
        // after whatever stops it next.
        supervisor_.notice(tick_ - 1, "re-enable request (SIGUSR1) while running: dropped");
        publish_transitions();
      }
      if (s == SupervisorState::safe_stop || s == SupervisorState::fault) {
        const StopReason r = supervisor_.reason();
        // Holding in safe-stop still ends with the run's duration.
        const bool over = cfg_.loop.duration > 0.0 &&
                          static_cast<double>(deadline + period_ns_ - start_ns_) * 1e-9 >= cfg_.loop.duration;
        if (s == SupervisorState::fault || cfg_.safety.on_safe_stop == OnSafeStop::exit || r == StopReason::signal ||
            r == StopReason::shutdown || rq.stop.load() || over)
          break;
        if (rq.reenable.exchange(false) && supervisor_.request_reenable(tick_)) {
          publish_transitions();
          enable();
          if (rq.reenable.exchange(false)) {
            supervisor_.notice(tick_, "re-enable request (SIGUSR1) during the enable sequence: dropped");
            publish_transitions();
          }
        }
      }
      const std::int64_t end = clock_->now_ns();
      periods = 1;
      late_ = false;
      if (end > deadline + period_ns_) {
        // Late: count it and resume at the next period boundary after now.
        const std::int64_t behind = (end - deadline) / period_ns_;
        periods = behind + 1;
        late_ = true;
        stats_.overruns.fetch_add(1, std::memory_order_relaxed);
        stats_.skipped_periods.fetch_add(static_cast<std::uint64_t>(behind), std::memory_order_relaxed);
      }
      deadline += periods * period_ns_;
    }
  }

  [[nodiscard]] const SupervisorStatus& supervisor() const noexcept override { return supervisor_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept override { return period_ns_; }
  [[nodiscard]] std::int64_t tick_count() const noexcept override { return tick_; }
  [[nodiscard]] bool stop_pending() const noexcept override { return stop_pending_; }

 private:
  template <typename Theta>
  static void copy_in(Theta& dst, const std::vector<double>& src) {
    for (Eigen::Index i = 0; i < dst.size(); ++i) dst(i) = src[static_cast<std::size_t>(i)];
  }
  template <typename Theta>
  static std::vector<double> copy_out(const Theta& src) {
    return std::vector<double>(src.data(), src.data() + src.size());
  }

  enum class Phase : std::uint8_t { start, approach, track };

  // The configuration's trajectory; limp, a hold (nothing is tracked, the set-point is only recorded).
  static std::unique_ptr<Trajectory> own_trajectory(const FwConfig& c, bool limp) {
    if (!limp) return make_trajectory(c.runtime.trajectory, joint_limits(c), "configuration");
    TrajectoryConfig hold;
    hold.source = TrajectorySource::hold;
    return make_trajectory(hold, joint_limits(c), "configuration");
  }

  // The first tick after an enable: the trajectory restarts from the measured pose and, with the
  // approach on, a quintic takes the set-point from there (at rest) to the trajectory's first
  // sample within the approach limits; the trajectory's clock starts when it ends.
  void begin_motion(const std::array<double, static_cast<std::size_t>(N)>& q, std::int64_t deadline_ns) noexcept {
    JointValues measured{};
    std::copy(q.begin(), q.end(), measured.begin());
    trajectory_->restart(measured);
    Setpoint first;
    trajectory_->sample(0.0, first);
    phase_ = Phase::track;
    track_start_ns_ = deadline_ns;
    if (!approach_on_) return;
    JointValues vmax{}, amax{};
    approach_limits(cfg_.runtime.trajectory, N, vmax, amax);
    Setpoint from;
    double distance = 0.0;
    int farthest = 0;
    for (int j = 0; j < N; ++j) {
      const auto u = static_cast<std::size_t>(j);
      from.q[u] = measured[u];
      if (std::abs(first.q[u] - measured[u]) > distance) {
        distance = std::abs(first.q[u] - measured[u]);
        farthest = j;
      }
    }
    const double T = quintic_duration(N, from, first, vmax, amax);
    const std::string_view kind = trajectory_->kind();
    if (T <= 0.0 && kind == "hold") return;  // a hold starts where the arm is, by its nature: nothing to say
    char text[160];
    if (T > 0.0) {
      std::snprintf(text, sizeof text, "approach: %.3f s to the start of the %.*s trajectory, %.4f rad at most (%s)",
                    T, static_cast<int>(kind.size()), kind.data(), distance,
                    cfg_.joints[static_cast<std::size_t>(farthest)].name.c_str());
    } else {
      std::snprintf(text, sizeof text, "no approach: the arm is at the start of the %.*s trajectory",
                    static_cast<int>(kind.size()), kind.data());
    }
    supervisor_.notice(tick_, text);
    publish_transitions();
    if (T <= 0.0) return;
    approach_ = QuinticSegment(N, from, first, T);
    approach_start_ns_ = deadline_ns;
    phase_ = Phase::approach;
  }

  // The set-point of the tick at deadline_ns: the approach's, then the trajectory's on its own clock
  // (whole periods since it started, so the simulation's paper set-up computes the same numbers
  // whether or not it ran an approach first).
  // Out of running (a safe-stop) the phase stands still: the next enable starts the motion anew.
  core::DesiredSample<N> desired(std::int64_t deadline_ns, bool running) noexcept {
    Setpoint p;
    if (phase_ == Phase::approach) {
      const double s = static_cast<double>((deadline_ns - approach_start_ns_) / period_ns_) * period_s_;
      if (s < approach_.duration() || !running) {
        approach_.sample(s, p);
        return to_desired(p);
      }
      phase_ = Phase::track;
      track_start_ns_ = deadline_ns;
      supervisor_.notice(tick_, "approach done: tracking starts");
      publish_transitions();
    }
    const double tt = phase_ == Phase::track
                          ? static_cast<double>((deadline_ns - track_start_ns_) / period_ns_) * period_s_
                          : 0.0;
    trajectory_->sample(tt, p);
    return to_desired(p);
  }
  static core::DesiredSample<N> to_desired(const Setpoint& p) noexcept {
    core::DesiredSample<N> d;
    for (int j = 0; j < N; ++j) {
      const auto u = static_cast<std::size_t>(j);
      d.q(j) = p.q[u];
      d.qd(j) = p.qd[u];
      d.qdd(j) = p.qdd[u];
    }
    return d;
  }

  static typename Supervisor::Limits limits(const FwConfig& c, bool limp) {
    typename Supervisor::Limits l;
    l.stale_ticks = c.safety.stale_ticks;
    l.overrun_budget = c.safety.overrun_budget;
    l.overrun_window_ticks = std::max<std::int64_t>(1, std::llround(c.safety.overrun_window * c.loop.rate));
    l.stall_periods = c.safety.stall_periods;
    l.frozen_ticks = c.safety.frozen_ticks;
    l.frozen_torque = c.safety.frozen_torque;
    l.jump_margin = c.safety.jump_margin;
    for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
      const JointConfig& jc = c.joints[j];
      l.tracking_error_max[j] = jc.tracking_error_max;
      l.torque_max[j] = jc.torque_max;
      l.velocity_max[j] = jc.velocity_max;
      l.position_min[j] = jc.position_min;
      l.position_max[j] = jc.position_max;
      std::snprintf(l.names[j].data(), l.names[j].size(), "%s", jc.name.c_str());
      if (limp) {
        constexpr double kInf = std::numeric_limits<double>::infinity();
        l.tracking_error_max[j] = 0.0;
        l.velocity_max[j] = l.position_max[j] = kInf;
        l.position_min[j] = -kInf;
      }
    }
    return l;
  }

  void publish_transitions() noexcept {
    if (supervisor_.transitions() != transitions_seen_) {
      transitions_seen_ = supervisor_.transitions();
      events_.push(supervisor_.last_transition());
    }
  }

  FwConfig cfg_;
  hal::JointActuators* actuators_;
  hal::Clock* clock_;
  TickSink* sink_;
  // About 20 KB of state, and the exact_solve scratch matrix (kappa_M^2 doubles) when that option
  // is chosen: on the heap, not in the loop object.
  std::unique_ptr<Ctl> controller_;
  std::unique_ptr<typename Ctl::LoopSolveWorkspace> loop_ws_;
  std::unique_ptr<Trajectory> owned_trajectory_;
  Trajectory* trajectory_;
  bool approach_on_;
  bool limp_;
  Phase phase_ = Phase::start;
  QuinticSegment approach_;
  std::int64_t approach_start_ns_ = 0;
  std::int64_t track_start_ns_ = 0;  // t = 0 of the trajectory
  Supervisor supervisor_;
  std::optional<TruthProbe<N, Ctl>> truth_;
  TickRecord record_{};
  std::int64_t period_ns_;
  double period_s_;
  std::int64_t read_timeout_ns_;
  std::int64_t max_age_ns_;       // older feedback is stale
  std::int64_t start_ns_ = 0;     // t = 0 of the run
  std::int64_t tick_ = 0;
  std::int64_t prev_wake_ns_ = -1;
  std::uint64_t transitions_seen_ = 0;
  bool late_ = false;             // the previous tick overran
  bool just_enabled_ = false;     // the next read returns what the enable's confirmation took in
  bool stop_pending_ = false;
};

template <int N, core::BiasNode Bias, int Width>
std::unique_ptr<ControlLoop> make_control_loop_n(const FwConfig& c, hal::JointActuators& a, hal::Clock& k,
                                                 const LoopOptions& o) {
  return std::make_unique<ControlLoopN<N, Bias, Width>>(c, a, k, o);
}

template <int N>
std::unique_ptr<hal::JointActuators> make_sim_actuators_n(const FwConfig& c, const hal::Clock& k,
                                                          std::uint64_t noise_seed_of) {
  typename sim::SimActuators<N>::Options o;
  o.model = c.runtime.plant;
  o.q0 = initial_q<N>(c.runtime.simulation);
  o.qd0 = initial_qd<N>(c.runtime.simulation);
  o.rate = c.loop.rate;
  o.substeps = c.runtime.simulation.plant_substeps;
  o.noise = c.runtime.simulation.noise;
  o.snr_db = c.runtime.simulation.snr_db;
  o.noise_seed = noise_seed(noise_seed_of);
  return std::make_unique<sim::SimActuators<N>>(o, k);
}

}  // namespace sslbpinn::firmware
