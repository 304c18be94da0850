// The safety supervisor: every transition and reason, and no resume without an explicit re-enable.
#include "sslbpinn/firmware/safety_supervisor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace fw = sslbpinn::firmware;
using fw::StopReason;
using fw::SupervisorState;

namespace {

fw::SafetySupervisor::Limits limits() {
  fw::SafetySupervisor::Limits l;
  l.stale_ticks = 3;
  l.overrun_budget = 2;
  l.overrun_window_ticks = 100;
  l.torque_max = {20.0, 10.0};
  l.velocity_max = {5.0, 6.0};
  l.position_min = {-1.0, -2.0};
  l.position_max = {1.0, 2.0};
  return l;
}

fw::SafetySupervisor running() {
  fw::SafetySupervisor s(limits());
  EXPECT_TRUE(s.begin_enable(0));
  EXPECT_EQ(s.state(), SupervisorState::enabling);
  EXPECT_TRUE(s.enable_result(true, 0, "ok"));
  EXPECT_EQ(s.state(), SupervisorState::running);
  return s;
}

// One violating input on a running supervisor: the state, reason and text afterwards.
void expect_stop(const fw::SafetySupervisor::Input& in, StopReason reason, const std::string& numbers) {
  fw::SafetySupervisor s = running();
  EXPECT_TRUE(s.check(in, 7));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_EQ(s.reason(), reason);
  EXPECT_EQ(s.last_transition().tick, 7);
  EXPECT_EQ(s.last_transition().from, SupervisorState::running);
  EXPECT_NE(std::string(s.last_transition().text()).find(numbers), std::string::npos) << s.last_transition().text();
  // Later inputs are fine, and still nothing moves.
  EXPECT_FALSE(s.check(fw::SafetySupervisor::Input{}, 8));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
}

}  // namespace

TEST(SafetySupervisor, StartsInInitAndEnables) {
  fw::SafetySupervisor s(limits());
  EXPECT_EQ(s.state(), SupervisorState::init);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_FALSE(s.enable_result(true, 0, "x"));  // not enabling yet
  fw::SafetySupervisor r = running();
  EXPECT_TRUE(r.torque_allowed());
  EXPECT_FALSE(r.check(fw::SafetySupervisor::Input{}, 1));
  EXPECT_EQ(r.transitions(), 2u);
}

TEST(SafetySupervisor, EnableFailureStops) {
  fw::SafetySupervisor s(limits());
  s.begin_enable(0);
  EXPECT_TRUE(s.enable_result(false, 3, "joint 1 did not confirm"));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), StopReason::enable_failed);
  EXPECT_EQ(s.last_transition().text(), "joint 1 did not confirm");
}

TEST(SafetySupervisor, StaleFeedbackAfterMoreThanNTicks) {
  fw::SafetySupervisor s = running();
  fw::SafetySupervisor::Input in;
  in.stale_mask = 0b10;
  for (int t = 1; t <= 3; ++t) EXPECT_FALSE(s.check(in, t)) << t;
  EXPECT_EQ(s.stale_run(1), 3);
  EXPECT_TRUE(s.check(in, 4));
  EXPECT_EQ(s.reason(), StopReason::stale_feedback);
  EXPECT_EQ(s.last_transition().joint, 1);
  EXPECT_EQ(s.last_transition().text(), "joint 1: no fresh feedback for 4 ticks (limit 3)");
  EXPECT_EQ(fw::to_string(s.reason()), "stale feedback");
}

TEST(SafetySupervisor, FreshFeedbackResetsTheStaleCount) {
  fw::SafetySupervisor s = running();
  fw::SafetySupervisor::Input stale, fresh;
  stale.stale_mask = 0b01;
  for (int round = 0; round < 5; ++round) {
    for (int t = 0; t < 3; ++t) EXPECT_FALSE(s.check(stale, round * 4 + t));
    EXPECT_FALSE(s.check(fresh, round * 4 + 3));
  }
  EXPECT_EQ(s.state(), SupervisorState::running);
}

TEST(SafetySupervisor, NotFiniteAnywhere) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  fw::SafetySupervisor::Input a, b, c;
  a.q[0] = nan;
  b.qd[1] = inf;
  c.tau[1] = -inf;
  expect_stop(a, StopReason::not_finite, "joint 0: q = nan");
  expect_stop(b, StopReason::not_finite, "joint 1: qd = inf");
  expect_stop(c, StopReason::not_finite, "joint 1: tau = -inf");
}

TEST(SafetySupervisor, EachLimit) {
  fw::SafetySupervisor::Input tau, vel, pos_hi, pos_lo;
  tau.tau = {0.0, -10.5};
  vel.qd = {5.25, 0.0};
  pos_hi.q = {0.0, 2.5};
  pos_lo.q = {-1.5, 0.0};
  expect_stop(tau, StopReason::torque_limit, "joint 1: |tau| = 10.5 N m > torque_max 10 N m");
  expect_stop(vel, StopReason::velocity_limit, "joint 0: |qd| = 5.25 rad/s > velocity_max 5 rad/s");
  expect_stop(pos_hi, StopReason::position_limit, "joint 1: q = 2.5 rad outside [-2, 2] rad");
  expect_stop(pos_lo, StopReason::position_limit, "joint 0: q = -1.5 rad outside [-1, 1] rad");
  fw::SafetySupervisor s = running();
  fw::SafetySupervisor::Input at_limit;
  at_limit.tau = {20.0, -10.0};
  at_limit.qd = {5.0, -6.0};
  at_limit.q = {1.0, -2.0};
  EXPECT_FALSE(s.check(at_limit, 1));  // the limits themselves are allowed
}

