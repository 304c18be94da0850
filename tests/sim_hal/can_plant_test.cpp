// SPDX-License-Identifier: Apache-2.0
// CanPlant over in-process virtual CAN links: lock-step rounds, determinism of the closed loop
// through hal::CanArm, the drive watchdog, ODrive idle feedback, every fault option, and plants of
// N joints with mixed protocols on several buses.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/sim_hal/arm_simulation.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace {

using namespace sslbpinn;
using hal::MotorProtocol;

constexpr double kTMax = 80.0;

hal::MitLimits wide_limits() {
  hal::MitLimits l = hal::kAk80_9Limits;
  l.t_min = -kTMax;
  l.t_max = kTMax;
  return l;
}

sim::CanPlantConfig plant_config(MotorProtocol p, bool lockstep) {
  sim::CanPlantConfig c;
  c.protocol = p;
  c.lockstep = lockstep;
  c.limits = wide_limits();
  return c;
}

core::Vec<2> vec2(std::span<const double> v) { return {v[0], v[1]}; }

hal::CanArmConfig driver_config(MotorProtocol p) {
  hal::CanArmConfig c;
  c.joint_count = 2;
  for (std::size_t j = 0; j < 2; ++j) {
    c.joints[j].name = hal::joint_name(j == 0 ? "shoulder" : "elbow");
    c.joints[j].protocol = p;
    c.joints[j].mapping.motor_id = static_cast<std::uint32_t>(j + 1);
    c.joints[j].mapping.mit_limits = wide_limits();
  }
  return c;
}

hal::CanArm make_arm(hal::CanBus& bus, MotorProtocol p) {
  hal::CanBus* const buses[] = {&bus};
  return hal::CanArm::create(buses, driver_config(p)).value();
}

// Host and plant on one thread: the plant is serviced whenever the host waits.
struct Rig {
  sim::VirtualCanLink link;
  sim::CanPlant plant;
  hal::CanArm driver;
  std::int64_t now;

  Rig(MotorProtocol p, const sim::CanPlantConfig& pc)
      : plant(link.device(), pc),
        driver(make_arm(link.host(), p)),
        now(hal::monotonic_now_ns()) {}

  void serve(int rounds = 1) {
    for (int i = 0; i < rounds; ++i) plant.service(now);
  }
  // enable() blocks on the bus: the plant is served from a thread on real time meanwhile, and the
  // test's clock continues from where that left off.
  void enable() {
    std::atomic<bool> done{false};
    std::thread t([&] {
      while (!done.load()) {
        const std::int64_t n = hal::monotonic_now_ns();
        plant.service(n);
        (void)link.device().wait_readable_until(std::min(plant.next_deadline_ns(n), n + 1'000'000));
      }
    });
    (void)driver.enable(hal::monotonic_now_ns() + 2'000'000'000);
    done.store(true);
    t.join();
    now = hal::monotonic_now_ns();
    plant.service(now);
    (void)driver.read_until(0);  // drain what came in after the confirmation
  }
};

TEST(CanPlant, ValidateNamesTheBadField) {
  sim::CanPlantConfig c;
  EXPECT_TRUE(sim::validate(c).empty());
  c.joints[1].motor_id = 1;
  EXPECT_EQ(sim::validate(c), "motor id 1 of joints 0 and 1 on bus 0: allowed once per bus");
  c = {};
  c.rate_hz = 0.0;
  EXPECT_NE(sim::validate(c).find("rate"), std::string::npos);
  c = {};
  c.joints[0].motor_id = 0;
  EXPECT_EQ(sim::validate(c), "motor id 0 of joint 0: allowed 1..255 and != host id 0");
  c = {};
  c.drive_fault_at_s = 0.5;
  c.drive_fault_code = 5;
  EXPECT_EQ(sim::validate(c), "drive fault: MIT drives report error codes only in DLC-8 replies (reply dlc8)");
  c.mit_reply_dlc8 = true;
  EXPECT_EQ(sim::validate(c), "");
  c.drive_fault_code = 0x100;
  EXPECT_EQ(sim::validate(c), "drive fault code 256: allowed 1..255 (the MIT error byte)");
  c.drive_fault_code = 5;
  c.drive_fault_joint = 2;
  EXPECT_EQ(sim::validate(c), "drive fault joint 2: allowed 0..1");
  c = {};
  c.protocol = MotorProtocol::odrive;
  c.drive_fault_at_s = 0.5;
  EXPECT_EQ(sim::validate(c), "drive fault code 0: allowed non-zero ODrive axis_error bits");
}

TEST(CanPlant, ValidateRefusesValuesOutsideTheirRange) {
  sim::CanPlantConfig c;
  c.snr_db = -1000.0;
  EXPECT_EQ(sim::validate(c), "snr-db -1000: allowed [0, 200] dB");
  c = {};
  c.stop_after_s = std::nan("");
  EXPECT_EQ(sim::validate(c), "stop-after nan s: allowed [-1e7, 1e7] s (negative = never)");
  c = {};
  c.error_frame_at_s = 1e308;
  EXPECT_EQ(sim::validate(c), "error-frame-at 1e+308 s: allowed [-1e7, 1e7] s (negative = never)");
  c = {};
  c.joints[1].q0 = 1e308;
  EXPECT_EQ(sim::validate(c), "q0 1e+308 rad of joint 1: allowed [-1e4, 1e4] rad");
  c = {};
  c.joints[0].motor_id = 3;
  c.joints[1].motor_id = 3;
  EXPECT_EQ(sim::validate(c), "motor id 3 of joints 0 and 1 on bus 0: allowed once per bus");
  c = {};
  c.limits.t_min = -1e308;
  EXPECT_EQ(sim::validate(c), "limits: t_min = -1e+308, t_max = 18: allowed -10000 <= t_min < t_max <= 10000 [N m]");
}

TEST(CanPlant, LockstepMitRepliesOnceAfterIntegratingTheRound) {
  sim::VirtualCanLink link;
  sim::CanPlant plant(link.device(), plant_config(MotorProtocol::mit, true));
  const hal::MitLimits lim = wide_limits();
  std::array<hal::ReceivedFrame, 8> rx{};
  // Enter motor mode: answered at once with the initial state, no integration.
  for (canid_t id : {1U, 2U}) (void)link.host().send(hal::mit::make_special(id, hal::mit::Special::enter_motor_mode));
  plant.service(0);
  ASSERT_EQ(link.host().receive(rx), 2U);
  EXPECT_EQ(plant.stats().rounds, 0U);
  auto r0 = hal::mit::decode_reply(rx[0].frame, 0, 1, lim);
  ASSERT_TRUE(r0.ok());
  EXPECT_NEAR(r0.value.p, 0.4, hal::mit::quantum(lim.p_min, lim.p_max, 16));

  // Only joint 1's command: nothing happens until joint 2's arrives.
  hal::CanFrame cmd;
  ASSERT_TRUE(hal::mit::encode_command(1, {0, 0, 0, 0, 10.0}, lim, cmd).ok());
  (void)link.host().send(cmd);
  plant.service(0);
  EXPECT_EQ(link.host().receive(rx), 0U);
  ASSERT_TRUE(hal::mit::encode_command(2, {0, 0, 0, 0, -5.0}, lim, cmd).ok());
  (void)link.host().send(cmd);
  plant.service(0);
  ASSERT_EQ(link.host().receive(rx), 2U);
  EXPECT_EQ(plant.stats().rounds, 1U);
  EXPECT_EQ(plant.stats().commands, 2U);

  // The replies carry the state after one period with the decoded torques.
  sim::RigidBodySim<sim::TwoLinkArm> ref(sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3));
  ref.step(vec2(plant.last_torque()), 1e-3, 1);
  EXPECT_NEAR(plant.last_torque()[0], 10.0, hal::mit::quantum(lim.t_min, lim.t_max, 12));
  EXPECT_EQ(vec2(plant.q()), ref.q());
  for (std::size_t j = 0; j < 2; ++j) {
    auto r = hal::mit::decode_reply(rx[j].frame, 0, static_cast<std::uint8_t>(j + 1), lim);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r.value.v, ref.qd()(static_cast<Eigen::Index>(j)), hal::mit::quantum(lim.v_min, lim.v_max, 12));
    EXPECT_NEAR(r.value.t, plant.last_torque()[j], hal::mit::quantum(lim.t_min, lim.t_max, 12));
  }
}

