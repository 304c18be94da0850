// SPDX-License-Identifier: Apache-2.0
// The safety supervisor: every transition and reason, and no resume without an explicit re-enable.
#include "sslbpinn/firmware/safety_supervisor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <csignal>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>

namespace fw = sslbpinn::firmware;
using Sup = fw::SafetySupervisor<2>;
using fw::StopReason;
using fw::SupervisorState;

namespace {

Sup::Limits limits() {
  Sup::Limits l;
  l.stale_ticks = 3;
  l.overrun_budget = 2;
  l.overrun_window_ticks = 100;
  l.torque_max = {20.0, 10.0};
  l.velocity_max = {5.0, 6.0};
  l.position_min = {-1.0, -2.0};
  l.position_max = {1.0, 2.0};
  return l;
}

Sup running(const Sup::Limits& l = limits()) {
  Sup s(l);
  EXPECT_TRUE(s.begin_enable(0));
  EXPECT_EQ(s.state(), SupervisorState::enabling);
  EXPECT_TRUE(s.enable_result(true, 0, "ok"));
  EXPECT_EQ(s.state(), SupervisorState::running);
  return s;
}

// One violating input on a running supervisor: the state, reason and text afterwards.
void expect_stop(const Sup::Input& in, StopReason reason, const std::string& numbers) {
  Sup s = running();
  EXPECT_TRUE(s.check(in, 7));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_EQ(s.reason(), reason);
  EXPECT_EQ(s.last_transition().tick, 7);
  EXPECT_EQ(s.last_transition().from, SupervisorState::running);
  EXPECT_NE(std::string(s.last_transition().text()).find(numbers), std::string::npos) << s.last_transition().text();
  // Later inputs are fine, and still nothing moves.
  EXPECT_FALSE(s.check(Sup::Input{}, 8));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
}

}  // namespace

TEST(SafetySupervisor, StartsInInitAndEnables) {
  Sup s(limits());
  EXPECT_EQ(s.state(), SupervisorState::init);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_FALSE(s.enable_result(true, 0, "x"));  // not enabling yet
  Sup r = running();
  EXPECT_TRUE(r.torque_allowed());
  EXPECT_FALSE(r.check(Sup::Input{}, 1));
  EXPECT_EQ(r.transitions(), 2u);
}

TEST(SafetySupervisor, EnableFailureStops) {
  Sup s(limits());
  s.begin_enable(0);
  EXPECT_TRUE(s.enable_result(false, 3, "joint 1 did not confirm"));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), StopReason::enable_failed);
  EXPECT_EQ(s.last_transition().text(), "joint 1 did not confirm");
}

TEST(SafetySupervisor, StaleFeedbackAfterMoreThanNTicks) {
  Sup s = running();
  Sup::Input in;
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
  Sup s = running();
  Sup::Input stale, fresh;
  stale.stale_mask = 0b01;
  for (int round = 0; round < 5; ++round) {
    for (int t = 0; t < 3; ++t) EXPECT_FALSE(s.check(stale, round * 4 + t));
    EXPECT_FALSE(s.check(fresh, round * 4 + 3));
  }
  EXPECT_EQ(s.state(), SupervisorState::running);
}

TEST(SafetySupervisor, NotFiniteAnywhere) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Sup::Input a, b, c;
  a.q[0] = nan;
  b.qd[1] = inf;
  c.tau[1] = -inf;
  expect_stop(a, StopReason::not_finite, "joint 0: q = nan");
  expect_stop(b, StopReason::not_finite, "joint 1: qd = inf");
  expect_stop(c, StopReason::not_finite, "joint 1: tau = -inf");
}

TEST(SafetySupervisor, EachLimit) {
  Sup::Input tau, vel, pos_hi, pos_lo;
  tau.tau = {0.0, -10.5};
  vel.qd = {5.25, 0.0};
  pos_hi.q = {0.0, 2.5};
  pos_lo.q = {-1.5, 0.0};
  expect_stop(tau, StopReason::torque_limit, "joint 1: |tau| = 10.5 N m > torque_max 10 N m");
  expect_stop(vel, StopReason::velocity_limit, "joint 0: |qd| = 5.25 rad/s > velocity_max 5 rad/s");
  expect_stop(pos_hi, StopReason::position_limit, "joint 1: q = 2.5 rad outside [-2, 2] rad");
  expect_stop(pos_lo, StopReason::position_limit, "joint 0: q = -1.5 rad outside [-1, 1] rad");
  Sup s = running();
  Sup::Input at_limit;
  at_limit.tau = {20.0, -10.0};
  at_limit.qd = {5.0, -6.0};
  at_limit.q = {1.0, -2.0};
  EXPECT_FALSE(s.check(at_limit, 1));  // the limits themselves are allowed
}

