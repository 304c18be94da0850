// SPDX-License-Identifier: Apache-2.0
// The fault matrix: sslbpinn-fw's loop and hal::CanArm against the simulated
// drives (CanPlant, lock step) on one virtual clock, one fault per row, made to happen on the
// frames (lost, late, duplicated, malformed, foreign, frozen, jumped, NaN), on the bus (bus-off),
// on the drives (killed) or on the process (a stall). Every row ends in a counted, logged, safe
// state, with its reaction in ticks, and nothing but zero torque and the disable on the bus after
// the stop. Deterministic: the same ticks on every run. The README's fault table comes from here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "forwarding_actuators.hpp"
#include "virtual_time_rig.hpp"

namespace fw = sslbpinn::firmware;
namespace hal = sslbpinn::hal;
namespace sim = sslbpinn::sim;

namespace {

constexpr std::int64_t kFaultTick = 500;  // every fault starts here
constexpr std::int64_t kPeriod = 1'000'000;
constexpr std::int64_t kComputeNs = 50'000;  // from the end of a read to the commands going out

// The loop's backend with a tick counter the taps can read, and the host's sends per tick.
class CountingBackend final : public sslbpinn::testing::ForwardingActuators {
 public:
  CountingBackend(hal::CanArm& inner, rig::RigBus& bus, rig::VirtualClock& clock)
      : ForwardingActuators(inner), inner_(&inner), bus_(&bus), clock_(&clock) {}
  hal::ActuatorStatus read_until(std::int64_t d) noexcept override {
    ++tick;
    first_send_of_tick.push_back(bus_->sent.size());
    if (on_tick) on_tick(tick);
    return inner_->read_until(d);
  }
  hal::ActuatorStatus write() noexcept override {
    clock_->advance_to(clock_->now_ns() + kComputeNs);
    return inner_->write();
  }
  [[nodiscard]] std::uint64_t counter(const std::string& name) const {
    for (const auto& [k, v] : inner_->counter_list())
      if (k == name) return v;
    ADD_FAILURE() << "no counter " << name;
    return 0;
  }

  std::int64_t tick = -1;                       // the tick being read (-1 before the first)
  std::vector<std::size_t> first_send_of_tick;  // index into bus.sent where each tick began
  std::function<void(std::int64_t tick)> on_tick;

 private:
  hal::CanArm* inner_;
  rig::RigBus* bus_;
  rig::VirtualClock* clock_;
};

struct Rig {
  hal::MotorProtocol protocol;
  fw::FwConfig cfg;
  sim::CanPlantConfig pc;
  sim::VirtualCanLink link;
  rig::VirtualClock clock;
  rig::RigBus bus{link, clock};
  std::optional<sim::CanPlant> plant;
  std::unique_ptr<hal::CanArm> can;
  std::unique_ptr<CountingBackend> backend;
  std::unique_ptr<fw::ControlLoop> loop;
  std::vector<fw::TickRecord> records;

  explicit Rig(hal::MotorProtocol p) : protocol(p) {
    cfg = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-vcan-mit.toml");
    cfg.loop.duration = 1.0;
    cfg.telemetry.status = false;
    cfg.safety.stale_ticks = 3;
    for (fw::JointConfig& j : cfg.joints) {
      j.protocol = p;
      // The start from q0 = (0.4, -0.3) asks for more than the drives give; the driver clamps.
      j.torque_max = 100.0;
    }
    pc.protocol = p;
    pc.lockstep = true;
    pc.rate_hz = cfg.loop.rate;
    pc.idle_period_ns = 1'000'000;  // ODrive: heartbeats while enabling, on the virtual clock
  }

  // Everything but the run, so a row can change the configuration first.
  void start() {
    ASSERT_EQ(sim::validate(pc), "");
    plant.emplace(link.device(), pc);
    bus.attach(&*plant);
    hal::Result<std::unique_ptr<hal::CanArm>> b = fw::make_can_arm(bus, cfg);
    ASSERT_TRUE(b.ok()) << b.error().message;
    can = std::move(b).value();
    backend = std::make_unique<CountingBackend>(*can, bus, clock);
    loop = fw::make_control_loop(cfg, *backend, clock);
    fw::WeightSet w;
    const fw::WeightCounts n = loop->weight_counts();
    w.M.assign(n.M, 0.1);
    w.C.assign(n.C, 0.1);
    w.F.assign(n.F, 0.1);
    loop->set_weights(w);
  }