// Tick k: read the feedback (the state after k rounds), write torques scripted from k, the plant
// integrates the round. (The closed loop over CanPlant is the firmware's: tests/firmware.)
core::Vec<2> scripted_torque(std::size_t k) {
  const double t = static_cast<double>(k) * 1e-3;
  return {12.0 * std::sin(2.0 * t) + 4.0, 3.0 * std::cos(3.0 * t)};
}

struct LoopResult {
  std::vector<core::Vec<2>> q, qd;
  std::vector<core::Vec<2>> decoded;  // the torques the drives applied in each round
  std::uint64_t missing{0};
  hal::ActuatorCounters counters;  // since the driver was created
  // The lock-step ticks' share: enable() runs on real time, and how many idle-feedback periods
  // its confirmation spans depends on the machine's speed, not on the plant's lock step.
  std::uint64_t loop_replies{0}, loop_duplicates{0};
};

LoopResult run_loop(MotorProtocol p, const sim::CanPlantConfig& pc, std::size_t ticks) {
  Rig rig(p, pc);
  rig.enable();
  EXPECT_TRUE(rig.driver.enabled());
  const hal::ActuatorCounters at_enable = rig.driver.counters();
  LoopResult out;
  for (std::size_t k = 0; k < ticks; ++k) {
    const core::Vec<2> q(rig.driver.feedback(0).position, rig.driver.feedback(1).position);
    const core::Vec<2> qd(rig.driver.feedback(0).velocity, rig.driver.feedback(1).velocity);
    out.q.push_back(q);
    out.qd.push_back(qd);
    const core::Vec<2> tau = scripted_torque(k);
    (void)rig.driver.command_torque(std::span<const double>(tau.data(), 2));
    (void)rig.driver.write();
    rig.now += 1'000'000;
    rig.serve();
    out.decoded.push_back(vec2(rig.plant.last_torque()));
    if (!rig.driver.read_until(0).ok()) ++out.missing;
  }
  out.counters = rig.driver.counters();
  out.loop_replies = out.counters.replies - at_enable.replies;
  out.loop_duplicates = out.counters.duplicate_replies - at_enable.duplicate_replies;
  return out;
}

class LockstepLoop : public ::testing::TestWithParam<MotorProtocol> {};

TEST_P(LockstepLoop, IsDeterministicAndIsTheArmIntegratedRoundByRound) {
  constexpr std::size_t kTicks = 3000;
  const sim::CanPlantConfig pc = plant_config(GetParam(), true);
  const LoopResult a = run_loop(GetParam(), pc, kTicks);
  const LoopResult b = run_loop(GetParam(), pc, kTicks);
  EXPECT_EQ(a.missing, 0U);
  // Every round answers each joint exactly once: one MIT reply per command, one ODrive estimate.
  EXPECT_EQ(a.loop_replies, 2 * kTicks);
  EXPECT_EQ(a.loop_duplicates, 0U);
  EXPECT_EQ(a.counters.missing_replies, 0U);
  EXPECT_EQ(a.counters.wrong_id + a.counters.malformed + a.counters.unknown_motor, 0U);
  ASSERT_EQ(a.q.size(), b.q.size());
  for (std::size_t k = 0; k < a.q.size(); ++k) ASSERT_EQ(a.q[k], b.q[k]) << "tick " << k;
  // The feedback is the two-link arm integrated round by round under the torques the drives
  // decoded (the scripted ones to the protocol's resolution), read to the feedback's resolution.
  sim::RigidBodySim<sim::TwoLinkArm> ref(sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3));
  const hal::MitLimits lim = wide_limits();
  const bool mit = GetParam() == MotorProtocol::mit;
  const double pq = mit ? hal::mit::quantum(lim.p_min, lim.p_max, 16) : 1e-6;
  const double tq = mit ? hal::mit::quantum(lim.t_min, lim.t_max, 12) : 1e-5;
  double max_dq = 0.0, max_dtau = 0.0;
  for (std::size_t k = 0; k < a.q.size(); ++k) {
    max_dq = std::max(max_dq, (a.q[k] - ref.q()).cwiseAbs().maxCoeff());
    max_dtau = std::max(max_dtau, (a.decoded[k] - scripted_torque(k)).cwiseAbs().maxCoeff());
    ref.step(a.decoded[k], 1e-3, 1);
  }
  EXPECT_LE(max_dq, pq) << "position quantum " << pq;
  EXPECT_LE(max_dtau, tq) << "torque quantum " << tq;
  EXPECT_GT(ref.q().cwiseAbs().maxCoeff(), 0.5);  // the script moves the arm well away from q0
}

INSTANTIATE_TEST_SUITE_P(Protocols, LockstepLoop, ::testing::Values(MotorProtocol::mit, MotorProtocol::odrive));