TEST(SafetySupervisor, BusOffAndErrorPassive) {
  Sup::Input off, passive, warning;
  off.bus = sslbpinn::hal::BusState::bus_off;
  passive.bus = sslbpinn::hal::BusState::error_passive;
  warning.bus = sslbpinn::hal::BusState::error_warning;
  expect_stop(off, StopReason::bus_off, "bus-off");
  expect_stop(passive, StopReason::error_passive, "error-passive");
  Sup s = running();
  EXPECT_FALSE(s.check(warning, 1));  // a warning alone does not stop
}

TEST(SafetySupervisor, OverrunBudgetPerWindow) {
  Sup s = running();
  Sup::Input late;
  late.late = true;
  EXPECT_FALSE(s.check(late, 1));
  EXPECT_FALSE(s.check(late, 2));
  // A new window (100 ticks) resets the count.
  EXPECT_FALSE(s.check(late, 150));
  EXPECT_FALSE(s.check(late, 151));
  EXPECT_EQ(s.overruns_in_window(), 2);
  EXPECT_TRUE(s.check(late, 152));
  EXPECT_EQ(s.reason(), StopReason::overrun_budget);
  EXPECT_EQ(s.last_transition().text(), "3 late ticks within the last 100 ticks (budget 2)");
}

TEST(SafetySupervisor, OverrunWindowSlidesSoABurstAcrossABoundaryCounts) {
  Sup::Limits l = limits();
  l.overrun_budget = 3;
  Sup s = running(l);
  Sup::Input late, on_time;
  late.late = true;
  // Four late ticks in a row at 98..101: a window tumbling at tick 100 would count 2 + 2.
  for (std::int64_t t = 1; t < 98; ++t) ASSERT_FALSE(s.check(on_time, t));
  EXPECT_FALSE(s.check(late, 98));
  EXPECT_FALSE(s.check(late, 99));
  EXPECT_FALSE(s.check(late, 100));
  EXPECT_TRUE(s.check(late, 101));
  EXPECT_EQ(s.reason(), StopReason::overrun_budget);
  EXPECT_EQ(s.last_transition().text(), "4 late ticks within the last 100 ticks (budget 3)");
}

TEST(SafetySupervisor, OldLateTicksLeaveTheSlidingWindow) {
  Sup::Limits l = limits();
  l.overrun_budget = 3;
  Sup s = running(l);
  Sup::Input late;
  late.late = true;
  // One late tick every 34 ticks: at most 3 within any 100 ticks, for ever.
  for (std::int64_t t = 1; t < 5000; t += 34) ASSERT_FALSE(s.check(late, t)) << t;
  EXPECT_EQ(s.overruns_in_window(), 3);
  // One every 33: the fourth within 100 ticks stops.
  Sup r = running(l);
  EXPECT_FALSE(r.check(late, 1));
  EXPECT_FALSE(r.check(late, 34));
  EXPECT_FALSE(r.check(late, 67));
  EXPECT_TRUE(r.check(late, 100));
}

TEST(SafetySupervisor, SignalAndShutdown) {
  Sup::Input sig, end;
  sig.stop_signal = true;
  sig.signal_number = SIGHUP;
  end.shutdown = true;
  expect_stop(sig, StopReason::signal, "SIGHUP (1) received");
  expect_stop(end, StopReason::shutdown, "end of the run");
  Sup s(limits());
  s.begin_enable(0);
  EXPECT_TRUE(s.check(sig, 1));  // also while enabling
  EXPECT_EQ(s.reason(), StopReason::signal);
  EXPECT_FALSE(s.request_reenable(2));  // a signal ends the run
}

