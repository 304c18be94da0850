// SPDX-License-Identifier: Apache-2.0
// The loop over hal::CanArm on an in-process VirtualCanLink with the simulated drives (CanPlant): tracking, then the plant
// goes silent; in lock step, drive faults, saturated and late feedback, and the re-enable after a bus-off.
#include <pthread.h>
#include <sched.h>

#include "sslbpinn/hal/can_arm.hpp"

#include <gtest/gtest.h>

#include <linux/can/error.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <thread>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace fw = sslbpinn::firmware;
namespace sim = sslbpinn::sim;
namespace hal = sslbpinn::hal;

// SCHED_FIFO for this thread and the threads it starts, where the process may have it: a test on
// the wall clock whose plant thread starves beside busy processes tests the machine, not the loop.
class FifoWhilePossible {
 public:
  explicit FifoWhilePossible(int priority) {
    pthread_getschedparam(pthread_self(), &policy_, &param_);
    sched_param p{};
    p.sched_priority = priority;
    set_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
  }
  ~FifoWhilePossible() {
    if (set_) pthread_setschedparam(pthread_self(), policy_, &param_);
  }
  FifoWhilePossible(const FifoWhilePossible&) = delete;
  FifoWhilePossible& operator=(const FifoWhilePossible&) = delete;

 private:
  int policy_ = SCHED_OTHER;
  sched_param param_{};
  bool set_ = false;
};

TEST(CanArmLoop, PlantGoesSilentSafeStopWithinFiveTicks) {
  const FifoWhilePossible fifo(20);  // the plant thread below inherits it
  sim::VirtualCanLink link;
  fw::FwConfig cfg = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-vcan-mit.toml");
  cfg.loop.duration = 2.0;
  cfg.loop.read_timeout = 0.5;
  cfg.safety.overrun_budget = 1000000;
  cfg.safety.stale_ticks = 3;
  cfg.telemetry.status = false;
  // The start from q0 = (0.4, -0.3) asks for more than an AK80-9 gives: the driver clamps to 18 N m.
  for (fw::JointConfig& j : cfg.joints) j.torque_max = 100.0;

  sim::CanPlantConfig pc;
  pc.protocol = hal::MotorProtocol::mit;
  pc.lockstep = true;
  pc.rate_hz = cfg.loop.rate;
  pc.stop_after_s = 0.3;  // plant time: 300 command rounds, then nothing
  ASSERT_EQ(sim::validate(pc), "");

  std::atomic<bool> quit{false};
  std::thread plant_thread([&] {
    sim::CanPlant plant(link.device(), pc);
    while (!quit.load()) {
      const std::int64_t now = hal::monotonic_now_ns();
      plant.service(now);
      link.device().wait_readable_until(std::min(plant.next_deadline_ns(now), now + 1'000'000));
    }
  });

  hal::Result<std::unique_ptr<hal::CanArm>> backend = fw::make_can_arm(link.host(), cfg);
  ASSERT_TRUE(backend.ok()) << backend.error().message;
  hal::MonotonicClock clock;
  auto loop = fw::make_control_loop(cfg, *backend.value(), clock);
  fw::WeightSet w;
  const fw::WeightCounts n = loop->weight_counts();
  w.M.assign(n.M, 0.1);
  w.C.assign(n.C, 0.1);
  w.F.assign(n.F, 0.1);
  loop->set_weights(w);
  ASSERT_TRUE(loop->enable()) << loop->supervisor().last_transition().text();
  fw::LoopRequests rq;
  loop->run(rq);
  quit = true;
  plant_thread.join();

  const fw::SupervisorStatus& s = loop->supervisor();
  // Silent drives cannot confirm the disable either: that is the stop's premise, so the state
  // stays safe-stop and the unconfirmed disable is logged.
  EXPECT_EQ(s.state(), fw::SupervisorState::safe_stop);
  EXPECT_EQ(fw::to_string(s.reason()), "stale feedback");
  EXPECT_EQ(s.last_transition().from, fw::SupervisorState::safe_stop);
  EXPECT_NE(s.last_transition().text().find("disable not confirmed"), std::string_view::npos)
      << s.last_transition().text();
  // The last tick with fresh feedback from both joints, and the tick of the stop.
  fw::TickRecord r;
  std::int64_t last_fresh = -1, ticks = 0;
  double max_e_tracking = 0.0;
  while (loop->ticks().pop(r)) {
    ++ticks;
    if (r.stale_mask == 0) last_fresh = r.tick;
    if (r.stepped && r.t > 0.2 && r.stale_mask == 0) max_e_tracking = std::max(max_e_tracking, std::hypot(r.e[0], r.e[1]));
  }
  const std::int64_t stop_tick = loop->tick_count() - 1;  // the stop ends the run (on_safe_stop = "exit")
  EXPECT_GT(last_fresh, 250);  // it ran for real before the plant went silent
  EXPECT_LE(stop_tick - last_fresh, 5) << "last fresh tick " << last_fresh << ", stop at " << stop_tick;
  EXPECT_LT(max_e_tracking, 0.6);
  EXPECT_LT(ticks, 1000);  // stopped long before the 2 s duration
  // The stop on an in-process bus: nothing to flush, and the loop said so.
  EXPECT_NE(loop->stop_log().find("no interface queue"), std::string::npos) << loop->stop_log();
}