TEST(CanPlant, NoiseIsSeededAndChangesTheFeedback) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::odrive, true);
  pc.snr_db = 30.0;
  pc.seed = 7;
  const LoopResult a = run_loop(MotorProtocol::odrive, pc, 200);
  const LoopResult b = run_loop(MotorProtocol::odrive, pc, 200);
  const LoopResult clean = run_loop(MotorProtocol::odrive, plant_config(MotorProtocol::odrive, true), 200);
  EXPECT_EQ(a.q.back(), b.q.back());
  EXPECT_NE(a.q[5], clean.q[5]);
}

TEST(CanPlant, RealtimeMitWatchdogZeroesTheTorqueWhenCommandsStop) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, false);
  pc.watchdog_ms = 25;
  Rig rig(MotorProtocol::mit, pc);
  rig.enable();
  ASSERT_TRUE(rig.driver.enabled());
  const std::array<double, 2> tau{20.0, 5.0};
  for (int k = 0; k < 5; ++k) {
    (void)rig.driver.command_torque(tau);
    (void)rig.driver.write();
    rig.now += 1'000'000;
    rig.serve();
    EXPECT_TRUE(rig.driver.read_until(0).ok());
  }
  EXPECT_NEAR(rig.plant.last_torque()[0], 20.0, 0.05);
  // 20 ms of silence: still commanded. Past 25 ms: zeroed, counted once per drive.
  rig.now += 20'000'000;
  rig.serve();
  EXPECT_FALSE(rig.plant.mit(0).watchdog_expired());
  EXPECT_NEAR(rig.plant.last_torque()[0], 20.0, 0.05);
  rig.now += 10'000'000;
  rig.serve();
  EXPECT_TRUE(rig.plant.mit(0).watchdog_expired());
  EXPECT_TRUE(rig.plant.mit(1).watchdog_expired());
  EXPECT_EQ(rig.plant.stats().watchdog_expiries, 2U);
  rig.now += 1'000'000;
  rig.serve();
  EXPECT_EQ(rig.plant.last_torque()[0], 0.0);
  // One reply per frame, even in real time: 2 enter + 10 commands.
  EXPECT_EQ(rig.plant.stats().replies, 12U);
}

TEST(CanPlant, RealtimeOdriveWatchdogRaisesTheAxisError) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::odrive, false);
  // enable() runs on real time: a watchdog far above a loaded machine's scheduling stalls keeps
  // it from tripping there; the expiry itself is then provoked in the test's own time.
  pc.watchdog_ms = 500;
  Rig rig(MotorProtocol::odrive, pc);
  rig.enable();
  ASSERT_TRUE(rig.driver.enabled());
  const std::array<double, 2> tau{3.0, 1.0};
  (void)rig.driver.command_torque(tau);
  (void)rig.driver.write();
  rig.now += 1'000'000;
  rig.serve();
  EXPECT_EQ(rig.plant.odrive(0).axis_state(), hal::odrive::kAxisStateClosedLoop);
  rig.now += 400'000'000;
  rig.serve();
  EXPECT_EQ(rig.plant.odrive(0).axis_error() & hal::odrive::kErrorWatchdogTimerExpired, 0U);
  rig.now += 200'000'000;
  rig.serve();
  EXPECT_NE(rig.plant.odrive(0).axis_error() & hal::odrive::kErrorWatchdogTimerExpired, 0U);
  EXPECT_EQ(rig.plant.stats().watchdog_expiries, 2U);
  EXPECT_EQ(rig.plant.odrive(0).torque(), 0.0);
}

TEST(CanPlant, LockstepOdriveIdleFeedbackLetsTheHostEnableThenStops) {
  Rig rig(MotorProtocol::odrive, plant_config(MotorProtocol::odrive, true));
  rig.enable();
  ASSERT_TRUE(rig.driver.enabled());
  EXPECT_EQ(rig.plant.stats().rounds, 0U);
  EXPECT_NEAR(rig.driver.feedback(0).position, 0.4, 1e-6);
  const std::uint64_t hb = rig.plant.stats().heartbeats;
  const std::array<double, 2> tau{0.0, 0.0};
  for (int k = 0; k < 20; ++k) {
    (void)rig.driver.command_torque(tau);
    (void)rig.driver.write();
    rig.now += 1'000'000;
    rig.serve();
    ASSERT_TRUE(rig.driver.read_until(0).ok()) << k;
  }
  // While commanded, only the round's estimates go out (the first round's poll adds a heartbeat each).
  EXPECT_EQ(rig.plant.stats().heartbeats, hb + 2);
  EXPECT_EQ(rig.plant.stats().rounds, 20U);
}

TEST(CanPlant, LockstepOdriveAnswersAStateChangeAtOnce) {
  // The host's enable frames arrive just after an idle tick (the race a slow machine loses): the
  // axes' new state goes out with the next service, not one idle period later.
  sim::VirtualCanLink link;
  sim::CanPlant plant(link.device(), plant_config(MotorProtocol::odrive, true));
  namespace od = hal::odrive;
  std::array<hal::ReceivedFrame, 16> rx{};
  plant.service(0);
  ASSERT_EQ(link.host().receive(rx), 4U);  // idle feedback: heartbeat and estimate per axis
  for (std::uint32_t id : {1U, 2U}) {
    (void)link.host().send(od::encode_clear_errors(id));
    (void)link.host().send(od::encode_set_axis_state(id, od::kAxisStateClosedLoop));
    (void)link.host().send(od::encode_set_controller_mode(id, od::kControlModeTorque, od::kInputModePassthrough));
  }
  const std::uint64_t hb = plant.stats().heartbeats;
  plant.service(1'000'000);  // before the next idle tick at 10 ms
  ASSERT_EQ(link.host().receive(rx), 2U);  // no estimate: only the state changed
  for (std::uint32_t j = 0; j < 2; ++j) {
    ASSERT_EQ(od::cmd_of(rx[j].frame.id()), od::kHeartbeat);
    const auto d = od::decode_heartbeat(rx[j].frame, j + 1);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.axis_state, od::kAxisStateClosedLoop);
    EXPECT_EQ(d.value.axis_error, 0U);
  }
  EXPECT_EQ(plant.stats().heartbeats, hb + 2);
  // Clear_Errors and Set_Controller_Mode changed nothing: no heartbeat for them.
  (void)link.host().send(od::encode_clear_errors(1));
  plant.service(2'000'000);
  EXPECT_EQ(link.host().receive(rx), 0U);
  EXPECT_EQ(plant.stats().rounds, 0U);
}

LoopResult run_with(sim::CanPlantConfig pc, std::size_t ticks) { return run_loop(MotorProtocol::mit, pc, ticks); }