  std::function<void(std::int64_t tick)> on_tick;  // runs before each tick's read

  void run() {
    start();
    backend->on_tick = on_tick;
    ASSERT_TRUE(loop->enable()) << loop->supervisor().last_transition().text();
    fw::LoopRequests rq;
    loop->run(rq);
    loop->finish_safe_stop();
    fw::TickRecord r;
    while (loop->ticks().pop(r)) records.push_back(r);
    ASSERT_EQ(static_cast<std::int64_t>(records.size()), loop->tick_count()) << "the tick ring dropped records";
  }

  // The tick of the stop (the first not running), or -1.
  [[nodiscard]] std::int64_t stop_tick() const {
    for (const fw::TickRecord& r : records)
      if (r.state != fw::SupervisorState::running) return r.tick;
    return -1;
  }
  [[nodiscard]] std::int64_t last_fresh_before(std::int64_t tick) const {
    std::int64_t last = -1;
    for (const fw::TickRecord& r : records)
      if (r.tick < tick && r.stale_mask == 0) last = r.tick;
    return last;
  }
  // The transition into safe-stop (the loop's own record of it).
  [[nodiscard]] const fw::Transition* stop_transition() const {
    for (const fw::Transition& t : transitions)
      if (t.from == fw::SupervisorState::running && t.to == fw::SupervisorState::safe_stop) return &t;
    return nullptr;
  }
  std::vector<fw::Transition> transitions;
  void collect_transitions() {
    fw::Transition t;
    while (loop->events().pop(t)) transitions.push_back(t);
  }

  // From the stop tick on, every torque command on the bus is zero (within the codec's step) and
  // the last frames are the disable. Returns what was wrong, empty if nothing.
  [[nodiscard]] std::string nothing_stale_after(std::int64_t stop) const {
    const std::size_t from = backend->first_send_of_tick.at(static_cast<std::size_t>(stop));
    const double step = hal::mit::quantum(cfg.joints[0].limits.t_min, cfg.joints[0].limits.t_max, hal::mit::kTorqueBits);
    bool disabled = false;
    for (std::size_t i = from; i < bus.sent.size(); ++i) {
      const hal::CanFrame& f = bus.sent[i].frame;
      if (protocol == hal::MotorProtocol::mit) {
        const hal::mit::Special s = hal::mit::special_of(f);
        if (s == hal::mit::Special::exit_motor_mode) {
          disabled = true;
          continue;
        }
        if (s != hal::mit::Special::none) return "special frame " + std::string(hal::mit::to_string(s)) + " after the stop";
        const hal::Decoded<hal::MitCommand> c = hal::mit::decode_command(f, f.id(), cfg.joints[0].limits);
        if (!c.ok()) continue;
        if (std::abs(c.value.t) > step || c.value.kp != 0.0 || c.value.kd != 0.0)
          return "torque " + std::to_string(c.value.t) + " N m sent " + std::to_string(i - from) + " frames after the stop";
      } else {
        const std::uint32_t cmd = hal::odrive::cmd_of(f.id());
        if (cmd == hal::odrive::kSetAxisState) {
          disabled = true;
          continue;
        }
        if (cmd == hal::odrive::kSetInputTorque) {
          float t = 0.0F;
          std::memcpy(&t, f.raw.data, sizeof t);
          if (t != 0.0F) return "torque " + std::to_string(t) + " N m sent after the stop";
        }
      }
    }
    return disabled ? "" : "no disable frame after the stop";
  }
};

// A reply frame's joint (MIT: data[0] is the motor id; ODrive: the node), or -1.
int joint_of(const Rig& r, const hal::CanFrame& f) {
  if (r.protocol == hal::MotorProtocol::mit) {
    if (f.raw.len < 1) return -1;
    return f.raw.data[0] == 1 ? 0 : f.raw.data[0] == 2 ? 1 : -1;
  }
  const std::uint32_t node = hal::odrive::node_of(f.id());
  return node == 1 ? 0 : node == 2 ? 1 : -1;
}
bool is_feedback(const Rig& r, const hal::CanFrame& f) {
  return r.protocol == hal::MotorProtocol::mit || hal::odrive::cmd_of(f.id()) == hal::odrive::kGetEncoderEstimates;
}

// The common end of a row that stops: the reason, the reaction, the log and the bus.
void expect_stop(Rig& r, fw::StopReason reason, std::int64_t from_tick, std::int64_t reaction,
                 const std::string& log_text) {
  r.collect_transitions();
  const std::int64_t stop = r.stop_tick();
  ASSERT_GE(stop, 0) << "no stop";
  EXPECT_EQ(r.loop->supervisor().reason(), reason) << fw::to_string(r.loop->supervisor().reason());
  EXPECT_NE(r.loop->supervisor().state(), fw::SupervisorState::running);
  EXPECT_EQ(stop - from_tick, reaction) << "stop at tick " << stop;
  const fw::Transition* t = r.stop_transition();
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->tick, stop);
  EXPECT_NE(t->text().find(log_text), std::string_view::npos) << t->text();
  EXPECT_EQ(r.nothing_stale_after(stop), "");
  // The stop tick itself sent zero torque and was not computed by the controller from the fault.
  EXPECT_EQ(r.records[static_cast<std::size_t>(stop)].tau[0], 0.0);
  EXPECT_EQ(r.records[static_cast<std::size_t>(stop)].tau[1], 0.0);
}