// ---------------------------------------------------------------------------------------------
// CanArm + ControlLoop over the link with the plant in lock step, on one thread and in
// virtual time: every fault lands on a known tick.

namespace {

using hal::CanFrame;

// Time passes only when the loop sleeps to its next deadline and while the backend waits on the
// bus. before_tick runs ahead of each tick of ControlLoop::run with the tick's index: the test's
// script of faults. The link stamps frames on the real clock, so the loop's age check (read end
// on this clock minus a stamp) never fires here: staleness comes from the driver alone.
class VirtualClock final : public hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void sleep_until(std::int64_t deadline_ns) noexcept override {
    advance_to(deadline_ns);
    if (before_tick) before_tick(next_tick_);
    ++next_tick_;
  }
  void advance_to(std::int64_t t) noexcept { now_ = std::max(now_, t); }
  std::function<void(std::int64_t)> before_tick;

 private:
  std::int64_t now_ = 1'000'000'000;
  std::int64_t next_tick_ = 0;
};

// The drives' end of the link as the plant sees it, with the test's faults on what the drives
// send: `silent` loses every frame (drives without power); `lag_motor` holds that MIT motor's
// replies until the host's next frame goes out or lag_ns has passed (a drive a period behind);
// `saturate_motor` reports that motor's position at the end code 0xFFFF.
class DeviceTap final : public hal::CanBus {
 public:
  DeviceTap(sim::VirtualCanBus& dev, const VirtualClock& clock) : dev_(&dev), clock_(&clock) {}

  hal::SendStatus send(const CanFrame& f) noexcept override {
    if (silent) return hal::SendStatus::ok;
    if (reply_of(f, saturate_motor)) {
      CanFrame g = f;
      g.raw.data[1] = 0xFF;
      g.raw.data[2] = 0xFF;
      return dev_->send(g);
    }
    if (reply_of(f, lag_motor) && held_count_ < held_.size()) {
      held_[held_count_++] = {clock_->now_ns() + lag_ns, f};
      return hal::SendStatus::ok;
    }
    return dev_->send(f);
  }
  std::size_t receive(std::span<hal::ReceivedFrame> out) noexcept override { return dev_->receive(out); }
  hal::WaitStatus wait_readable_until(std::int64_t d) noexcept override { return dev_->wait_readable_until(d); }
  [[nodiscard]] hal::CanCounters counters() const noexcept override { return dev_->counters(); }
  [[nodiscard]] hal::BusState state() const noexcept override { return dev_->state(); }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }

  // Delivers the held frames that are due at now_ns (all of them with `all`), in order.
  void release(std::int64_t now_ns, bool all) noexcept {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < held_count_; ++i) {
      if (all || held_[i].due_ns <= now_ns) {
        (void)dev_->send(held_[i].frame);
      } else {
        held_[kept++] = held_[i];
      }
    }
    held_count_ = kept;
  }
  [[nodiscard]] std::int64_t next_release_ns() const noexcept {
    std::int64_t t = std::numeric_limits<std::int64_t>::max();
    for (std::size_t i = 0; i < held_count_; ++i) t = std::min(t, held_[i].due_ns);
    return t;
  }

  bool silent = false;
  std::uint8_t lag_motor = 0;  // 0: none
  std::int64_t lag_ns = 900'000;
  std::uint8_t saturate_motor = 0;

 private:
  static bool reply_of(const CanFrame& f, std::uint8_t motor) noexcept {
    return motor != 0 && f.is_classic_data() && f.id() == 0 && f.raw.len >= 6 && f.raw.data[0] == motor;
  }
  struct Held {
    std::int64_t due_ns;
    CanFrame frame;
  };
  sim::VirtualCanBus* dev_;
  const VirtualClock* clock_;
  std::array<Held, 64> held_{};
  std::size_t held_count_ = 0;
};

