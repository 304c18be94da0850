// SPDX-License-Identifier: Apache-2.0
// The control loop's stop, hold and re-enable over a scripted backend on a virtual clock: which
// ticks command torque, when the drives are disabled and enabled again, and that a hold in
// safe-stop still ends with the run's duration. Deterministic: no real time involved.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"
#include "forwarding_actuators.hpp"

namespace fw = sslbpinn::firmware;
namespace hal = sslbpinn::hal;

namespace {

// Time passes only in sleep_until.
class VirtualClock final : public hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void sleep_until(std::int64_t deadline_ns) noexcept override { now_ = std::max(now_, deadline_ns); }

 private:
  std::int64_t now_ = 1'000'000'000;
};

// The in-process plant, with the drives going silent for the reads in [silent_from, silent_to):
// stale joints, and enable/disable unconfirmed. Every call is logged by read index.
class ScriptedBackend final : public sslbpinn::testing::ForwardingActuators {
 public:
  ScriptedBackend(const fw::FwConfig& cfg, const hal::Clock& clock, std::int64_t silent_from,
                  std::int64_t silent_to, std::int64_t reenable_at, fw::LoopRequests& rq)
      : ScriptedBackend(fw::make_sim_actuators(cfg, clock, cfg.weights.seed), silent_from, silent_to, reenable_at,
                        rq) {}
  ScriptedBackend(std::unique_ptr<hal::JointActuators> sim, std::int64_t silent_from, std::int64_t silent_to,
                  std::int64_t reenable_at, fw::LoopRequests& rq)
      : ForwardingActuators(*sim),
        sim_(std::move(sim)),
        silent_from_(silent_from),
        silent_to_(silent_to),
        reenable_at_(reenable_at),
        rq_(&rq) {}

  [[nodiscard]] std::string_view name() const noexcept override { return "scripted"; }
  hal::ActuatorStatus enable(std::int64_t d) noexcept override {
    enables.push_back(reads);
    return silent(reads) ? hal::ActuatorStatus::failure(hal::ActuatorError::no_reply, 0, "silent") : sim_->enable(d);
  }
  hal::ActuatorStatus disable(std::int64_t d) noexcept override {
    disables.push_back(reads);
    return silent(reads) ? hal::ActuatorStatus::failure(hal::ActuatorError::no_reply, 0, "silent") : sim_->disable(d);
  }
  hal::ActuatorStatus read_until(std::int64_t d) noexcept override {
    const std::int64_t tick = reads++;
    (void)sim_->read_until(d);
    for (std::size_t j = 0; j < joint_count(); ++j) {
      fb_[j] = sim_->feedback(j);
      fb_[j].fresh = !silent(tick);
    }
    if (tick == reenable_at_) rq_->reenable.store(true);  // what SIGUSR1 does
    if (tick == 3000) rq_->stop.store(true);  // a loop that ignores its duration fails, not hangs
    return silent(tick) ? hal::ActuatorStatus::failure(hal::ActuatorError::no_reply, 0, "silent")
                        : hal::ActuatorStatus::success();
  }
  hal::ActuatorStatus command_torque(std::span<const double> tau) noexcept override {
    tau0_ = tau[0];
    return sim_->command_torque(tau);
  }
  hal::ActuatorStatus write() noexcept override {
    writes.push_back({reads - 1, tau0_});
    return sim_->write();
  }
  [[nodiscard]] const hal::JointFeedback& feedback(std::size_t j) const noexcept override { return fb_[j]; }

  struct Write {
    std::int64_t tick;
    double tau0;
  };
  std::int64_t reads = 0;  // reads so far: the tick of the next read
  std::vector<Write> writes;
  std::vector<std::int64_t> enables, disables;  // reads done when called