TEST(CanPlantFaults, DropEveryNthReply) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, true);
  pc.drop_every = 10;
  const LoopResult r = run_with(pc, 100);
  // 202 replies in all (2 enter + 200 commands), every 10th dropped; the driver misses the same.
  EXPECT_EQ(r.counters.missing_replies, 20U);
  EXPECT_EQ(r.counters.replies, 182U);
}

TEST(CanPlantFaults, DelayHoldsEveryFrame) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, true);
  pc.delay_ns = 300'000;
  sim::VirtualCanLink link;
  sim::CanPlant plant(link.device(), pc);
  std::array<hal::ReceivedFrame, 8> rx{};
  (void)link.host().send(hal::mit::make_special(1, hal::mit::Special::enter_motor_mode));
  plant.service(1'000'000);
  EXPECT_EQ(link.host().receive(rx), 0U);
  EXPECT_EQ(plant.next_deadline_ns(1'000'000), 1'300'000);
  plant.service(1'299'999);
  EXPECT_EQ(link.host().receive(rx), 0U);
  plant.service(1'300'000);
  EXPECT_EQ(link.host().receive(rx), 1U);
  EXPECT_EQ(plant.stats().delayed, 1U);
}

TEST(CanPlantFaults, DelayFromStartsHoldingMidRun) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, true);
  pc.delay_ns = 2'500'000;
  pc.delay_from_s = 0.05;
  const LoopResult r = run_with(pc, 100);
  // Until plant time 50 ms every reply is on time. From then on each is held 2.5 ms; this rig
  // reads right after serving, so the three reads after the first held round find nothing and
  // after that each read gets the reply of the round three periods back.
  EXPECT_EQ(r.missing, 3U);
  EXPECT_EQ(r.counters.missing_replies, 6U);
  // 2 enter replies + 2 per round, less the last three rounds' replies still held at the end.
  EXPECT_EQ(r.counters.replies, 2U + 2U * 100U - 2U * 3U);
}

TEST(CanPlantFaults, StopAfterSilencesThePlantButKeepsIntegrating) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, true);
  pc.stop_after_s = 0.05;
  const LoopResult r = run_with(pc, 100);
  // Rounds 1..49 are answered (plant time < 50 ms), rounds 50..100 are not.
  EXPECT_EQ(r.counters.missing_replies, 2U * 51U);
  EXPECT_EQ(r.missing, 51U);
  // Stale joints keep the last value.
  EXPECT_EQ(r.q[99], r.q[50]);
}

// Ticks until the driver first reports a drive fault (-1: none in `ticks`), and that fault.
struct FirstFault {
  int tick{-1};
  hal::ActuatorStatus status{};
};
FirstFault run_until_drive_fault(Rig& rig, int ticks) {
  FirstFault f;
  const std::array<double, 2> tau{0.5, 0.5};
  for (int k = 0; k < ticks && f.tick < 0; ++k) {
    (void)rig.driver.command_torque(tau);
    (void)rig.driver.write();
    rig.now += 1'000'000;
    rig.serve();
    const hal::ActuatorStatus s = rig.driver.read_until(0);
    if (s.error == hal::ActuatorError::drive_fault) f = {k, s};
  }
  return f;
}

TEST(CanPlantFaults, DriveFaultAtReportsTheMitErrorCodeFromThatRoundOn) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, true);
  pc.mit_reply_dlc8 = true;
  pc.drive_fault_at_s = 0.01;
  pc.drive_fault_joint = 1;
  pc.drive_fault_code = 0x05;
  Rig rig(MotorProtocol::mit, pc);
  rig.enable();
  ASSERT_TRUE(rig.driver.enabled());
  const FirstFault f = run_until_drive_fault(rig, 50);
  // Round k ends at plant time k + 1 ms; the fault comes after round 9's replies (10 ms): round 10's carry it.
  EXPECT_EQ(f.tick, 10);
  EXPECT_EQ(f.status.what(), "elbow (joint 1, motor id 2): drive reports error code 0x05");
  EXPECT_EQ(rig.plant.mit(1).error_code(), 0x05);
  EXPECT_EQ(rig.plant.mit(0).error_code(), 0);
  EXPECT_EQ(rig.plant.stats().drive_faults, 1U);
  EXPECT_NE(rig.plant.summary().find("fault_drive_faults=1\n"), std::string::npos);
}

TEST(CanPlantFaults, DriveFaultAtIdlesTheOdriveAxisAndItsNextHeartbeatSaysSo) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::odrive, true);
  pc.drive_fault_at_s = 0.01;
  pc.drive_fault_joint = 0;
  pc.drive_fault_code = hal::odrive::kErrorEstopRequested;
  Rig rig(MotorProtocol::odrive, pc);
  rig.enable();
  ASSERT_TRUE(rig.driver.enabled());
  const FirstFault f = run_until_drive_fault(rig, 200);
  // Heartbeats on plant time: with round 0's poll (1 ms), then every 100 ms: the one at 101 ms
  // (round 100) is the first after the fault at 10 ms.
  EXPECT_EQ(f.tick, 100);
  EXPECT_EQ(f.status.what(), "shoulder (joint 0, node 1): axis_error 0x02000000, axis state 1 (idle) while running");
  EXPECT_EQ(rig.plant.odrive(0).axis_state(), hal::odrive::kAxisStateIdle);
  EXPECT_EQ(rig.plant.odrive(0).torque(), 0.0);
  EXPECT_EQ(rig.plant.odrive(1).axis_state(), hal::odrive::kAxisStateClosedLoop);
  EXPECT_EQ(rig.plant.stats().drive_faults, 1U);
}

TEST(CanPlantFaults, ErrorFrameAtPutsTheHostBusOff) {
  sim::CanPlantConfig pc = plant_config(MotorProtocol::mit, true);
  pc.error_frame_at_s = 0.01;
  Rig rig(MotorProtocol::mit, pc);
  rig.enable();
  const std::array<double, 2> tau{0.0, 0.0};
  int bus_off_tick = -1;
  for (int k = 0; k < 20 && bus_off_tick < 0; ++k) {
    (void)rig.driver.command_torque(tau);
    (void)rig.driver.write();
    rig.serve();
    if (rig.driver.read_until(0).error == hal::ActuatorError::bus_off) bus_off_tick = k;
  }
  EXPECT_EQ(bus_off_tick, 9);  // the 10th round reaches plant time 10 ms
  EXPECT_EQ(rig.link.host().counters().bus_off, 1U);
  EXPECT_EQ(rig.plant.stats().error_frames, 1U);
}

// ---- N joints, mixed protocols, several buses ----

namespace od = hal::odrive;