// The backend's end of the link. While the backend waits for a frame the plant is served and
// virtual time moves on to the plant's next event, at most to the deadline. Every frame the
// backend sends is logged; a lagging drive's held reply is delivered just before it goes out.
class LockstepBus final : public hal::CanBus {
 public:
  LockstepBus(sim::VirtualCanBus& host, VirtualClock& clock, DeviceTap& tap)
      : host_(&host), clock_(&clock), tap_(&tap) {
    sent.reserve(100000);
  }
  void attach(sim::CanPlant& plant) { plant_ = &plant; }

  hal::SendStatus send(const CanFrame& f) noexcept override {
    tap_->release(clock_->now_ns(), true);
    sent.push_back(f);
    return host_->send(f);
  }
  std::size_t receive(std::span<hal::ReceivedFrame> out) noexcept override { return host_->receive(out); }
  hal::WaitStatus wait_readable_until(std::int64_t deadline_ns) noexcept override {
    for (;;) {
      const std::int64_t now = clock_->now_ns();
      tap_->release(now, false);
      plant_->service(now);
      if (host_->pending() > 0) return hal::WaitStatus::readable;
      if (now >= deadline_ns) return hal::WaitStatus::timeout;
      const std::int64_t next = std::min(plant_->next_deadline_ns(now), tap_->next_release_ns());
      clock_->advance_to(std::min(deadline_ns, std::max(next, now + 1000)));
    }
  }
  [[nodiscard]] hal::CanCounters counters() const noexcept override { return host_->counters(); }
  [[nodiscard]] hal::BusState state() const noexcept override { return host_->state(); }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }

  std::vector<CanFrame> sent;

 private:
  sim::VirtualCanBus* host_;
  VirtualClock* clock_;
  DeviceTap* tap_;
  sim::CanPlant* plant_ = nullptr;
};

fw::FwConfig lockstep_config(hal::MotorProtocol protocol, double duration) {
  fw::FwConfig cfg = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-vcan-mit.toml");
  cfg.loop.duration = duration;
  cfg.telemetry.status = false;
  for (fw::JointConfig& j : cfg.joints) {
    j.protocol = protocol;
    j.torque_max = 100.0;  // the start from q0 asks for more than the drives give; they clamp
  }
  return cfg;
}

sim::CanPlantConfig lockstep_plant(hal::MotorProtocol protocol) {
  sim::CanPlantConfig pc;
  pc.protocol = protocol;
  pc.lockstep = true;
  pc.mit_reply_dlc8 = true;  // CubeMars replies, with the error byte
  return pc;
}

struct LockstepRig {
  LockstepRig(const fw::FwConfig& config, const sim::CanPlantConfig& plant_config)
      : cfg(config), plant(tap, plant_config) {
    EXPECT_EQ(sim::validate(plant_config), "");
    bus.attach(plant);
    hal::Result<std::unique_ptr<hal::CanArm>> b = fw::make_can_arm(bus, cfg);
    EXPECT_TRUE(b.ok()) << b.error().message;
    backend = std::move(b).value();
    loop = fw::make_control_loop(cfg, *backend, clock);
    fw::WeightSet w;
    const fw::WeightCounts n = loop->weight_counts();
    w.M.assign(n.M, 0.1);
    w.C.assign(n.C, 0.1);
    w.F.assign(n.F, 0.1);
    loop->set_weights(w);
  }
  // Enables, runs, and collects the tick records and the transitions.
  void run() {
    ASSERT_TRUE(loop->enable()) << loop->supervisor().last_transition().text();
    loop->run(rq);
    fw::TickRecord r;
    while (loop->ticks().pop(r)) records.push_back(r);
    fw::Transition t;
    while (loop->events().pop(t)) transitions.push_back(t);
  }
  // The first transition from running to safe-stop at or after `from_tick`.
  [[nodiscard]] const fw::Transition* stop(std::int64_t from_tick = 0) const {
    for (const fw::Transition& t : transitions)
      if (t.from == fw::SupervisorState::running && t.to == fw::SupervisorState::safe_stop && t.tick >= from_tick)
        return &t;
    return nullptr;
  }
  [[nodiscard]] std::uint64_t counter(const std::string& name) const {
    for (const auto& [k, v] : backend->counter_list())
      if (k == name) return v;
    ADD_FAILURE() << "no backend counter " << name;
    return 0;
  }