 private:
  [[nodiscard]] bool silent(std::int64_t tick) const noexcept { return tick >= silent_from_ && tick < silent_to_; }
  std::unique_ptr<hal::JointActuators> sim_;
  std::array<hal::JointFeedback, hal::kMaxJoints> fb_{};
  double tau0_ = 0.0;
  std::int64_t silent_from_, silent_to_, reenable_at_;
  fw::LoopRequests* rq_;
};

fw::FwConfig hold_config() {
  fw::FwConfig c = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-sim.toml");
  c.loop.rate = 1000.0;
  c.loop.duration = 1.0;
  c.safety.stale_ticks = 3;
  c.safety.on_safe_stop = fw::OnSafeStop::hold;
  c.telemetry.status = false;
  for (fw::JointConfig& j : c.joints) j.torque_max = 1000.0;
  return c;
}

fw::WeightSet small_weights(const fw::WeightCounts& n) {
  fw::WeightSet w;
  w.M.assign(n.M, 0.1);
  w.C.assign(n.C, 0.1);
  w.F.assign(n.F, 0.1);
  return w;
}

}  // namespace

TEST(ControlLoopHold, StaleStopHoldsWithoutTorqueUntilTheReenableThenRunsToTheEnd) {
  const fw::FwConfig cfg = hold_config();
  fw::LoopRequests rq;
  // The drives are silent on ticks 300..339; SIGUSR1 arrives during tick 500.
  VirtualClock clock;
  ScriptedBackend b(cfg, clock, 300, 340, 500, rq);
  const std::unique_ptr<fw::ControlLoop> owned = fw::make_control_loop(cfg, b, clock);
  fw::ControlLoop& loop = *owned;
  loop.set_weights(small_weights(loop.weight_counts()));
  ASSERT_TRUE(loop.enable());
  loop.run(rq);

  // Stale on ticks 300, 301, 302, 303: the fourth is more than stale_ticks = 3 -> stop at 303,
  // which sends zero torque; the silent drives cannot confirm the disable.
  const fw::SupervisorStatus& s = loop.supervisor();
  EXPECT_EQ(loop.tick_count(), 1000);
  EXPECT_EQ(s.state(), fw::SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), fw::StopReason::shutdown);
  ASSERT_EQ(b.disables.size(), 2U);
  EXPECT_EQ(b.disables[0], 304);  // right after tick 303
  ASSERT_EQ(b.enables.size(), 2U);
  EXPECT_EQ(b.enables[1], 501);  // after tick 500, at the request, not when the drives came back (340)
  std::int64_t last_torque_before = -1, first_after = -1, zero_at = -1;
  std::size_t in_hold = 0;
  for (const auto& w : b.writes) {
    if (w.tick < 303) last_torque_before = w.tick;
    if (w.tick == 303) zero_at = w.tau0 == 0.0 ? 303 : -1;
    if (w.tick > 303 && w.tick <= 500) ++in_hold;
    if (w.tick > 500 && first_after < 0) first_after = w.tick;
  }
  EXPECT_EQ(last_torque_before, 302);
  EXPECT_EQ(zero_at, 303);
  EXPECT_EQ(in_hold, 0U) << "nothing is sent while holding in safe-stop";
  EXPECT_EQ(first_after, 501);
  EXPECT_EQ(b.writes.back().tick, 999);  // the shutdown tick's zero torque
  EXPECT_EQ(b.writes.back().tau0, 0.0);
  EXPECT_EQ(loop.stats().stale_ticks.load(), 4U);
}