// A notice is logged as a transition to the same state and changes nothing else: in safe-stop the
// stop's reason stays (the re-enable and the exit code read it).
TEST(SafetySupervisor, ANoticeKeepsTheStateAndTheStopReason) {
  Sup s = running();
  Sup::Input end;
  end.shutdown = true;
  EXPECT_TRUE(s.check(end, 5));
  const std::uint64_t before = s.transitions();
  s.notice(6, "approach done: tracking starts");
  EXPECT_EQ(s.transitions(), before + 1);
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), StopReason::shutdown);
  EXPECT_EQ(s.last_transition().text(), "approach done: tracking starts");
  EXPECT_EQ(s.last_transition().from, SupervisorState::safe_stop);
  EXPECT_EQ(s.last_transition().to, SupervisorState::safe_stop);
}

TEST(SafetySupervisor, ActuatorFault) {
  Sup::Input in;
  in.fault = sslbpinn::hal::ActuatorStatus::failure(sslbpinn::hal::ActuatorError::tx_queue_stuck, -1,
                                                    "TX queue full on 3 writes in a row");
  expect_stop(in, StopReason::actuator_fault, "TX queue full on 3 writes in a row");
}

TEST(SafetySupervisor, DriveFaultNamesTheJointAndTheCode) {
  Sup::Input in;
  in.fault = sslbpinn::hal::ActuatorStatus::failure(sslbpinn::hal::ActuatorError::drive_fault, 1,
                                                    "joint 1 (motor id 2): drive error code 0x%02X", 0x05);
  expect_stop(in, StopReason::drive_fault, "joint 1 (motor id 2): drive error code 0x05");
  Sup s = running();
  s.check(in, 3);
  EXPECT_EQ(s.last_transition().joint, 1);
}

TEST(SafetySupervisor, SaturatedReading) {
  Sup::Input in;
  in.q = {0.2, 1.3889};
  in.saturated_mask = 0b10;
  expect_stop(in, StopReason::feedback_saturated, "joint 1: q = 1.389 rad");
}

TEST(SafetySupervisor, StallStopsBeforeAnythingElse) {
  Sup::Input in;
  in.missed_periods = 21;  // limit 20 by default
  in.elapsed = 0.022;
  in.tau = {1e9, 0.0};     // also over the torque limit: the stall is what is reported
  expect_stop(in, StopReason::stall, "missed 21 periods (0.022 s since the previous tick; limit 20 periods)");
  Sup s = running();
  Sup::Input at_limit;
  at_limit.missed_periods = 20;
  EXPECT_FALSE(s.check(at_limit, 1));
}

namespace {
// A running supervisor fed readings q(t) on time, one per tick at 1 kHz, with torque tau.
struct Feed {
  Sup s = running();
  std::int64_t tick = 1;
  bool step(double q0, double q1, double qd0 = 0.0, double tau0 = 5.0, std::uint32_t stale = 0) {
    Sup::Input in;
    in.q = {q0, q1};
    in.qd = {qd0, 0.0};
    in.q_d = {q0, q1};
    in.tau = {tau0, 0.0};
    in.elapsed = 1e-3;
    in.stale_mask = stale;
    return s.check(in, tick++);
  }
};
}  // namespace

TEST(SafetySupervisor, PositionJumpBeyondVelocityMaxOverTheTimeBetweenReadings) {
  // velocity_max 5 rad/s on joint 0: 5 mrad per ms, plus jump_margin 0.01 rad.
  Feed f;
  EXPECT_FALSE(f.step(0.0, 0.0));
  EXPECT_FALSE(f.step(0.0149, 0.0));  // 14.9 mrad < 15 mrad allowed
  EXPECT_TRUE(f.step(0.0149 + 0.0151, 0.0));
  EXPECT_EQ(f.s.reason(), StopReason::position_jump);
  EXPECT_EQ(f.s.last_transition().joint, 0);
  EXPECT_NE(std::string(f.s.last_transition().text()).find("joint 0: q moved 0.0151 rad in 0.001 s"), std::string::npos)
      << f.s.last_transition().text();
  // After two readings that did not come, the next is compared over 3 ms: 25 mrad allowed.
  Feed g;
  EXPECT_FALSE(g.step(0.0, 0.0));
  EXPECT_FALSE(g.step(0.0, 0.0, 0.0, 5.0, 0b01));
  EXPECT_FALSE(g.step(0.0, 0.0, 0.0, 5.0, 0b01));
  EXPECT_FALSE(g.step(0.0249, 0.0));
  EXPECT_TRUE(g.step(0.0249 + 0.0151, 0.0));
}