  fw::FwConfig cfg;
  sim::VirtualCanLink link;
  VirtualClock clock;
  DeviceTap tap{link.device(), clock};
  LockstepBus bus{link.host(), clock, tap};
  sim::CanPlant plant;
  std::unique_ptr<hal::CanArm> backend;
  std::unique_ptr<fw::ControlLoop> loop;
  fw::LoopRequests rq;
  std::vector<fw::TickRecord> records;
  std::vector<fw::Transition> transitions;
};

CanFrame mit_zero_torque(canid_t motor) {
  CanFrame f;
  EXPECT_TRUE(hal::mit::encode_command(motor, hal::MitCommand{}, hal::kAk80_9Limits, f).ok());
  return f;
}

// The stop's frames are the last on the link: zero torque to both drives, then their disable.
void expect_zero_torque_then_disable(const std::vector<CanFrame>& sent, const CanFrame& zero1, const CanFrame& zero2,
                                     const CanFrame& off1, const CanFrame& off2) {
  ASSERT_GE(sent.size(), 6U);
  const std::size_t n = sent.size();
  EXPECT_EQ(sent[n - 4], zero1);
  EXPECT_EQ(sent[n - 3], zero2);
  EXPECT_EQ(sent[n - 2], off1);
  EXPECT_EQ(sent[n - 1], off2);
  // The tick before the stop still commanded torque.
  EXPECT_FALSE(sent[n - 6] == zero1 && sent[n - 5] == zero2);
}

}  // namespace

TEST(CanArmLoopLockstep, MitDriveFaultStopsNamingJointMotorAndCodeThenZeroTorqueThenExitMotorMode) {
  sim::CanPlantConfig pc = lockstep_plant(hal::MotorProtocol::mit);
  pc.drive_fault_at_s = 0.2;
  pc.drive_fault_joint = 1;
  pc.drive_fault_code = 0x05;
  LockstepRig rig(lockstep_config(hal::MotorProtocol::mit, 1.0), pc);
  rig.run();

  const fw::SupervisorStatus& s = rig.loop->supervisor();
  EXPECT_EQ(s.state(), fw::SupervisorState::safe_stop);  // the drives confirmed the exit
  EXPECT_EQ(fw::to_string(s.reason()), "drive fault");
  const fw::Transition* stop = rig.stop();
  ASSERT_NE(stop, nullptr);
  // Round r (the commands of tick r) ends at plant time r + 1 ms and is read by tick r + 1: the
  // fault raised after round 199 is in round 200's replies, read by tick 201.
  EXPECT_EQ(stop->tick, 201);
  EXPECT_EQ(stop->reason, fw::StopReason::drive_fault);
  EXPECT_EQ(stop->joint, 1);
  EXPECT_EQ(stop->text(), "elbow (joint 1, motor id 2): drive reports error code 0x05");
  EXPECT_EQ(rig.loop->tick_count(), 202);
  // 2 enter motor mode, 2 commands per tick, 2 exit motor mode.
  EXPECT_EQ(rig.bus.sent.size(), 2U + 2U * 202U + 2U);
  expect_zero_torque_then_disable(rig.bus.sent, mit_zero_torque(1), mit_zero_torque(2),
                                  hal::mit::make_special(1, hal::mit::Special::exit_motor_mode),
                                  hal::mit::make_special(2, hal::mit::Special::exit_motor_mode));
  EXPECT_FALSE(rig.plant.mit(0).motor_mode());
  EXPECT_FALSE(rig.plant.mit(1).motor_mode());
  EXPECT_GE(rig.counter("drive_faults"), 1U);
  for (const fw::TickRecord& r : rig.records)
    if (r.tick <= 200) {
      ASSERT_EQ(r.state, fw::SupervisorState::running) << r.tick;
    }
}