hal::CanFrame mit_command(std::uint32_t id, double tau, const hal::MitLimits& lim) {
  hal::CanFrame f;
  EXPECT_TRUE(hal::mit::encode_command(id, {0, 0, 0, 0, tau}, lim, f).ok());
  return f;
}

// The torque an MIT drive applies for a pure-torque command: t_ff as it decodes it.
double mit_applied(std::uint32_t id, double tau, const hal::MitLimits& lim) {
  const hal::Decoded<hal::MitCommand> d = hal::mit::decode_command(mit_command(id, tau, lim), id, lim);
  EXPECT_TRUE(d.ok());
  return d.value.t;
}

std::size_t drain(hal::CanBus& bus, std::vector<hal::CanFrame>& out) {
  std::array<hal::ReceivedFrame, 64> rx{};
  std::size_t total = 0;
  for (std::size_t n; (n = bus.receive(rx)) > 0; total += n)
    for (std::size_t i = 0; i < n; ++i) out.push_back(rx[i].frame);
  return total;
}

template <int N>
void expect_state_eq(const sim::CanPlant& plant, const sim::RigidBodySim<sim::PlanarArm<N>>& ref) {
  ASSERT_EQ(plant.q().size(), static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) {
    const auto j = static_cast<std::size_t>(i);
    EXPECT_EQ(plant.q()[j], ref.q()(i)) << "q of joint " << i;
    EXPECT_EQ(plant.qd()[j], ref.qd()(i)) << "qd of joint " << i;
  }
}

sim::ArmModelConfig planar_config(int links) {
  sim::ArmModelConfig m;
  m.kind = sim::ArmModelKind::planar;
  for (int i = 0; i < links; ++i) {
    const double k = 1.0 - 0.1 * i;
    m.links.push_back({4.0 * k, 0.5 * k, 0.25 * k, 0.1 * k, 1.5 * k, 0.3 * k});
  }
  return m;
}

TEST(ArmSimulation, TwoLinkWithNoiseIsTheFixedSizeSimulationAndNoise) {
  const std::array<double, 2> q0{0.4, -0.3};
  const std::unique_ptr<sim::ArmSimulation> a = sim::make_arm_simulation(sim::ArmModelConfig{}, q0, 30.0, 7);
  ASSERT_EQ(a->joints(), 2U);
  sim::RigidBodySim<sim::TwoLinkArm> ref(sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3));
  sim::MeasurementNoise<2> noise(30.0, 7);
  std::array<double, 2> q{}, qd{};
  for (int k = 0; k < 100; ++k) {
    const std::array<double, 2> tau{10.0 * std::sin(0.05 * k), -2.0};
    a->step(tau, 1e-3);
    ref.step(core::Vec<2>(tau[0], tau[1]), 1e-3, 1);
    a->measure(q, qd);
    // The same draws in the same order: q's joints, then qd's.
    const core::Vec<2> nq = noise.apply(ref.q(), 0), nqd = noise.apply(ref.qd(), 1);
    ASSERT_EQ(q[0], nq(0)) << k;
    ASSERT_EQ(q[1], nq(1)) << k;
    ASSERT_EQ(qd[0], nqd(0)) << k;
    ASSERT_EQ(qd[1], nqd(1)) << k;
  }
  EXPECT_EQ(vec2(a->q()), ref.q());
  EXPECT_EQ(vec2(a->qd()), ref.qd());
  EXPECT_NE(q[0], a->q()[0]);  // the noise is on
}

TEST(ArmSimulation, MakeRefusesAnInvalidModelOrAnotherNumberOfAngles) {
  const std::array<double, 3> q0{};
  EXPECT_THROW((void)sim::make_arm_simulation(sim::ArmModelConfig{}, q0, {}, 0), std::invalid_argument);
  sim::ArmModelConfig nine;
  nine.kind = sim::ArmModelKind::planar;
  nine.links.resize(9);
  EXPECT_EQ(sim::validate(nine), "planar arm with 9 links: allowed 1..8");
  const std::array<double, 9> q9{};
  EXPECT_THROW((void)sim::make_arm_simulation(nine, q9, {}, 0), std::invalid_argument);
  const std::unique_ptr<sim::ArmSimulation> one = sim::make_arm_simulation(planar_config(1), std::array<double, 1>{0.5}, {}, 0);
  EXPECT_EQ(one->joints(), 1U);
  EXPECT_EQ(one->q()[0], 0.5);
}

TEST(CanPlantJoints, ThreePlanarMitJointsInLockStepMatchTheDirectIntegrationBitForBit) {
  sim::CanPlantConfig c;
  c.joint_count = 3;
  c.model = sim::three_link_arm_config();
  c.lockstep = true;
  c.limits = wide_limits();
  const std::array<double, 3> q0{0.3, -0.2, 0.5};
  for (std::size_t j = 0; j < 3; ++j) c.joints[j].q0 = q0[j];
  ASSERT_EQ(sim::validate(c), "");
  sim::VirtualCanLink link;
  sim::CanPlant plant(link.device(), c);
  const hal::MitLimits lim = wide_limits();
  std::vector<hal::CanFrame> rx;
  for (canid_t id : {1U, 2U, 3U}) (void)link.host().send(hal::mit::make_special(id, hal::mit::Special::enter_motor_mode));
  plant.service(0);
  ASSERT_EQ(drain(link.host(), rx), 3U);
  const hal::Decoded<hal::MitReply> r3 = hal::mit::decode_reply(rx[2], 0, 3, lim);
  ASSERT_TRUE(r3.ok());
  EXPECT_NEAR(r3.value.p, 0.5, hal::mit::quantum(lim.p_min, lim.p_max, 16));

  sim::RigidBodySim<sim::PlanarArm<3>> ref(sim::three_link_arm(), core::Vec<3>(q0[0], q0[1], q0[2]));
  constexpr int kRounds = 50;
  for (int k = 0; k < kRounds; ++k) {
    const std::array<double, 3> tau{30.0 * std::sin(0.1 * k), -12.0 + 0.3 * k, 4.0 * std::cos(0.2 * k)};
    core::Vec<3> applied;
    rx.clear();
    for (std::uint32_t j = 0; j < 3; ++j) {
      (void)link.host().send(mit_command(j + 1, tau[j], lim));
      plant.service(0);
      // Nothing before the third joint's command completes the round.
      ASSERT_EQ(drain(link.host(), rx), j < 2 ? 0U : 3U) << "round " << k << " joint " << j;
      applied(static_cast<Eigen::Index>(j)) = mit_applied(j + 1, tau[j], lim);
    }
    ref.step(applied, 1e-3, 1);
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(plant.last_torque()[j], applied(static_cast<Eigen::Index>(j)));
      const auto r = hal::mit::decode_reply(rx[j], 0, static_cast<std::uint8_t>(j + 1), lim);
      ASSERT_TRUE(r.ok());
      EXPECT_NEAR(r.value.p, ref.q()(static_cast<Eigen::Index>(j)), hal::mit::quantum(lim.p_min, lim.p_max, 16));
    }
  }
  EXPECT_EQ(plant.stats().rounds, static_cast<std::uint64_t>(kRounds));
  expect_state_eq(plant, ref);
  // The arm moved: a wrong model or torque mapping could not meet the reference by accident.
  EXPECT_GT(std::abs(ref.q()(0) - q0[0]), 1e-3);
  EXPECT_NE(plant.summary().find("protocol=mit\njoints=mit:0:1,mit:0:2,mit:0:3\n"), std::string::npos);
  EXPECT_NE(plant.summary().find("\nq=" ), std::string::npos);
}