TEST(SafetySupervisor, FrozenFeedbackUnderTorque) {
  // frozen_ticks 100 by default, under |tau| >= 5 % of torque_max (20 N m on joint 0: 1 N m).
  Feed f;
  for (int i = 0; i <= 100; ++i) ASSERT_FALSE(f.step(0.3, 0.1, 0.2, 5.0)) << i;  // 100 repeats: at the limit
  EXPECT_TRUE(f.step(0.3, 0.1, 0.2, 5.0));
  EXPECT_EQ(f.s.reason(), StopReason::frozen_feedback);
  EXPECT_NE(std::string(f.s.last_transition().text()).find("unchanged for 101 readings"), std::string::npos)
      << f.s.last_transition().text();
  // Without torque a still arm is just still.
  Feed idle;
  for (int i = 0; i < 500; ++i) ASSERT_FALSE(idle.step(0.3, 0.1, 0.0, 0.5)) << i;
  // One changed value restarts the count.
  Feed g;
  for (int i = 0; i < 80; ++i) ASSERT_FALSE(g.step(0.3, 0.1, 0.2));
  ASSERT_FALSE(g.step(0.3, 0.1, 0.2001));
  for (int i = 0; i < 80; ++i) ASSERT_FALSE(g.step(0.3, 0.1, 0.2001)) << i;
}

TEST(SafetySupervisor, TrackingErrorMax) {
  Sup::Limits l = limits();
  l.tracking_error_max = {0.0, 0.2};  // joint 0 unchecked
  Sup s = running(l);
  Sup::Input in;
  in.q = {0.9, 0.5};
  in.q_d = {-0.9, 0.31};
  EXPECT_FALSE(s.check(in, 1));
  in.q_d = {-0.9, 0.29};
  EXPECT_TRUE(s.check(in, 2));
  EXPECT_EQ(s.reason(), StopReason::tracking_error);
  EXPECT_EQ(s.last_transition().joint, 1);
  EXPECT_NE(std::string(s.last_transition().text()).find("joint 1: |q - q_d| = 0.21 rad > tracking_error_max 0.2 rad"),
            std::string::npos)
      << s.last_transition().text();
}

namespace {
// Ticks 0..3 without fresh feedback on the joints in `mask`: the fourth is over stale_ticks = 3.
void stop_on_stale_feedback(Sup& s, std::uint32_t mask) {
  Sup::Input stale;
  stale.stale_mask = mask;
  for (int t = 0; t < 4; ++t) s.check(stale, t);
}
}  // namespace

TEST(SafetySupervisor, NoResumeWithoutReenable) {
  Sup s = running();
  stop_on_stale_feedback(s, 1);
  ASSERT_EQ(s.state(), SupervisorState::safe_stop);
  for (int t = 4; t < 100; ++t) s.check(Sup::Input{}, t);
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
  Sup s = running();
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
  Sup s = running();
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
  for (int t = 5; t < 50; ++t) s.check(Sup::Input{}, t);
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_TRUE(s.request_reenable(50));
  EXPECT_EQ(s.state(), SupervisorState::enabling);
  EXPECT_FALSE(s.torque_allowed());
  EXPECT_TRUE(s.enable_result(false, 51, "joint 0: no reply to enter motor mode"));
  EXPECT_EQ(s.state(), SupervisorState::safe_stop);
  EXPECT_EQ(s.reason(), StopReason::enable_failed);
}

// The supervisor for any number of joints: each per-joint check trips on the joint that broke it
// and names that joint, whatever the others do.
template <typename Size>
class SafetySupervisorForN : public ::testing::Test {};
using JointCounts = ::testing::Types<std::integral_constant<std::size_t, 1>, std::integral_constant<std::size_t, 3>,
                                     std::integral_constant<std::size_t, 7>>;
TYPED_TEST_SUITE(SafetySupervisorForN, JointCounts);