TEST(CanArmLoopLockstep, OdriveAxisErrorStopsNamingJointNodeErrorAndStateThenZeroTorqueThenIdle) {
  sim::CanPlantConfig pc = lockstep_plant(hal::MotorProtocol::odrive);
  pc.drive_fault_at_s = 0.2;
  pc.drive_fault_joint = 0;
  pc.drive_fault_code = hal::odrive::kErrorEstopRequested;
  LockstepRig rig(lockstep_config(hal::MotorProtocol::odrive, 1.0), pc);
  rig.run();

  const fw::SupervisorStatus& s = rig.loop->supervisor();
  EXPECT_EQ(s.state(), fw::SupervisorState::safe_stop);
  EXPECT_EQ(fw::to_string(s.reason()), "drive fault");
  const fw::Transition* stop = rig.stop();
  ASSERT_NE(stop, nullptr);
  // The axes' heartbeats run on plant time: round 0 (1 ms), then every 100 ms. The one of round
  // 200 (201 ms) is the first after the fault at 200 ms; tick 201 reads it.
  EXPECT_EQ(stop->tick, 201);
  EXPECT_EQ(stop->joint, 0);
  EXPECT_EQ(stop->text(), "shoulder (joint 0, node 1): axis_error 0x02000000, axis state 1 (idle) while running");
  EXPECT_EQ(rig.loop->tick_count(), 202);
  // Clear_Errors, Set_Controller_Mode, Set_Axis_State per axis; 2 torques per tick; 2 idle requests.
  EXPECT_EQ(rig.bus.sent.size(), 6U + 2U * 202U + 2U);
  expect_zero_torque_then_disable(rig.bus.sent, hal::odrive::encode_set_input_torque(1, 0.0F),
                                  hal::odrive::encode_set_input_torque(2, 0.0F),
                                  hal::odrive::encode_set_axis_state(1, hal::odrive::kAxisStateIdle),
                                  hal::odrive::encode_set_axis_state(2, hal::odrive::kAxisStateIdle));
  EXPECT_EQ(rig.plant.odrive(0).axis_state(), hal::odrive::kAxisStateIdle);
  EXPECT_EQ(rig.plant.odrive(1).axis_state(), hal::odrive::kAxisStateIdle);
  // The enable set torque control before it asked for closed loop.
  ASSERT_GE(rig.bus.sent.size(), 6U);
  EXPECT_EQ(rig.bus.sent[0], hal::odrive::encode_clear_errors(1));
  EXPECT_EQ(rig.bus.sent[2], hal::odrive::encode_set_controller_mode(1, 1, 1));
  EXPECT_EQ(rig.bus.sent[4], hal::odrive::encode_set_axis_state(1, hal::odrive::kAxisStateClosedLoop));
}

TEST(CanArmLoopLockstep, SaturatedMitPositionStopsAsFeedbackSaturated) {
  LockstepRig rig(lockstep_config(hal::MotorProtocol::mit, 1.0), lockstep_plant(hal::MotorProtocol::mit));
  // From tick 150 on, motor 1 reports its position at the end code 0xFFFF (p = p_max = 12.5 rad).
  rig.clock.before_tick = [&](std::int64_t tick) {
    if (tick == 150) rig.tap.saturate_motor = 1;
  };
  rig.run();

  EXPECT_EQ(fw::to_string(rig.loop->supervisor().reason()), "feedback saturated");
  const fw::Transition* stop = rig.stop();
  ASSERT_NE(stop, nullptr);
  EXPECT_EQ(stop->tick, 150);
  EXPECT_EQ(stop->joint, 0);
  // Saturation comes before the position limit (3.2 rad) the same reading also breaks.
  EXPECT_EQ(stop->text().rfind("shoulder: q = 12.5 rad, qd = ", 0), 0U) << stop->text();
  EXPECT_EQ(rig.loop->tick_count(), 151);
  expect_zero_torque_then_disable(rig.bus.sent, mit_zero_torque(1), mit_zero_torque(2),
                                  hal::mit::make_special(1, hal::mit::Special::exit_motor_mode),
                                  hal::mit::make_special(2, hal::mit::Special::exit_motor_mode));
}