TEST(CanPlantJoints, MixedMitAndOdriveJointsOnOneBusEachSpeakTheirProtocol) {
  sim::CanPlantConfig c;
  c.lockstep = true;
  c.limits = wide_limits();
  c.joints[0].protocol = MotorProtocol::mit;
  c.joints[0].motor_id = 1;
  c.joints[1].protocol = MotorProtocol::odrive;
  c.joints[1].motor_id = 2;  // CAN IDs 0x40..0x5F: clear of MIT id 1 and host id 0
  hal::MitLimits odrive_limits = wide_limits();
  odrive_limits.t_max = 7.5;  // the axis torque limit
  c.joints[1].limits = odrive_limits;
  ASSERT_EQ(sim::validate(c), "");
  sim::VirtualCanLink link;
  sim::CanPlant plant(link.device(), c);
  std::vector<hal::CanFrame> rx;

  // Idle feedback is the ODrive axis' alone: its heartbeat and estimate, nothing from the MIT drive.
  plant.service(0);
  ASSERT_EQ(drain(link.host(), rx), 2U);
  EXPECT_EQ(rx[0].id(), od::make_id(2, od::kHeartbeat));
  EXPECT_EQ(rx[1].id(), od::make_id(2, od::kGetEncoderEstimates));

  (void)link.host().send(hal::mit::make_special(1, hal::mit::Special::enter_motor_mode));
  (void)link.host().send(od::encode_set_axis_state(2, od::kAxisStateClosedLoop));
  (void)link.host().send(od::encode_set_controller_mode(2, od::kControlModeTorque, od::kInputModePassthrough));
  rx.clear();
  plant.service(1'000'000);
  // The MIT reply to enter motor mode and the axis' heartbeat for its new state.
  ASSERT_EQ(drain(link.host(), rx), 2U);
  EXPECT_EQ(rx[0].id(), 0U);
  EXPECT_EQ(rx[1].id(), od::make_id(2, od::kHeartbeat));
  EXPECT_EQ(plant.odrive(1).axis_state(), od::kAxisStateClosedLoop);
  EXPECT_FALSE(plant.mit(1).motor_mode());  // joint 1's MIT slot is not on the bus

  const hal::MitLimits lim = wide_limits();
  sim::RigidBodySim<sim::TwoLinkArm> ref(sim::TwoLinkArm{}, core::Vec<2>(0.4, -0.3));
  std::int64_t now = 2'000'000;
  for (int k = 0; k < 20; ++k) {
    rx.clear();
    (void)link.host().send(mit_command(1, 25.0, lim));
    (void)link.host().send(od::encode_set_input_torque(2, -9.0F));  // beyond the axis limit: 7.5 applies
    plant.service(now += 1'000'000);
    ref.step(core::Vec<2>(mit_applied(1, 25.0, lim), -7.5), 1e-3, 1);
    // Round 0's poll also sends the axis' first cyclic heartbeat.
    ASSERT_EQ(drain(link.host(), rx), k == 0 ? 3U : 2U) << k;
    const auto mit_reply = hal::mit::decode_reply(rx[0], 0, 1, lim);
    ASSERT_TRUE(mit_reply.ok()) << k;
    EXPECT_NEAR(mit_reply.value.p, ref.q()(0), hal::mit::quantum(lim.p_min, lim.p_max, 16));
    const auto est = od::decode_encoder_estimates(rx.back(), 2);
    ASSERT_TRUE(est.ok()) << k;
    EXPECT_NEAR(est.value.position_rad, ref.q()(1), 1e-6);
  }
  EXPECT_EQ(plant.last_torque()[1], -7.5);
  EXPECT_EQ(plant.q()[0], ref.q()(0));
  EXPECT_EQ(plant.q()[1], ref.q()(1));
  EXPECT_EQ(plant.stats().rounds, 20U);
  EXPECT_EQ(plant.stats().frames_ignored, 0U);
  EXPECT_NE(plant.summary().find("protocol=mixed\njoints=mit:0:1,odrive:0:2\n"), std::string::npos);
}

// A host a round ahead on one bus: round k on both buses, then round k + 1 on bus 0, all waiting
// when the plant looks. Taken in the order they arrived, round k completes with bus 1's commands
// before bus 0's next ones count; bus by bus, bus 0's second command to each motor would land
// inside round k (a round overrun) and round k would integrate round k + 1's torques.
TEST(CanPlantBuses, FramesOfAllBusesAreTakenInTheOrderTheyArrived) {
  sim::CanPlantConfig c;
  c.joint_count = 4;
  c.model = planar_config(4);
  c.bus_count = 2;
  c.lockstep = true;
  c.limits = wide_limits();
  const std::array<std::size_t, 4> bus{0, 0, 1, 1};
  const std::array<std::uint32_t, 4> id{1, 2, 1, 2};
  for (std::size_t j = 0; j < 4; ++j) {
    c.joints[j].bus = bus[j];
    c.joints[j].motor_id = id[j];
  }
  ASSERT_EQ(sim::validate(c), "");
  sim::VirtualCanLink link0, link1;
  std::array<hal::CanBus*, 2> buses{&link0.device(), &link1.device()};
  sim::CanPlant plant(buses, c);
  const hal::MitLimits lim = wide_limits();
  std::vector<hal::CanFrame> rx;
  for (std::size_t j = 0; j < 4; ++j)
    (void)(bus[j] == 0 ? link0 : link1).host().send(hal::mit::make_special(id[j], hal::mit::Special::enter_motor_mode));
  plant.service(0);
  (void)drain(link0.host(), rx);
  (void)drain(link1.host(), rx);

  (void)link0.host().send(mit_command(1, 5.0, lim));  // round 1, bus 0
  (void)link0.host().send(mit_command(2, 5.0, lim));
  (void)link1.host().send(mit_command(1, 5.0, lim));  // round 1, bus 1
  (void)link1.host().send(mit_command(2, 5.0, lim));
  (void)link0.host().send(mit_command(1, -7.0, lim));  // round 2, bus 0, before the plant looked
  (void)link0.host().send(mit_command(2, -7.0, lim));
  plant.service(0);
  EXPECT_EQ(plant.stats().rounds, 1U);
  EXPECT_EQ(plant.stats().round_overruns, 0U);
  EXPECT_NEAR(plant.last_torque()[0], 5.0, hal::mit::quantum(lim.t_min, lim.t_max, 12));  // round 1's, not round 2's
  (void)link1.host().send(mit_command(1, -7.0, lim));  // round 2 completes with bus 1's commands
  (void)link1.host().send(mit_command(2, -7.0, lim));
  plant.service(0);
  EXPECT_EQ(plant.stats().rounds, 2U);
  EXPECT_EQ(plant.stats().round_overruns, 0U);
  EXPECT_NEAR(plant.last_torque()[3], -7.0, hal::mit::quantum(lim.t_min, lim.t_max, 12));
}