// Every enable starts the motion again: after the re-enable the set-point starts at the pose the
// arm is at (not where the trajectory was when it stopped) and approaches the trajectory's start.
TEST(ControlLoopHold, AReenableStartsWithAnApproachFromTheMeasuredPose) {
  const fw::FwConfig cfg = hold_config();
  ASSERT_EQ(cfg.runtime.trajectory.source, fw::TrajectorySource::paper);
  fw::LoopRequests rq;
  VirtualClock clock;
  ScriptedBackend b(cfg, clock, 300, 340, 500, rq);
  struct Sink final : fw::TickSink {
    void record(const fw::TickRecord& r) noexcept override {
      if (n < all.size()) all[n++] = r;
    }
    std::vector<fw::TickRecord> all = std::vector<fw::TickRecord>(1000);
    std::size_t n = 0;
  } sink;
  const std::unique_ptr<fw::ControlLoop> loop = fw::make_control_loop(cfg, b, clock, fw::LoopOptions{.sink = &sink});
  loop->set_weights(small_weights(loop->weight_counts()));
  ASSERT_TRUE(loop->enable());
  loop->run(rq);
  ASSERT_EQ(sink.n, 1000u);
  const auto& v = sink.all;
  // The first approach (from q0 = (0.4, -0.3)) is still under way when the drives go silent.
  EXPECT_TRUE(v[0].approach);
  EXPECT_TRUE(v[299].approach);
  EXPECT_EQ(v[0].q_d[0], v[0].q[0]);
  // Re-enabled after tick 500: tick 501 starts a new approach at the measured pose, at rest.
  EXPECT_TRUE(v[501].approach);
  EXPECT_EQ(v[501].q_d[0], v[501].q[0]);
  EXPECT_EQ(v[501].q_d[1], v[501].q[1]);
  EXPECT_EQ(v[501].qd_d[0], 0.0);
  EXPECT_NE(v[501].q_d[0], v[299].q_d[0]);
  EXPECT_TRUE(v[999].approach);  // 0.5 s later it is still approaching (about 1.5 s for 0.4 rad)
  EXPECT_TRUE(v[999].stepped);
}

// Limp keeps the feedback checks: drives that go silent stop it as they stop a tracking run, and
// not a tick of it commands torque.
TEST(ControlLoopHold, LimpStopsOnStaleFeedbackAndNeverCommandsTorque) {
  fw::FwConfig cfg = hold_config();
  cfg.safety.on_safe_stop = fw::OnSafeStop::exit;
  fw::LoopRequests rq;
  VirtualClock clock;
  ScriptedBackend b(cfg, clock, 300, 340, -1, rq);
  const std::unique_ptr<fw::ControlLoop> loop = fw::make_control_loop(cfg, b, clock, fw::LoopOptions{.limp = true});
  loop->set_weights(small_weights(loop->weight_counts()));
  ASSERT_TRUE(loop->enable());
  loop->run(rq);
  EXPECT_EQ(loop->supervisor().reason(), fw::StopReason::stale_feedback);
  ASSERT_EQ(b.disables.size(), 1U);
  EXPECT_EQ(b.disables[0], 304);  // the fourth stale tick (303) stops, as without --limp
  ASSERT_FALSE(b.writes.empty());
  for (const auto& w : b.writes) EXPECT_EQ(w.tau0, 0.0) << "tick " << w.tick;
}

TEST(ControlLoopHold, AHoldWithoutReenableEndsWithTheDuration) {
  const fw::FwConfig cfg = hold_config();
  fw::LoopRequests rq;
  VirtualClock clock;
  ScriptedBackend b(cfg, clock, 300, 340, -1, rq);
  const std::unique_ptr<fw::ControlLoop> owned = fw::make_control_loop(cfg, b, clock);
  fw::ControlLoop& loop = *owned;
  loop.set_weights(small_weights(loop.weight_counts()));
  ASSERT_TRUE(loop.enable());
  loop.run(rq);
  EXPECT_EQ(loop.tick_count(), 1000);
  EXPECT_EQ(loop.supervisor().state(), fw::SupervisorState::safe_stop);
  EXPECT_EQ(loop.supervisor().reason(), fw::StopReason::stale_feedback);
  EXPECT_EQ(b.enables.size(), 1U);
  EXPECT_EQ(b.writes.back().tick, 303);
}