void expect_runs_through(Rig& r) {
  r.collect_transitions();
  EXPECT_EQ(r.loop->supervisor().reason(), fw::StopReason::shutdown)
      << (r.stop_transition() != nullptr ? std::string(r.stop_transition()->text()) : std::string());
  EXPECT_EQ(r.loop->tick_count(), 1000);
  // Tracking after the fault began is as good as before it.
  double max_e = 0.0;
  for (const fw::TickRecord& rec : r.records)
    if (rec.tick > 300 && rec.stepped) max_e = std::max(max_e, std::hypot(rec.e[0], rec.e[1]));
  EXPECT_LT(max_e, 0.25);
}

// ---- reply loss -----------------------------------------------------------------------------

struct LossResult {
  std::uint64_t dropped = 0;
  std::int64_t first_run_of_four = -1;  // the tick whose read completed four lost in a row
};

LossResult run_with_loss(Rig& r, double p, std::uint64_t seed) {
  LossResult res;
  auto rng = std::make_shared<std::mt19937_64>(seed);
  auto run = std::make_shared<std::array<int, 2>>();
  r.bus.tap = [&r, &res, rng, run, p](hal::CanFrame& f, std::int64_t, std::int64_t&) {
    const std::int64_t tick = r.backend->tick;
    const int j = joint_of(r, f);
    if (tick < kFaultTick || j < 0 || !is_feedback(r, f)) return 1;
    const bool lose = std::uniform_real_distribution<double>(0.0, 1.0)(*rng) < p;
    (*run)[static_cast<std::size_t>(j)] = lose ? (*run)[static_cast<std::size_t>(j)] + 1 : 0;
    if (lose) ++res.dropped;
    // The reply to tick k's command is read by tick k + 1.
    if ((*run)[static_cast<std::size_t>(j)] == 4 && res.first_run_of_four < 0) res.first_run_of_four = tick + 1;
    return lose ? 0 : 1;
  };
  r.run();
  return res;
}

TEST(FaultMatrix, ReplyLossOnePercentIsCountedAndTolerated) {
  Rig r(hal::MotorProtocol::mit);
  const LossResult l = run_with_loss(r, 0.01, 1);
  ASSERT_EQ(l.first_run_of_four, -1);
  EXPECT_GT(l.dropped, 3U);
  EXPECT_EQ(r.backend->counter("missing_replies"), l.dropped);
  expect_runs_through(r);
}

TEST(FaultMatrix, ReplyLossFivePercentIsCountedAndTolerated) {
  Rig r(hal::MotorProtocol::mit);
  const LossResult l = run_with_loss(r, 0.05, 2);
  ASSERT_EQ(l.first_run_of_four, -1);
  EXPECT_GT(l.dropped, 30U);
  EXPECT_EQ(r.backend->counter("missing_replies"), l.dropped);
  expect_runs_through(r);
}

