// CanPlant over the in-process virtual CAN link: lock-step rounds, determinism of the closed loop
// through hal::CanArm, the drive watchdog, ODrive idle feedback and every fault option.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "hil_reference.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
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
  c.motor_ids = {1, 1};
  EXPECT_NE(sim::validate(c).find("different"), std::string::npos);
  c = {};
  c.rate_hz = 0.0;
  EXPECT_NE(sim::validate(c).find("rate"), std::string::npos);
  c = {};
  c.motor_ids = {0, 2};
  EXPECT_NE(sim::validate(c).find("motor id 0"), std::string::npos);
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
  c.q0 = sslbpinn::core::Vec<2>(0.0, 1e308);
  EXPECT_EQ(sim::validate(c), "q0 1e+308 rad of joint 1: allowed [-1e4, 1e4] rad");
  c = {};
  c.motor_ids = {3, 3};
  EXPECT_EQ(sim::validate(c), "motor ids 3,3: the two joints need different ids");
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
  ref.step(plant.last_torque(), 1e-3, 1);
  EXPECT_NEAR(plant.last_torque()(0), 10.0, hal::mit::quantum(lim.t_min, lim.t_max, 12));
  EXPECT_EQ(plant.q(), ref.q());
  for (std::size_t j = 0; j < 2; ++j) {
    auto r = hal::mit::decode_reply(rx[j].frame, 0, static_cast<std::uint8_t>(j + 1), lim);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r.value.v, ref.qd()(static_cast<Eigen::Index>(j)), hal::mit::quantum(lim.v_min, lim.v_max, 12));
    EXPECT_NEAR(r.value.t, plant.last_torque()(static_cast<Eigen::Index>(j)), hal::mit::quantum(lim.t_min, lim.t_max, 12));
  }
}

// Tick k: controller step on the feedback (the state at t_k), write, plant integrates, read.
struct LoopResult {
  std::vector<core::Vec<2>> q;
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
  hil::Controller2 ctl;
  ctl.reset(hil::seeded_weights(0));
  const core::PaperTrajectory<2> traj;
  LoopResult out;
  for (std::size_t k = 0; k < ticks; ++k) {
    const core::Vec<2> q(rig.driver.feedback(0).position, rig.driver.feedback(1).position);
    const core::Vec<2> qd(rig.driver.feedback(0).velocity, rig.driver.feedback(1).velocity);
    out.q.push_back(q);
    const core::Vec<2> tau = ctl.step({q, qd}, traj.sample(static_cast<double>(k) * 1e-3), 1e-3);
    (void)rig.driver.command_torque(std::span<const double>(tau.data(), 2));
    (void)rig.driver.write();
    rig.now += 1'000'000;
    rig.serve();
    if (!rig.driver.read_until(0).ok()) ++out.missing;
  }
  out.counters = rig.driver.counters();
  out.loop_replies = out.counters.replies - at_enable.replies;
  out.loop_duplicates = out.counters.duplicate_replies - at_enable.duplicate_replies;
  return out;
}

class LockstepLoop : public ::testing::TestWithParam<MotorProtocol> {};

TEST_P(LockstepLoop, IsDeterministicAndTracksLikeTheInProcessLoop) {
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
  const hil::ReferenceRun ref = hil::in_process_reference(hil::seeded_weights(0), kTicks, 1e-3, {0.4, -0.3});
  const double rms = hil::tracking_rms(a.q, 1e-3);
  EXPECT_NEAR(rms, ref.rms, 0.1 * ref.rms) << "CAN loop " << rms << " vs in-process " << ref.rms;
  // The first ticks see the same state up to the protocol's resolution.
  EXPECT_NEAR(a.q[1](0), ref.q[1](0), 1e-3);
  EXPECT_NEAR(a.q[10](1), ref.q[10](1), 1e-3);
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
  EXPECT_NEAR(rig.plant.last_torque()(0), 20.0, 0.05);
  // 20 ms of silence: still commanded. Past 25 ms: zeroed, counted once per drive.
  rig.now += 20'000'000;
  rig.serve();
  EXPECT_FALSE(rig.plant.mit(0).watchdog_expired());
  EXPECT_NEAR(rig.plant.last_torque()(0), 20.0, 0.05);
  rig.now += 10'000'000;
  rig.serve();
  EXPECT_TRUE(rig.plant.mit(0).watchdog_expired());
  EXPECT_TRUE(rig.plant.mit(1).watchdog_expired());
  EXPECT_EQ(rig.plant.stats().watchdog_expiries, 2U);
  rig.now += 1'000'000;
  rig.serve();
  EXPECT_EQ(rig.plant.last_torque()(0), 0.0);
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

}  // namespace