TEST(ControlLoopHold, AReenableRequestWhileRunningIsDroppedNotRemembered) {
  const fw::FwConfig cfg = hold_config();
  fw::LoopRequests rq;
  // SIGUSR1 during tick 100, while running; the drives go silent on ticks 300..339.
  VirtualClock clock;
  ScriptedBackend b(cfg, clock, 300, 340, 100, rq);
  const std::unique_ptr<fw::ControlLoop> owned = fw::make_control_loop(cfg, b, clock);
  fw::ControlLoop& loop = *owned;
  loop.set_weights(small_weights(loop.weight_counts()));
  ASSERT_TRUE(loop.enable());
  loop.run(rq);
  // The stale stop at 303 holds to the end: the request made while running did not re-enable.
  EXPECT_EQ(b.enables.size(), 1U);
  EXPECT_EQ(loop.supervisor().reason(), fw::StopReason::stale_feedback);
  EXPECT_EQ(b.writes.back().tick, 303);
  // ... and it was logged when it was dropped.
  fw::Transition t;
  bool logged = false;
  while (loop.events().pop(t))
    if (t.tick == 100 && t.from == fw::SupervisorState::running && t.to == fw::SupervisorState::running)
      logged = t.text() == "re-enable request (SIGUSR1) while running: dropped";
  EXPECT_TRUE(logged);
}

namespace {
// The in-process plant whose feedback is `old_ns` old on the reads listed.
class AgedBackend final : public sslbpinn::testing::ForwardingActuators {
 public:
  AgedBackend(const fw::FwConfig& cfg, const hal::Clock& clock, std::vector<std::int64_t> aged_reads)
      : AgedBackend(fw::make_sim_actuators(cfg, clock, cfg.weights.seed), clock, std::move(aged_reads)) {}
  AgedBackend(std::unique_ptr<hal::JointActuators> sim, const hal::Clock& clock, std::vector<std::int64_t> aged_reads)
      : ForwardingActuators(*sim), sim_(std::move(sim)), clock_(&clock), aged_(std::move(aged_reads)) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "aged"; }
  hal::ActuatorStatus read_until(std::int64_t d) noexcept override {
    const hal::ActuatorStatus st = sim_->read_until(d);
    fb_ = sim_->feedback(0);
    if (std::find(aged_.begin(), aged_.end(), reads++) != aged_.end()) fb_.rx_time_ns = clock_->now_ns() - 5'000'000;
    return st;
  }
  [[nodiscard]] const hal::JointFeedback& feedback(std::size_t j) const noexcept override {
    return j == 0 ? fb_ : sim_->feedback(j);
  }
  std::int64_t reads = 0;

 private:
  std::unique_ptr<hal::JointActuators> sim_;
  hal::JointFeedback fb_{};
  const hal::Clock* clock_;
  std::vector<std::int64_t> aged_;
};
}  // namespace

TEST(ControlLoopHold, FeedbackOlderThanTheMaxAgeIsStaleButNotTheEnablesConfirmation) {
  fw::FwConfig cfg = hold_config();
  cfg.loop.duration = 0.1;
  fw::LoopRequests rq;
  VirtualClock clock;
  // Joint 0's feedback is 5 ms old on the first read (what the enable confirmed) and on read 50.
  AgedBackend b(cfg, clock, {0, 50});
  const std::unique_ptr<fw::ControlLoop> owned = fw::make_control_loop(cfg, b, clock);
  fw::ControlLoop& loop = *owned;
  loop.set_weights(small_weights(loop.weight_counts()));
  ASSERT_TRUE(loop.enable());
  loop.run(rq);
  EXPECT_EQ(loop.supervisor().reason(), fw::StopReason::shutdown);
  EXPECT_EQ(loop.stats().stale_ticks.load(), 1U);
  fw::TickRecord r;
  std::vector<std::int64_t> stale;
  while (loop.ticks().pop(r))
    if (r.stale_mask != 0) stale.push_back(r.tick);
  EXPECT_EQ(stale, std::vector<std::int64_t>{50});
}