TEST(FaultMatrix, ReplyLossTwentyPercentStopsAtTheFirstFourInARow) {
  Rig r(hal::MotorProtocol::mit);
  r.cfg.loop.duration = 3.0;
  const LossResult l = run_with_loss(r, 0.2, 3);
  ASSERT_GT(l.first_run_of_four, kFaultTick) << "this seed must produce a run of four";
  // Four lost replies of one joint in a row: stale on four ticks, the fourth is over stale_ticks.
  expect_stop(r, fw::StopReason::stale_feedback, l.first_run_of_four, 0, "no fresh feedback for 4 ticks (limit 3)");
}

// ---- late, duplicated, malformed, foreign ----------------------------------------------------

TEST(FaultMatrix, RepliesDelayedPastTheDeadlineStopAsStale) {
  Rig r(hal::MotorProtocol::mit);
  r.bus.tap = [&r](hal::CanFrame&, std::int64_t now, std::int64_t& at) {
    if (r.backend->tick >= kFaultTick) at = now + 5 * kPeriod;
    return 1;
  };
  r.run();
  // The replies to tick 500's command onwards arrive 5 ms late: ticks 501..504 have none.
  EXPECT_EQ(r.last_fresh_before(r.stop_tick()), kFaultTick);
  expect_stop(r, fw::StopReason::stale_feedback, kFaultTick, 4, "no fresh feedback for 4 ticks (limit 3)");
  EXPECT_EQ(r.backend->counter("missing_replies"), 8U);
}

TEST(FaultMatrix, DuplicatedRepliesAreCountedAndTolerated) {
  Rig r(hal::MotorProtocol::mit);
  r.bus.tap = [&r](hal::CanFrame&, std::int64_t, std::int64_t&) { return r.backend->tick >= kFaultTick ? 2 : 1; };
  r.run();
  // Each joint, each tick from the fault on (the replies to ticks 500..998, read by 501..999).
  EXPECT_EQ(r.backend->counter("duplicate_replies"), 2U * 499U);
  expect_runs_through(r);
}

TEST(FaultMatrix, WrongDlcIsMalformedAndStopsAsStale) {
  Rig r(hal::MotorProtocol::mit);
  r.bus.tap = [&r](hal::CanFrame& f, std::int64_t, std::int64_t&) {
    if (r.backend->tick >= kFaultTick && joint_of(r, f) == 1) f.raw.len = 5;
    return 1;
  };
  r.run();
  expect_stop(r, fw::StopReason::stale_feedback, kFaultTick, 4, "elbow: no fresh feedback for 4 ticks");
  // The replies to ticks 500..503, to the stop tick's zero torque and to the disable.
  EXPECT_EQ(r.backend->counter("malformed"), 6U);
}

TEST(FaultMatrix, AFloodOfForeignIdsIsCountedAndTolerated) {
  Rig r(hal::MotorProtocol::mit);
  std::uint64_t sent = 0;
  std::int64_t next_ns = -1;
  r.bus.babble = [&r, &sent, &next_ns](std::int64_t now, std::vector<hal::CanFrame>& out) {
    if (r.backend->tick < kFaultTick) return;
    if (next_ns < 0) next_ns = now;
    // 32 frames of nobody's ID each period, about a third of a 1 Mbit/s bus.
    for (; next_ns <= now; next_ns += kPeriod / 32) {
      const std::array<std::uint8_t, 8> data{1, 2, 3, 4, 5, 6, 7, 8};
      out.push_back(hal::CanFrame::classic(static_cast<canid_t>(0x300 + sent % 32), data));
      ++sent;
    }
  };
  r.run();
  EXPECT_GT(sent, 490U * 32U);
  // Every one is counted, but for those still queued when the run ended.
  EXPECT_LE(sent - r.backend->counter("wrong_id"), 32U);
  EXPECT_GT(r.backend->counter("wrong_id"), 490U * 32U);
  expect_runs_through(r);
}

// ---- the drives and the bus ----------------------------------------------------------------

TEST(FaultMatrix, PlantKilledStopsAsStaleAndTheUnconfirmedDisableIsLogged) {
  Rig r(hal::MotorProtocol::mit);
  r.on_tick = [&r](std::int64_t tick) {
    if (tick == kFaultTick + 1) r.bus.attach(nullptr);  // after the replies to tick 500's command
  };
  r.run();
  EXPECT_EQ(r.last_fresh_before(r.stop_tick()), kFaultTick + 1);
  expect_stop(r, fw::StopReason::stale_feedback, kFaultTick + 1, 4, "no fresh feedback for 4 ticks");
  EXPECT_EQ(r.loop->supervisor().state(), fw::SupervisorState::safe_stop);
  EXPECT_NE(r.transitions.back().text().find("disable not confirmed"), std::string_view::npos) << r.transitions.back().text();
}

