// CanPlant: frame handling, lock-step rounds, real-time stepping and fault injection.
#include "sslbpinn/sim_hal/can_plant.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::sim {

namespace od = hal::odrive;

namespace {

std::int64_t seconds_to_ns(double s) noexcept { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

MitEmulatorConfig mit_config(const CanPlantConfig& c, std::size_t j) noexcept {
  MitEmulatorConfig m;
  m.motor_id = static_cast<std::uint8_t>(c.motor_ids[j]);
  m.host_id = c.host_id;
  m.limits = c.limits;
  // One drive control cycle per plant period.
  m.watchdog_cycles = static_cast<std::uint32_t>(std::llround(c.watchdog_ms * 1e-3 * c.rate_hz));
  m.reply_dlc8 = c.mit_reply_dlc8;
  return m;
}

OdriveEmulatorConfig odrive_config(const CanPlantConfig& c, std::size_t j) noexcept {
  OdriveEmulatorConfig o;
  o.node_id = c.motor_ids[j];
  o.encoder_period_ns = static_cast<std::int64_t>(std::llround(1e9 / c.rate_hz));
  o.watchdog_timeout_ns = static_cast<std::int64_t>(c.watchdog_ms) * 1'000'000;
  o.torque_max = c.limits.t_max;
  return o;
}

}  // namespace

std::string validate(const CanPlantConfig& c) {
  char buf[160];
  if (!(c.rate_hz >= 1.0 && c.rate_hz <= 10000.0)) {
    std::snprintf(buf, sizeof buf, "rate %g Hz: allowed 1..10000", c.rate_hz);
    return buf;
  }
  if (std::fmod(1e9, c.rate_hz) != 0.0) {
    std::snprintf(buf, sizeof buf, "rate %g Hz: the period must be a whole number of nanoseconds", c.rate_hz);
    return buf;
  }
  for (std::size_t j = 0; j < CanPlantConfig::kJoints; ++j) {
    const std::uint32_t id = c.motor_ids[j];
    if (c.protocol == hal::MotorProtocol::mit && (id < 1 || id > 255 || id == c.host_id)) {
      std::snprintf(buf, sizeof buf, "motor id %" PRIu32 " of joint %zu: allowed 1..255 and != host id %" PRIu32,
                    id, j, static_cast<std::uint32_t>(c.host_id));
      return buf;
    }
    if (c.protocol == hal::MotorProtocol::odrive && id > od::kMaxNodeId) {
      std::snprintf(buf, sizeof buf, "node id %" PRIu32 " of joint %zu: allowed 0..63", id, j);
      return buf;
    }
  }
  if (c.motor_ids[0] == c.motor_ids[1]) {
    std::snprintf(buf, sizeof buf, "motor ids %" PRIu32 ",%" PRIu32 ": the two joints need different ids",
                  c.motor_ids[0], c.motor_ids[1]);
    return buf;
  }
  if (c.host_id > CAN_SFF_MASK) return "host id: allowed 0..0x7FF";
  if (std::string e = hal::validate_mit_limits(c.limits); !e.empty()) return "limits: " + e;
  if (c.snr_db && !(*c.snr_db >= 0.0 && *c.snr_db <= 200.0)) {
    std::snprintf(buf, sizeof buf, "snr-db %g: allowed [0, 200] dB", *c.snr_db);
    return buf;
  }
  if (c.delay_ns < 0 || c.delay_ns > 1'000'000'000) {
    std::snprintf(buf, sizeof buf, "delay %" PRId64 " ns: allowed [0, 1e9] ns", c.delay_ns);
    return buf;
  }
  // Plant times: the fault times are off when negative.
  const struct {
    const char* name;
    double v, lo;
    const char* allowed;
  } times[] = {{"delay-from", c.delay_from_s, 0.0, "[0, 1e7] s"},
               {"stop-after", c.stop_after_s, -1e7, "[-1e7, 1e7] s (negative = never)"},
               {"error-frame-at", c.error_frame_at_s, -1e7, "[-1e7, 1e7] s (negative = never)"}};
  for (const auto& t : times)
    if (!(t.v >= t.lo && t.v <= 1e7)) {
      std::snprintf(buf, sizeof buf, "%s %g s: allowed %s", t.name, t.v, t.allowed);
      return buf;
    }
  for (int j = 0; j < 2; ++j)
    if (!(std::abs(c.q0(j)) <= 1e4)) {
      std::snprintf(buf, sizeof buf, "q0 %g rad of joint %d: allowed [-1e4, 1e4] rad", c.q0(j), j);
      return buf;
    }
  if (c.drive_fault_at_s >= 0.0) {
    if (c.drive_fault_joint >= CanPlantConfig::kJoints) {
      std::snprintf(buf, sizeof buf, "drive fault joint %zu: allowed 0..1", c.drive_fault_joint);
      return buf;
    }
    const bool mit = c.protocol == hal::MotorProtocol::mit;
    if (c.drive_fault_code == 0 || (mit && c.drive_fault_code > 0xFF)) {
      std::snprintf(buf, sizeof buf, "drive fault code %" PRIu32 ": allowed %s", c.drive_fault_code,
                    mit ? "1..255 (the MIT error byte)" : "non-zero ODrive axis_error bits");
      return buf;
    }
    if (mit && !c.mit_reply_dlc8) return "drive fault: MIT drives report error codes only in DLC-8 replies (reply dlc8)";
  }
  return {};
}

CanPlant::CanPlant(hal::CanBus& bus, const CanPlantConfig& config)
    : bus_(&bus),
      cfg_(config),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / config.rate_hz))),
      sim_(TwoLinkArm{}, config.q0, core::Vec<2>::Zero()),
      mit_{MitMotorEmulator(mit_config(config, 0)), MitMotorEmulator(mit_config(config, 1))},
      odrive_{OdriveAxisEmulator(odrive_config(config, 0)), OdriveAxisEmulator(odrive_config(config, 1))} {
  if (cfg_.snr_db) noise_.emplace(*cfg_.snr_db, cfg_.seed);
  measure();
}