TYPED_TEST(SafetySupervisorForN, EachPerJointLimitTripsOnTheJointThatBrokeIt) {
  constexpr std::size_t N = TypeParam::value;
  using S = fw::SafetySupervisor<N>;
  typename S::Limits l;
  l.stale_ticks = 2;
  for (std::size_t j = 0; j < N; ++j) {  // different limits per joint, so a wrong index shows
    l.torque_max[j] = 10.0 + static_cast<double>(j);
    l.velocity_max[j] = 5.0 + static_cast<double>(j);
    l.position_min[j] = -1.0 - static_cast<double>(j);
    l.position_max[j] = 1.0 + static_cast<double>(j);
    l.tracking_error_max[j] = 0.5 + 0.1 * static_cast<double>(j);
  }
  const auto running_n = [&] {
    S s(l);
    EXPECT_TRUE(s.begin_enable(0));
    EXPECT_TRUE(s.enable_result(true, 0, "ok"));
    return s;
  };
  // Every joint just inside its limits: nothing trips.
  typename S::Input ok;
  for (std::size_t j = 0; j < N; ++j) {
    ok.tau[j] = 0.99 * l.torque_max[j];
    ok.qd[j] = -0.99 * l.velocity_max[j];
    ok.q[j] = ok.q_d[j] = 0.99 * l.position_max[j];
  }
  ok.elapsed = 1e-3;
  {
    S s = running_n();
    for (int t = 1; t < 5; ++t) EXPECT_FALSE(s.check(ok, t)) << s.last_transition().text();
  }
  for (std::size_t k = 0; k < N; ++k) {
    SCOPED_TRACE("joint " + std::to_string(k) + " of " + std::to_string(N));
    const std::string name = "joint " + std::to_string(k) + ":";
    struct Breach {
      StopReason reason;
      std::function<void(typename S::Input&)> apply;
    };
    const Breach breaches[] = {
        {StopReason::torque_limit, [&](auto& in) { in.tau[k] = -1.01 * l.torque_max[k]; }},
        {StopReason::velocity_limit, [&](auto& in) { in.qd[k] = 1.01 * l.velocity_max[k]; }},
        {StopReason::position_limit, [&](auto& in) { in.q[k] = in.q_d[k] = 1.01 * l.position_min[k]; }},
        {StopReason::not_finite, [&](auto& in) { in.qd[k] = std::numeric_limits<double>::quiet_NaN(); }},
        {StopReason::feedback_saturated, [&](auto& in) { in.saturated_mask = 1u << k; }},
        {StopReason::tracking_error, [&](auto& in) { in.q_d[k] = in.q[k] - 1.01 * l.tracking_error_max[k]; }},
    };
    for (const Breach& b : breaches) {
      S s = running_n();
      ASSERT_FALSE(s.check(ok, 1));
      typename S::Input in = ok;
      b.apply(in);
      EXPECT_TRUE(s.check(in, 2));
      EXPECT_EQ(s.reason(), b.reason) << s.last_transition().text();
      EXPECT_EQ(s.last_transition().joint, static_cast<int>(k)) << s.last_transition().text();
      EXPECT_EQ(std::string(s.last_transition().text()).rfind(name, 0), 0u) << s.last_transition().text();
    }
    // Stale feedback on joint k alone: a stop after stale_ticks + 1 ticks, on joint k.
    S s = running_n();
    typename S::Input stale = ok;
    stale.stale_mask = 1u << k;
    EXPECT_FALSE(s.check(stale, 1));
    EXPECT_FALSE(s.check(stale, 2));
    EXPECT_TRUE(s.check(stale, 3));
    EXPECT_EQ(s.reason(), StopReason::stale_feedback);
    EXPECT_EQ(s.last_transition().joint, static_cast<int>(k));
    for (std::size_t j = 0; j < N; ++j) EXPECT_EQ(s.stale_run(j), j == k ? 3 : 0);
  }
}

// A joint with a name is named by it; one without by its index.
TEST(SafetySupervisor, MessagesNameTheJointByItsConfiguredName) {
  Sup::Limits l = limits();
  std::snprintf(l.names[1].data(), l.names[1].size(), "%s", "elbow");
  Sup s(l);
  ASSERT_TRUE(s.begin_enable(0));
  ASSERT_TRUE(s.enable_result(true, 0, "ok"));
  Sup::Input in;
  in.tau = {0.0, 10.5};
  EXPECT_TRUE(s.check(in, 3));
  EXPECT_EQ(std::string(s.last_transition().text()), "elbow: |tau| = 10.5 N m > torque_max 10 N m");
  Sup unnamed = running();
  in.tau = {20.5, 0.0};
  EXPECT_TRUE(unnamed.check(in, 3));
  EXPECT_EQ(std::string(unnamed.last_transition().text()), "joint 0: |tau| = 20.5 N m > torque_max 20 N m");
}