TEST(CanArmLoopLockstep, MitDriveOneTickBehindIsStaleEveryTickAndStops) {
  LockstepRig rig(lockstep_config(hal::MotorProtocol::mit, 0.5), lockstep_plant(hal::MotorProtocol::mit));
  // From tick 100 on, motor 2's replies arrive after the read's deadline, just before the next command.
  rig.clock.before_tick = [&](std::int64_t tick) {
    if (tick == 100) rig.tap.lag_motor = 2;
  };
  rig.run();

  EXPECT_EQ(fw::to_string(rig.loop->supervisor().reason()), "stale feedback");
  const fw::Transition* stop = rig.stop();
  ASSERT_NE(stop, nullptr);
  // Stale on ticks 100 (nothing), 101, 102, 103 (each with the previous command's reply, late):
  // the fourth is more than stale_ticks = 3.
  EXPECT_EQ(stop->tick, 103);
  EXPECT_EQ(stop->joint, 1);
  EXPECT_EQ(stop->text(), "elbow: no fresh feedback for 4 ticks (limit 3)");
  for (const fw::TickRecord& r : rig.records) {
    if (r.tick >= 100 && r.tick <= 103) {
      EXPECT_EQ(r.stale_mask, 0b10U) << r.tick;
    }
    if (r.tick < 100) {
      EXPECT_EQ(r.stale_mask, 0U) << r.tick;
    }
  }
  // Late: the replies to the commands of ticks 99..102, the last read by the disable.
  EXPECT_EQ(rig.counter("late_replies"), 4U);
  EXPECT_EQ(rig.counter("missing_replies"), 4U);
  expect_zero_torque_then_disable(rig.bus.sent, mit_zero_torque(1), mit_zero_torque(2),
                                  hal::mit::make_special(1, hal::mit::Special::exit_motor_mode),
                                  hal::mit::make_special(2, hal::mit::Special::exit_motor_mode));
  EXPECT_EQ(rig.loop->supervisor().state(), fw::SupervisorState::safe_stop);
}