TEST(SafetySupervisor, BusOffAndErrorPassive) {
  fw::SafetySupervisor::Input off, passive, warning;
  off.bus = sslbpinn::hal::BusState::bus_off;
  passive.bus = sslbpinn::hal::BusState::error_passive;
  warning.bus = sslbpinn::hal::BusState::error_warning;
  expect_stop(off, StopReason::bus_off, "bus-off");
  expect_stop(passive, StopReason::error_passive, "error-passive");
  fw::SafetySupervisor s = running();
  EXPECT_FALSE(s.check(warning, 1));  // a warning alone does not stop
}

TEST(SafetySupervisor, OverrunBudgetPerWindow) {
  fw::SafetySupervisor s = running();
  fw::SafetySupervisor::Input late;
  late.late = true;
  EXPECT_FALSE(s.check(late, 1));
  EXPECT_FALSE(s.check(late, 2));
  // A new window (100 ticks) resets the count.
  EXPECT_FALSE(s.check(late, 150));
  EXPECT_FALSE(s.check(late, 151));
  EXPECT_EQ(s.overruns_in_window(), 2);
  EXPECT_TRUE(s.check(late, 152));
  EXPECT_EQ(s.reason(), StopReason::overrun_budget);
  EXPECT_EQ(s.last_transition().text(), "3 late ticks within 100 ticks (budget 2)");
}

TEST(SafetySupervisor, SignalAndShutdown) {
  fw::SafetySupervisor::Input sig, end;
  sig.stop_signal = true;
  end.shutdown = true;
  expect_stop(sig, StopReason::signal, "SIGINT/SIGTERM");
  expect_stop(end, StopReason::shutdown, "end of the run");
  fw::SafetySupervisor s(limits());
  s.begin_enable(0);
  EXPECT_TRUE(s.check(sig, 1));  // also while enabling
  EXPECT_EQ(s.reason(), StopReason::signal);
  EXPECT_FALSE(s.request_reenable(2));  // a signal ends the run
}

TEST(SafetySupervisor, ActuatorFault) {
  fw::SafetySupervisor::Input in;
  in.actuator_fault = true;
  expect_stop(in, StopReason::actuator_fault, "fault");
}

namespace {
// Ticks 0..3 without fresh feedback on the joints in `mask`: the fourth is over stale_ticks = 3.
void stop_on_stale_feedback(fw::SafetySupervisor& s, std::uint32_t mask) {
  fw::SafetySupervisor::Input stale;
  stale.stale_mask = mask;
  for (int t = 0; t < 4; ++t) s.check(stale, t);
}
}  // namespace

TEST(SafetySupervisor, NoResumeWithoutReenable) {
  fw::SafetySupervisor s = running();
  stop_on_stale_feedback(s, 1);
  ASSERT_EQ(s.state(), SupervisorState::safe_stop);
  for (int t = 4; t < 100; ++t) s.check(fw::SafetySupervisor::Input{}, t);
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_FALSE(s.begin_enable(100));
  EXPECT_FALSE(s.enable_result(true, 100, "x"));
  EXPECT_FALSE(s.torque_allowed());
  s.disable_result(true, 100, "disabled");
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_TRUE(s.request_reenable(101));
  EXPECT_EQ(s.state(), SupervisorState::enabling);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_TRUE(s.enable_result(true, 102, "ok"));
  EXPECT_TRUE(s.torque_allowed());
  EXPECT_EQ(s.stale_run(0), 0);  // counts start over
}

TEST(SafetySupervisor, DisableFailureIsAFault) {
  fw::SafetySupervisor s = running();
  s.stop(StopReason::torque_limit, 5, "test");
  s.disable_result(false, 6, "joint 0 did not confirm idle");
  EXPECT_EQ(s.state(), SupervisorState::fault);
  EXPECT_EQ(s.reason(), StopReason::torque_limit);  // the first cause is kept
  EXPECT_EQ(s.last_transition().reason, StopReason::disable_failed);
  EXPECT_EQ(s.last_transition().text(), "after torque limit: joint 0 did not confirm idle");
  EXPECT_FALSE(s.request_reenable(7));
  EXPECT_FALSE(s.stop(StopReason::signal, 8, "x"));
  EXPECT_EQ(s.state(), SupervisorState::fault);
}

TEST(SafetySupervisor, UnreachableDrivesAfterStaleFeedbackStayInSafeStop) {
  fw::SafetySupervisor s = running();
  stop_on_stale_feedback(s, 2);
  ASSERT_EQ(s.state(), SupervisorState::safe_stop);
  const std::uint64_t n = s.transitions();
  s.disable_result(false, 4, "joint 1 (id 2): no reply");
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), StopReason::stale_feedback);
  EXPECT_EQ(s.transitions(), n + 1);  // logged
  EXPECT_EQ(s.last_transition().from, SupervisorState::safe_stop);
  EXPECT_EQ(s.last_transition().text(), "disable not confirmed (joint 1 (id 2): no reply): the drives are unreachable");
  EXPECT_FALSE(s.torque_allowed());
  // Nothing but an explicit re-enable leaves it, and that goes through enabling again.
  for (int t = 5; t < 50; ++t) s.check(fw::SafetySupervisor::Input{}, t);
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_TRUE(s.request_reenable(50));
  EXPECT_EQ(s.state(), SupervisorState::enabling);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_TRUE(s.enable_result(false, 51, "joint 0: no reply to enter motor mode"));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), StopReason::enable_failed);
}