TEST(FaultMatrix, BusOffStopsOnTheTickThatReadsIt) {
  Rig r(hal::MotorProtocol::mit);
  r.on_tick = [&r](std::int64_t tick) {
    if (tick == kFaultTick) r.link.host().inject_error_frame(hal::make_bus_off_error_frame());
  };
  r.run();
  expect_stop(r, fw::StopReason::bus_off, kFaultTick, 0, "bus-off");
  EXPECT_EQ(r.backend->counter("bus_off"), 1U);
}

TEST(FaultMatrix, NanFeedbackIsDiscardedAndStopsAsStale) {
  Rig r(hal::MotorProtocol::odrive);
  r.bus.tap = [&r](hal::CanFrame& f, std::int64_t, std::int64_t&) {
    if (r.backend->tick >= kFaultTick && joint_of(r, f) == 0 && is_feedback(r, f)) {
      const float nan = std::nanf("");
      std::memcpy(f.raw.data, &nan, sizeof nan);  // the position estimate
    }
    return 1;
  };
  r.run();
  expect_stop(r, fw::StopReason::stale_feedback, kFaultTick, 4, "shoulder: no fresh feedback for 4 ticks");
  EXPECT_GE(r.backend->counter("out_of_range"), 4U);
}

// ---- fresh but wrong -------------------------------------------------------------------------

TEST(FaultMatrix, FrozenFeedbackUnderTorqueStops) {
  Rig r(hal::MotorProtocol::mit);
  auto frozen = std::make_shared<std::optional<hal::CanFrame>>();
  r.bus.tap = [&r, frozen](hal::CanFrame& f, std::int64_t, std::int64_t&) {
    if (r.backend->tick >= kFaultTick && joint_of(r, f) == 0) {
      if (!*frozen) *frozen = f;
      f = **frozen;  // the drive repeats one reply for ever
    }
    return 1;
  };
  r.run();
  // The first repeated reading is tick 502's (tick 501 reads the frozen one first): over
  // frozen_ticks = 100 repeats at tick 602.
  expect_stop(r, fw::StopReason::frozen_feedback, kFaultTick + 1, 101, "shoulder: q = ");
  EXPECT_NE(r.stop_transition()->text().find("unchanged for 101 readings"), std::string_view::npos);
}

TEST(FaultMatrix, PositionJumpStopsOnTheTickThatReadsIt) {
  Rig r(hal::MotorProtocol::mit);
  r.bus.tap = [&r](hal::CanFrame& f, std::int64_t, std::int64_t&) {
    if (r.backend->tick >= kFaultTick && joint_of(r, f) == 1) {
      // +300 position codes: 0.114 rad on an AK80-9 range (velocity_max 20 rad/s allows 0.03).
      const int code = (f.raw.data[1] << 8 | f.raw.data[2]) + 300;
      f.raw.data[1] = static_cast<std::uint8_t>(code >> 8);
      f.raw.data[2] = static_cast<std::uint8_t>(code & 0xFF);
    }
    return 1;
  };
  r.run();
  // Replies altered from tick 500's read on are read by tick 501.
  expect_stop(r, fw::StopReason::position_jump, kFaultTick + 1, 0, "elbow: q moved 0.114");
}

TEST(FaultMatrix, SaturatedReadingStops) {
  Rig r(hal::MotorProtocol::mit);
  r.bus.tap = [&r](hal::CanFrame& f, std::int64_t, std::int64_t&) {
    if (r.backend->tick >= kFaultTick && joint_of(r, f) == 0) f.raw.data[1] = f.raw.data[2] = 0xFF;  // p code 0xFFFF
    return 1;
  };
  r.run();
  // The end code reads p_max = 12.5 rad: saturation is what is reported, not the position limit.
  expect_stop(r, fw::StopReason::feedback_saturated, kFaultTick + 1, 0, "shoulder: q = 12.5 rad");
}