void CanPlant::measure() noexcept {
  if (noise_) {
    q_meas_ = noise_->apply(sim_.q(), 0);
    qd_meas_ = noise_->apply(sim_.qd(), 1);
  } else {
    q_meas_ = sim_.q();
    qd_meas_ = sim_.qd();
  }
}

MotorState CanPlant::motor_state(std::size_t j) const noexcept {
  const auto i = static_cast<Eigen::Index>(j);
  return MotorState{q_meas_(i), qd_meas_(i), tau_(i)};
}

hal::CanFrame CanPlant::mit_reply(std::size_t j) const noexcept {
  hal::MitReply r;
  r.motor_id = static_cast<std::uint8_t>(cfg_.motor_ids[j]);
  const MotorState s = motor_state(j);
  r.p = s.position - mit_[j].zero_offset();
  r.v = s.velocity;
  r.t = s.torque;
  r.has_status = cfg_.mit_reply_dlc8;
  r.error_code = mit_[j].error_code();
  return hal::mit::encode_reply(cfg_.host_id, r, cfg_.limits, cfg_.mit_reply_dlc8);
}

void CanPlant::send_now(const hal::CanFrame& f) noexcept {
  if (bus_->send(f) == hal::SendStatus::ok) {
    ++stats_.frames_out;
  } else {
    ++stats_.send_failures;
  }
}