TEST(CanPlantBuses, FourJointsOnTwoBusesAnswerEachOnItsOwnBus) {
  sim::CanPlantConfig c;
  c.joint_count = 4;
  c.model = planar_config(4);
  c.bus_count = 2;
  c.host_ids = {0, 7};
  c.lockstep = true;
  c.limits = wide_limits();
  // The same motor ids on both buses.
  const std::array<std::size_t, 4> bus{0, 0, 1, 1};
  const std::array<std::uint32_t, 4> id{1, 2, 1, 2};
  for (std::size_t j = 0; j < 4; ++j) {
    c.joints[j].bus = bus[j];
    c.joints[j].motor_id = id[j];
    c.joints[j].q0 = 0.1 * static_cast<double>(j);
  }
  ASSERT_EQ(sim::validate(c), "");
  sim::VirtualCanLink link0, link1;
  std::array<hal::CanBus*, 2> buses{&link0.device(), &link1.device()};
  sim::CanPlant plant(buses, c);
  std::array<hal::CanBus*, 2> hosts{&link0.host(), &link1.host()};
  const hal::MitLimits lim = wide_limits();
  std::vector<hal::CanFrame> rx0, rx1;
  for (std::size_t j = 0; j < 4; ++j)
    (void)hosts[bus[j]]->send(hal::mit::make_special(id[j], hal::mit::Special::enter_motor_mode));
  plant.service(0);
  ASSERT_EQ(drain(link0.host(), rx0), 2U);
  ASSERT_EQ(drain(link1.host(), rx1), 2U);
  EXPECT_EQ(rx1[0].id(), 7U);  // bus 1's host id
  const auto first = hal::mit::decode_reply(rx1[1], 7, 2, lim);
  ASSERT_TRUE(first.ok());
  EXPECT_NEAR(first.value.p, 0.3, hal::mit::quantum(lim.p_min, lim.p_max, 16));  // joint 3, not joint 1

  sim::RigidBodySim<sim::PlanarArm<4>> ref(sim::PlanarArm<4>({c.model.links[0], c.model.links[1], c.model.links[2],
                                                              c.model.links[3]}),
                                            core::Vec<4>(0.0, 0.1, 0.2, 0.3));
  const std::array<double, 4> tau{6.0, -3.0, 2.0, -1.0};
  for (int k = 0; k < 30; ++k) {
    rx0.clear();
    rx1.clear();
    // Bus 0's commands alone do not complete the round: it waits for bus 1's.
    (void)link0.host().send(mit_command(1, tau[0], lim));
    (void)link0.host().send(mit_command(2, tau[1], lim));
    plant.service(0);
    EXPECT_EQ(drain(link0.host(), rx0) + drain(link1.host(), rx1), 0U) << k;
    (void)link1.host().send(mit_command(1, tau[2], lim));
    (void)link1.host().send(mit_command(2, tau[3], lim));
    plant.service(0);
    core::Vec<4> applied;
    for (std::size_t j = 0; j < 4; ++j) applied(static_cast<Eigen::Index>(j)) = mit_applied(id[j], tau[j], lim);
    ref.step(applied, 1e-3, 1);
    ASSERT_EQ(drain(link0.host(), rx0), 2U) << k;
    ASSERT_EQ(drain(link1.host(), rx1), 2U) << k;
    for (std::size_t j = 0; j < 4; ++j) {
      const hal::CanFrame& f = (bus[j] == 0 ? rx0 : rx1)[j % 2];
      const auto r = hal::mit::decode_reply(f, bus[j] == 0 ? 0 : 7, static_cast<std::uint8_t>(id[j]), lim);
      ASSERT_TRUE(r.ok()) << "joint " << j;
      EXPECT_NEAR(r.value.p, ref.q()(static_cast<Eigen::Index>(j)), hal::mit::quantum(lim.p_min, lim.p_max, 16));
    }
  }
  // Four doubles fill an AVX register: the plant's and this file's copies of the vectorised RK4 may
  // fuse multiply-adds differently (-march=native, GCC's default fp-contract), a few ulp apart.
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(plant.q()[j], ref.q()(static_cast<Eigen::Index>(j)), 1e-14) << "q of joint " << j;
    EXPECT_NEAR(plant.qd()[j], ref.qd()(static_cast<Eigen::Index>(j)), 1e-13) << "qd of joint " << j;
  }
  EXPECT_GT(std::abs(ref.q()(0)), 1e-3);  // it moved from q0 = 0
  const sim::CanPlantStats& s = plant.stats();
  EXPECT_EQ(s.rounds, 30U);
  EXPECT_EQ(s.bus[0].frames_in, 2U + 60U);
  EXPECT_EQ(s.bus[1].frames_in, 2U + 60U);
  EXPECT_EQ(s.bus[0].frames_out, 2U + 60U);
  EXPECT_EQ(s.bus[1].frames_out, 2U + 60U);
  EXPECT_EQ(s.frames_in, 124U);
  EXPECT_EQ(s.frames_ignored, 0U);
  EXPECT_NE(plant.summary().find("\nbus1_frames_in=62\nbus1_frames_out=62\nbus1_send_failures=0\n"), std::string::npos);
}