TEST(FaultMatrix, LateRepliesAreNotFreshAndStop) {
  Rig r(hal::MotorProtocol::mit);
  // From tick 500 the drives answer 25 us short of a period after each command: the replies creep
  // later each tick until they arrive after the read's deadline, just before the next command.
  // Such a reply answers the earlier command: late, not fresh, so the joint is stale each tick.
  r.bus.tap = [&r](hal::CanFrame&, std::int64_t now, std::int64_t& at) {
    if (r.backend->tick >= kFaultTick) at = now + kPeriod - 25'000;
    return 1;
  };
  r.run();
  const std::int64_t last_fresh = r.last_fresh_before(r.stop_tick());
  EXPECT_GT(last_fresh, kFaultTick);
  expect_stop(r, fw::StopReason::stale_feedback, last_fresh, 4, "no fresh feedback for 4 ticks (limit 3)");
  EXPECT_GE(r.backend->counter("late_replies"), 6U);  // both joints, ticks last_fresh + 2 ... the stop
}

// The tick whose read first saw what the plant injected at plant time t_s (lock step: one round
// per tick, replies reporting the state after the round).
std::int64_t tick_of_plant_time(const Rig& r, double t_s) {
  for (const fw::TickRecord& rec : r.records)
    if (rec.tick > 0 && static_cast<double>(rec.tick) / r.cfg.loop.rate >= t_s) return rec.tick;
  return -1;
}

TEST(FaultMatrix, MitDriveFaultStopsNamingTheJointAndCode) {
  Rig r(hal::MotorProtocol::mit);
  r.pc.mit_reply_dlc8 = true;
  r.pc.drive_fault_at_s = 0.5;
  r.pc.drive_fault_joint = 1;
  r.pc.drive_fault_code = 0x05;
  r.run();
  expect_stop(r, fw::StopReason::drive_fault, tick_of_plant_time(r, 0.5), 1,
              "elbow (joint 1, motor id 2): drive reports error code 0x05");
  EXPECT_EQ(r.loop->supervisor().last_transition().reason, fw::StopReason::drive_fault);
}

TEST(FaultMatrix, OdriveAxisErrorStopsNamingTheJointAndCode) {
  Rig r(hal::MotorProtocol::odrive);
  r.pc.drive_fault_at_s = 0.5;
  r.pc.drive_fault_joint = 0;
  r.pc.drive_fault_code = 0x40;
  r.run();
  expect_stop(r, fw::StopReason::drive_fault, tick_of_plant_time(r, 0.5), 1, "shoulder (joint 0, node 1): axis_error 0x00000040");
}

// ---- the process -----------------------------------------------------------------------------

TEST(FaultMatrix, AStallIsAStopAndNothingComputedFromItIsSent) {
  Rig r(hal::MotorProtocol::mit);
  // The process is stopped for 2 s in the sleep before tick 500 (kill -STOP, kill -CONT).
  r.clock.stall_on_sleep(kFaultTick + 1, 2'000'000'000);
  r.run();
  expect_stop(r, fw::StopReason::stall, kFaultTick, 0, "the loop missed 2000 periods");
  const fw::TickRecord& at = r.records[kFaultTick];
  EXPECT_FALSE(at.stepped) << "the controller integrated the stall";
  for (const fw::TickRecord& rec : r.records) EXPECT_LE(rec.dt, 2.0 * 1e-3 + 1e-12) << "tick " << rec.tick;
}

TEST(FaultMatrix, ALateTickIntegratesAtMostMaxDtPeriods) {
  Rig r(hal::MotorProtocol::mit);
  r.cfg.safety.overrun_budget = 100;
  // Five periods lost in one sleep: under stall_periods, so the run goes on, but the controller's
  // step is capped at max_dt_periods = 2.
  r.clock.stall_on_sleep(kFaultTick + 1, 5 * kPeriod);
  r.run();
  r.collect_transitions();
  EXPECT_EQ(r.loop->supervisor().reason(), fw::StopReason::shutdown);
  double max_dt = 0.0;
  for (const fw::TickRecord& rec : r.records) max_dt = std::max(max_dt, rec.dt);
  EXPECT_DOUBLE_EQ(max_dt, 2e-3);
  EXPECT_EQ(r.loop->stats().overruns.load(), 1U);
}

}  // namespace