void CanPlant::emit(const hal::CanFrame& f, std::int64_t now_ns, bool is_reply) noexcept {
  if (cfg_.stop_after_s >= 0.0 && plant_time_ns_ >= seconds_to_ns(cfg_.stop_after_s)) {
    ++stats_.suppressed;
    return;
  }
  if (is_reply && cfg_.drop_every > 0 && ++reply_count_ % cfg_.drop_every == 0) {
    ++stats_.dropped;
    return;
  }
  if (is_reply) ++stats_.replies;
  if (cfg_.delay_ns > 0 && plant_time_ns_ >= seconds_to_ns(cfg_.delay_from_s)) {
    if (held_count_ == kHeldCapacity) {
      ++stats_.delay_queue_full;
      return;
    }
    held_[(held_head_ + held_count_) % kHeldCapacity] = Held{now_ns + cfg_.delay_ns, f};
    ++held_count_;
    ++stats_.delayed;
    return;
  }
  send_now(f);
}

void CanPlant::flush_held(std::int64_t now_ns) noexcept {
  while (held_count_ > 0 && held_[held_head_].due_ns <= now_ns) {
    send_now(held_[held_head_].frame);
    held_head_ = (held_head_ + 1) % kHeldCapacity;
    --held_count_;
  }
}

void CanPlant::integrate() noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    tau_(i) = cfg_.protocol == hal::MotorProtocol::mit ? mit_[j].torque(motor_state(j)) : odrive_[j].torque();
  }
  sim_.step(tau_, 1.0 / cfg_.rate_hz, 1);
  plant_time_ns_ += period_ns_;
  ++stats_.rounds;
  if (cfg_.protocol == hal::MotorProtocol::mit) {
    for (std::size_t j = 0; j < kJoints; ++j) {
      mit_[j].step();
      if (mit_[j].watchdog_expired() && !watchdog_was_expired_[j]) ++stats_.watchdog_expiries;
      watchdog_was_expired_[j] = mit_[j].watchdog_expired();
    }
  }
  measure();
}

void CanPlant::poll_odrive(std::int64_t at_ns) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    const bool was_error = (odrive_[j].axis_error() & od::kErrorWatchdogTimerExpired) != 0;
    std::array<hal::CanFrame, OdriveAxisEmulator::kMaxFramesOut> out{};
    const std::size_t n = odrive_[j].poll(at_ns, motor_state(j), out);
    if (!was_error && (odrive_[j].axis_error() & od::kErrorWatchdogTimerExpired) != 0) ++stats_.watchdog_expiries;
    for (std::size_t k = 0; k < n; ++k) {
      const bool estimate = od::cmd_of(out[k].id()) == od::kGetEncoderEstimates;
      if (!estimate) ++stats_.heartbeats;
      emit(out[k], at_ns, estimate);
    }
  }
}

void CanPlant::finish_round(std::int64_t now_ns) noexcept {
  integrate();
  pending_.fill(false);
  if (cfg_.protocol == hal::MotorProtocol::mit) {
    for (std::size_t j = 0; j < kJoints; ++j) emit(mit_reply(j), now_ns, true);
  } else {
    // The axes' own clock is plant time: one estimate per round, a heartbeat every 100 ms of it.
    poll_odrive(plant_time_ns_);
  }
}

void CanPlant::handle_mit(const hal::CanFrame& f, std::int64_t now_ns) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!f.is_classic_data() || f.id() != cfg_.motor_ids[j]) continue;
    const bool command = f.raw.len == 8 && hal::mit::special_of(f) == hal::mit::Special::none;
    hal::CanFrame reply;
    if (!mit_[j].on_frame(f, motor_state(j), reply)) {
      ++stats_.frames_ignored;
      return;
    }
    if (command) {
      ++stats_.commands;
      last_torque_rx_ns_ = now_ns;
    }
    if (!cfg_.lockstep || !command) {
      emit(reply, now_ns, true);
      return;
    }
    if (pending_[j]) {
      // The joint's previous command of this round is superseded: answer it now, unintegrated.
      ++stats_.round_overruns;
      emit(mit_reply(j), now_ns, true);
    }
    pending_[j] = true;
    if (std::all_of(pending_.begin(), pending_.end(), [](bool p) { return p; })) finish_round(now_ns);
    return;
  }
  ++stats_.frames_ignored;
}