TEST(CanPlantBuses, ErrorFrameGoesToItsBusOnly) {
  sim::CanPlantConfig c;
  c.bus_count = 2;
  c.joints[1].bus = 1;
  c.lockstep = true;
  c.error_frame_at_s = 0.002;
  c.error_frame_bus = 1;
  ASSERT_EQ(sim::validate(c), "");
  sim::VirtualCanLink link0, link1;
  std::array<hal::CanBus*, 2> buses{&link0.device(), &link1.device()};
  sim::CanPlant plant(buses, c);
  std::vector<hal::CanFrame> rx;
  for (int k = 0; k < 3; ++k) {
    (void)link0.host().send(mit_command(1, 0.0, c.limits));
    (void)link1.host().send(mit_command(2, 0.0, c.limits));
    plant.service(0);
    (void)drain(link0.host(), rx);
    (void)drain(link1.host(), rx);
  }
  EXPECT_EQ(plant.stats().error_frames, 1U);
  EXPECT_EQ(link1.host().counters().bus_off, 1U);
  EXPECT_EQ(link0.host().counters().bus_off, 0U);
  EXPECT_EQ(link1.host().state(), hal::BusState::bus_off);
  EXPECT_EQ(link0.host().state(), hal::BusState::error_active);
}

TEST(CanPlantValidate, JointCountIsOneToEightAndMatchesTheModel) {
  sim::CanPlantConfig c;
  c.joint_count = 0;
  EXPECT_EQ(sim::validate(c), "joint count 0: allowed 1..8");
  c.joint_count = 9;
  EXPECT_EQ(sim::validate(c), "joint count 9: allowed 1..8");
  c.joint_count = 3;
  EXPECT_EQ(sim::validate(c), "model: 2 joints (the two-link arm) for joint count 3: allowed the same number");
  c.model = planar_config(3);
  EXPECT_EQ(sim::validate(c), "");
  c.joint_count = 8;
  c.model = planar_config(8);
  EXPECT_EQ(sim::validate(c), "");
  c.joint_count = 1;
  c.model = planar_config(1);
  EXPECT_EQ(sim::validate(c), "");
  c.model = planar_config(2);
  EXPECT_EQ(sim::validate(c), "model: 2 joints (planar links) for joint count 1: allowed the same number");
  c.joint_count = 2;
  c.model.links[1].inertia = 0.0;
  EXPECT_EQ(sim::validate(c), "model: planar link 1 inertia 0: allowed (0, 1e4] kg m^2");
  c.model.links[1].inertia = 0.1;
  c.model.links[1].com = 0.9;
  EXPECT_EQ(sim::validate(c), "model: planar link 1 com 0.9: allowed [0, 0.45] m (the link's length)");
  c = {};
  c.model.two_link.p3 = 2.0;
  EXPECT_EQ(sim::validate(c), "model: two-link p1 3.473, p2 0.196, p3 2: allowed p1 p2 - p2^2 - p3^2 > 0 (M positive definite)");
  c = {};
  c.drive_fault_at_s = 0.1;
  c.drive_fault_code = 1;
  c.mit_reply_dlc8 = true;
  c.joint_count = 3;
  c.model = planar_config(3);
  c.drive_fault_joint = 3;
  EXPECT_EQ(sim::validate(c), "drive fault joint 3: allowed 0..2");
  // The code's range is the faulted joint's protocol's.
  c.drive_fault_joint = 2;
  c.drive_fault_code = 0x100;
  EXPECT_EQ(sim::validate(c), "drive fault code 256: allowed 1..255 (the MIT error byte)");
  c.joints[2].protocol = MotorProtocol::odrive;
  c.joints[2].motor_id = 3;
  EXPECT_EQ(sim::validate(c), "");
}

TEST(CanPlantValidate, MotorIdsAreUniquePerBusNotAcrossBuses) {
  sim::CanPlantConfig c;
  c.joints[1].motor_id = 1;
  EXPECT_EQ(sim::validate(c), "motor id 1 of joints 0 and 1 on bus 0: allowed once per bus");
  c.bus_count = 2;
  c.joints[1].bus = 1;
  EXPECT_EQ(sim::validate(c), "");
  c.joints[1].bus = 2;
  EXPECT_EQ(sim::validate(c), "bus 2 of joint 1: allowed 0..1 (bus count 2)");
  c.joints[1].bus = 1;
  c.host_ids[1] = 1;
  EXPECT_EQ(sim::validate(c), "motor id 1 of joint 1: allowed 1..255 and != host id 1");
  c.host_ids[1] = 0x800;
  EXPECT_EQ(sim::validate(c), "host id 0x800 of bus 1: allowed 0..0x7FF");
  c = {};
  c.bus_count = 9;
  EXPECT_EQ(sim::validate(c), "bus count 9: allowed 1..8");
  c = {};
  c.error_frame_at_s = 1.0;
  c.error_frame_bus = 1;
  EXPECT_EQ(sim::validate(c), "error frame bus 1: allowed 0..0 (bus count 1)");
  // Two ODrive axes with one node id on one bus; on two buses they may share it.
  c = {};
  c.protocol = MotorProtocol::odrive;
  c.joints[0].motor_id = 4;
  c.joints[1].motor_id = 4;
  EXPECT_EQ(sim::validate(c), "motor id 4 of joints 0 and 1 on bus 0: allowed once per bus");
  c.bus_count = 2;
  c.joints[1].bus = 1;
  EXPECT_EQ(sim::validate(c), "");
  // An MIT id inside an ODrive node's CAN IDs (node << 5 | cmd) on the same bus.
  c = {};
  c.joints[1].protocol = MotorProtocol::odrive;
  c.joints[0].motor_id = 70;
  EXPECT_EQ(sim::validate(c),
            "motor id 70 of joint 0 (MIT) on bus 0: allowed outside 64..95, the CAN IDs of node 2 of joint 1 (ODrive)");
  c.joints[0].motor_id = 1;
  c.host_ids[0] = 0x41;
  EXPECT_EQ(sim::validate(c),
            "host id 65 of bus 0 (MIT replies): allowed outside 64..95, the CAN IDs of node 2 of joint 1 (ODrive)");
  c.host_ids[0] = 0;
  hal::MitLimits bad = hal::kAk80_9Limits;
  bad.t_max = bad.t_min;
  c.joints[0].limits = bad;
  EXPECT_EQ(sim::validate(c).rfind("limits of joint 0: t_min = -18, t_max = -18: allowed", 0), 0U) << sim::validate(c);
}

TEST(CanPlantValidate, ConstructionRefusesABusListOfAnotherLength) {
  sim::CanPlantConfig c;
  c.bus_count = 2;
  c.joints[1].bus = 1;
  sim::VirtualCanLink link;
  EXPECT_THROW(sim::CanPlant(link.device(), c), std::invalid_argument);
  std::array<hal::CanBus*, 2> with_null{&link.device(), nullptr};
  EXPECT_THROW(sim::CanPlant(with_null, c), std::invalid_argument);
}

}  // namespace