TEST(CanArmLoopLockstep, ReenableAfterABusOffThatRecoveredRunsOnOnlyOnceTheBusIsErrorActive) {
  fw::FwConfig cfg = lockstep_config(hal::MotorProtocol::mit, 0.7);
  cfg.safety.on_safe_stop = fw::OnSafeStop::hold;
  LockstepRig rig(cfg, lockstep_plant(hal::MotorProtocol::mit));
  rig.clock.before_tick = [&](std::int64_t tick) {
    sim::VirtualCanBus& host = rig.link.host();
    switch (tick) {
      case 200: rig.tap.silent = true; break;  // the drives lose power
      case 203:  // ... and the bus goes off while the fourth stale tick reads
        host.inject_error_frame(hal::make_bus_off_error_frame());
        break;
      case 300:  // restart-ms: back, but with the error counters still at the warning level
        host.inject_error_frame(hal::make_restarted_error_frame());
        host.inject_error_frame(hal::make_controller_error_frame(CAN_ERR_CRTL_TX_WARNING));
        rig.tap.silent = false;
        break;
      case 350: rig.rq.reenable = true; break;
      case 400: host.inject_error_frame(hal::make_controller_error_frame(CAN_ERR_CRTL_ACTIVE)); break;
      case 450: rig.rq.reenable = true; break;
      default: break;
    }
  };
  rig.run();

  std::vector<std::string> seen;
  for (const fw::Transition& t : rig.transitions)
    seen.push_back(std::to_string(t.tick) + " " + std::string(fw::to_string(t.from)) + "->" +
                   std::string(fw::to_string(t.to)) + " " + std::string(fw::to_string(t.reason)) + ": " +
                   std::string(t.text()));
  ASSERT_EQ(rig.transitions.size(), 11U) << ::testing::PrintToString(seen);
  // The motion starts with an approach from the measured pose, and again after the re-enable.
  EXPECT_EQ(seen[2].rfind("0 running->running none: approach: 1.", 0), 0U) << seen[2];
  EXPECT_EQ(seen[9].rfind("451 running->running none: approach: 1.", 0), 0U) << seen[9];
  seen.erase(seen.begin() + 9);
  seen.erase(seen.begin() + 2);
  // A transition after a tick carries the next tick's number. The stale stop at 203 latched the
  // bus-off of its zero-torque write; the drives could not confirm the disable.
  EXPECT_EQ(seen[2], "203 running->safe-stop stale feedback: shoulder: no fresh feedback for 4 ticks (limit 3)");
  EXPECT_EQ(seen[3],
            "204 safe-stop->safe-stop stale feedback: disable not confirmed (shoulder (joint 0, motor id 1): the bus "
            "refused frame 0x001): the drives are unreachable");
  // Re-enable with the bus at error-warning: the drives answer, but the latched fault stays.
  EXPECT_EQ(seen[4], "351 safe-stop->enabling none: re-enable requested after stale feedback");
  EXPECT_EQ(seen[5],
            "351 enabling->safe-stop enable failed: drives enabled, but the bus is error-warning, not error-active: "
            "still latched: bus-off: no commands sent");
  // Error-active again: the re-enable clears it and the arm runs to the end of the duration.
  EXPECT_EQ(seen[6], "451 safe-stop->enabling none: re-enable requested after enable failed");
  EXPECT_EQ(seen[7], "451 enabling->running none: drives enabled: can");
  EXPECT_EQ(seen[8], "699 running->safe-stop shutdown: end of the run");
  std::size_t running_after = 0;
  for (const fw::TickRecord& r : rig.records)
    if (r.tick >= 451 && r.state == fw::SupervisorState::running && r.stepped && r.stale_mask == 0) ++running_after;
  EXPECT_EQ(running_after, 248U);  // ticks 451..698 (699 is the shutdown's)
  EXPECT_EQ(rig.loop->tick_count(), 700);
  EXPECT_EQ(rig.counter("bus_off"), 1U);
  EXPECT_EQ(rig.counter("bus_restarted"), 1U);
  EXPECT_EQ(rig.counter("error_warning"), 1U);
}

TEST(CanArmLoop, EveryErrorFrameClassReachesTheBackendCounters) {
  sim::VirtualCanLink link;
  fw::FwConfig cfg = lockstep_config(hal::MotorProtocol::mit, 1.0);
  hal::Result<std::unique_ptr<hal::CanArm>> b = fw::make_can_arm(link.host(), cfg);
  ASSERT_TRUE(b.ok()) << b.error().message;
  const std::uint8_t stuff[CAN_ERR_DLC] = {0, 0, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_LOC_DATA};
  const std::uint8_t trx[CAN_ERR_DLC] = {0, 0, 0, 0, CAN_ERR_TRX_CANH_NO_WIRE};
  link.host().inject_error_frame(hal::make_error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR, stuff));
  link.host().inject_error_frame(hal::make_error_frame(CAN_ERR_TRX, trx));
  link.host().inject_error_frame(hal::make_error_frame(CAN_ERR_ACK));
  link.host().inject_error_frame(hal::make_error_frame(CAN_ERR_ACK));
  link.host().inject_error_frame(hal::make_error_frame(CAN_ERR_LOSTARB));
  link.host().inject_error_frame(hal::make_tx_timeout_error_frame());
  (void)b.value()->read_until(hal::monotonic_now_ns());
  std::map<std::string, std::uint64_t> c;
  for (const auto& [k, v] : b.value()->counter_list()) c[k] = v;
  EXPECT_EQ(c.at("bus_error_frames"), 6U);
  EXPECT_EQ(c.at("protocol_errors"), 1U);
  EXPECT_EQ(c.at("bus_errors"), 1U);
  EXPECT_EQ(c.at("transceiver_errors"), 1U);
  EXPECT_EQ(c.at("ack_errors"), 2U);
  EXPECT_EQ(c.at("lost_arbitration"), 1U);
  EXPECT_EQ(c.at("tx_timeouts"), 1U);
  EXPECT_EQ(c.at("replies"), 0U);  // none of them was data
  EXPECT_EQ(b.value()->bus_state(), hal::BusState::error_active);
}