void CanPlant::handle_odrive(const hal::CanFrame& f, std::int64_t now_ns) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (f.error() || f.extended() || f.fd || od::node_of(f.id()) != cfg_.motor_ids[j]) continue;
    const bool torque = !f.remote() && od::cmd_of(f.id()) == od::kSetInputTorque;
    const std::int64_t axis_now = cfg_.lockstep ? plant_time_ns_ : now_ns;
    const std::uint8_t state_before = odrive_[j].axis_state();
    const std::uint32_t error_before = odrive_[j].axis_error();
    std::array<hal::CanFrame, OdriveAxisEmulator::kMaxFramesOut> out{};
    const std::size_t n = odrive_[j].on_frame(f, axis_now, motor_state(j), out);
    for (std::size_t k = 0; k < n; ++k) emit(out[k], now_ns, false);
    if (cfg_.lockstep && (odrive_[j].axis_state() != state_before || odrive_[j].axis_error() != error_before)) {
      // Plant time stands still between rounds and idle feedback runs on its own timer: without
      // this heartbeat the host would see the new state only up to one idle period later, whichever
      // side of an idle tick its frames fell on, and stream estimates into its wait meanwhile.
      hal::OdriveHeartbeat hb;
      hb.axis_error = odrive_[j].axis_error();
      hb.axis_state = odrive_[j].axis_state();
      ++stats_.heartbeats;
      emit(od::encode_heartbeat(cfg_.motor_ids[j], hb), now_ns, false);
    }
    if (!torque) return;
    ++stats_.commands;
    last_torque_rx_ns_ = now_ns;
    if (!cfg_.lockstep) return;
    if (pending_[j]) ++stats_.round_overruns;
    pending_[j] = true;
    if (std::all_of(pending_.begin(), pending_.end(), [](bool p) { return p; })) finish_round(now_ns);
    return;
  }
  ++stats_.frames_ignored;
}

void CanPlant::handle(const hal::CanFrame& f, std::int64_t now_ns) noexcept {
  ++stats_.frames_in;
  if (cfg_.protocol == hal::MotorProtocol::mit) {
    handle_mit(f, now_ns);
  } else {
    handle_odrive(f, now_ns);
  }
}

void CanPlant::advance_realtime(std::int64_t now_ns) noexcept {
  // Step k covers [t0 + (k-1) T, t0 + k T): a late call catches up step by step.
  while (t0_ns_ + plant_time_ns_ + period_ns_ <= now_ns) {
    integrate();
    if (cfg_.protocol == hal::MotorProtocol::odrive) poll_odrive(t0_ns_ + plant_time_ns_);
    timed_faults(now_ns);
  }
}

void CanPlant::idle_feedback(std::int64_t now_ns) noexcept {
  if (now_ns - last_torque_rx_ns_ < cfg_.idle_quiet_ns || now_ns < next_idle_ns_) return;
  next_idle_ns_ = now_ns + cfg_.idle_period_ns;
  for (std::size_t j = 0; j < kJoints; ++j) {
    hal::OdriveHeartbeat hb;
    hb.axis_error = odrive_[j].axis_error();
    hb.axis_state = odrive_[j].axis_state();
    ++stats_.heartbeats;
    emit(od::encode_heartbeat(cfg_.motor_ids[j], hb), now_ns, false);
    const MotorState s = motor_state(j);
    emit(od::encode_encoder_estimates(cfg_.motor_ids[j], static_cast<float>(s.position / od::kRadPerRev),
                                      static_cast<float>(s.velocity / od::kRadPerRev)),
         now_ns, false);
  }
}

void CanPlant::timed_faults(std::int64_t now_ns) noexcept {
  if (!error_frame_sent_ && cfg_.error_frame_at_s >= 0.0 && plant_time_ns_ >= seconds_to_ns(cfg_.error_frame_at_s)) {
    error_frame_sent_ = true;
    ++stats_.error_frames;
    emit(hal::make_bus_off_error_frame(), now_ns, false);
  }
  if (!drive_fault_raised_ && cfg_.drive_fault_at_s >= 0.0 && plant_time_ns_ >= seconds_to_ns(cfg_.drive_fault_at_s)) {
    drive_fault_raised_ = true;
    ++stats_.drive_faults;
    const std::size_t j = cfg_.drive_fault_joint;
    if (cfg_.protocol == hal::MotorProtocol::mit) {
      mit_[j].set_error_code(static_cast<std::uint8_t>(cfg_.drive_fault_code));
    } else {
      odrive_[j].raise_error(cfg_.drive_fault_code);  // seen by the host with the axis' next heartbeat
    }
  }
}

void CanPlant::service(std::int64_t now_ns) noexcept {
  if (!started_) {
    started_ = true;
    t0_ns_ = now_ns;
    next_idle_ns_ = now_ns;
  }
  std::array<hal::ReceivedFrame, 32> rx{};
  for (int batch = 0; batch < 64; ++batch) {
    const std::size_t n = bus_->receive(rx);
    for (std::size_t k = 0; k < n; ++k) {
      if (!cfg_.lockstep) advance_realtime(rx[k].rx_time_ns > 0 ? std::min(rx[k].rx_time_ns, now_ns) : now_ns);
      handle(rx[k].frame, now_ns);
      if (cfg_.lockstep) timed_faults(now_ns);
    }
    if (n < rx.size()) break;
  }
  if (cfg_.lockstep) {
    if (cfg_.protocol == hal::MotorProtocol::odrive) idle_feedback(now_ns);
  } else {
    advance_realtime(now_ns);
  }
  timed_faults(now_ns);
  flush_held(now_ns);
}

std::int64_t CanPlant::next_deadline_ns(std::int64_t now_ns) const noexcept {
  std::int64_t d = now_ns + 100'000'000;
  if (held_count_ > 0) d = std::min(d, held_[held_head_].due_ns);
  if (!cfg_.lockstep) d = std::min(d, t0_ns_ + plant_time_ns_ + period_ns_);
  if (cfg_.lockstep && cfg_.protocol == hal::MotorProtocol::odrive) {
    d = std::min(d, std::max(next_idle_ns_, last_torque_rx_ns_ + cfg_.idle_quiet_ns));
  }
  return std::max(d, now_ns);
}

std::string CanPlant::summary() const {
  const CanPlantStats& s = stats_;
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "protocol=%s\nlockstep=%d\nplant_time_s=%.6f\nrounds=%" PRIu64 "\nframes_in=%" PRIu64
                "\nframes_ignored=%" PRIu64 "\nframes_out=%" PRIu64 "\nsend_failures=%" PRIu64
                "\ncommands=%" PRIu64 "\nreplies=%" PRIu64 "\nheartbeats=%" PRIu64 "\nround_overruns=%" PRIu64
                "\nfault_dropped=%" PRIu64 "\nfault_delayed=%" PRIu64 "\nfault_suppressed=%" PRIu64
                "\nfault_error_frames=%" PRIu64 "\nfault_drive_faults=%" PRIu64 "\nwatchdog_expiries=%" PRIu64 "\ndelay_queue_full=%" PRIu64
                "\nq=%.9f,%.9f\nqd=%.9f,%.9f\n",
                cfg_.protocol == hal::MotorProtocol::mit ? "mit" : "odrive", cfg_.lockstep ? 1 : 0, time_s(),
                s.rounds, s.frames_in, s.frames_ignored, s.frames_out, s.send_failures, s.commands, s.replies,
                s.heartbeats, s.round_overruns, s.dropped, s.delayed, s.suppressed, s.error_frames,
                s.drive_faults, s.watchdog_expiries, s.delay_queue_full, sim_.q()(0), sim_.q()(1), sim_.qd()(0), sim_.qd()(1));
  return buf;
}

}  // namespace sslbpinn::sim
