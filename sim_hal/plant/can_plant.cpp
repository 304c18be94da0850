// SPDX-License-Identifier: Apache-2.0
// CanPlant: validation, frame handling per bus and joint, lock-step rounds, real-time stepping and
// fault injection.
#include "sslbpinn/sim_hal/can_plant.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::sim {

namespace od = hal::odrive;

namespace {

std::int64_t seconds_to_ns(double s) noexcept { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

MitEmulatorConfig mit_config(const CanPlantConfig& c, std::size_t j) noexcept {
  MitEmulatorConfig m;
  m.motor_id = static_cast<std::uint8_t>(c.joints[j].motor_id);
  m.host_id = c.host_ids[c.joints[j].bus];
  m.limits = c.limits_of(j);
  // One drive control cycle per plant period.
  m.watchdog_cycles = static_cast<std::uint32_t>(std::llround(c.watchdog_ms * 1e-3 * c.rate_hz));
  m.reply_dlc8 = c.mit_reply_dlc8;
  return m;
}

OdriveEmulatorConfig odrive_config(const CanPlantConfig& c, std::size_t j) noexcept {
  OdriveEmulatorConfig o;
  o.node_id = c.joints[j].motor_id;
  o.encoder_period_ns = static_cast<std::int64_t>(std::llround(1e9 / c.rate_hz));
  o.watchdog_timeout_ns = static_cast<std::int64_t>(c.watchdog_ms) * 1'000'000;
  o.torque_max = c.limits_of(j).t_max;
  return o;
}

// Both emulators of every joint slot exist (the unused ones idle), so the tables stay fixed arrays.
template <std::size_t... I>
std::array<MitMotorEmulator, sizeof...(I)> make_mits(const CanPlantConfig& c, std::index_sequence<I...> /*slots*/) {
  return {MitMotorEmulator(mit_config(c, I))...};
}
template <std::size_t... I>
std::array<OdriveAxisEmulator, sizeof...(I)> make_odrives(const CanPlantConfig& c,
                                                          std::index_sequence<I...> /*slots*/) {
  return {OdriveAxisEmulator(odrive_config(c, I))...};
}

std::unique_ptr<ArmSimulation> make_simulation(const CanPlantConfig& c) {
  std::array<double, CanPlantConfig::kMaxJoints> q0{};
  for (std::size_t j = 0; j < c.joint_count && j < q0.size(); ++j) q0[j] = c.joints[j].q0;
  return make_arm_simulation(c.model, std::span<const double>(q0.data(), std::min(c.joint_count, q0.size())),
                             c.snr_db, c.seed);
}

const char* protocol_name(hal::MotorProtocol p) noexcept { return p == hal::MotorProtocol::mit ? "mit" : "odrive"; }

// The CAN IDs of an ODrive node are node << 5 | cmd: an MIT id (or host id) m on the same bus
// collides with node m >> 5.
constexpr std::uint32_t odrive_node_of_id(std::uint32_t id) noexcept { return id >> 5; }

}  // namespace

std::string validate(const CanPlantConfig& c) {
  char buf[240];
  if (!(c.rate_hz >= 1.0 && c.rate_hz <= 10000.0)) {
    std::snprintf(buf, sizeof buf, "rate %g Hz: allowed 1..10000", c.rate_hz);
    return buf;
  }
  if (std::fmod(1e9, c.rate_hz) != 0.0) {
    std::snprintf(buf, sizeof buf, "rate %g Hz: the period must be a whole number of nanoseconds", c.rate_hz);
    return buf;
  }
  if (c.joint_count < 1 || c.joint_count > CanPlantConfig::kMaxJoints) {
    std::snprintf(buf, sizeof buf, "joint count %zu: allowed 1..%zu", c.joint_count, CanPlantConfig::kMaxJoints);
    return buf;
  }
  if (c.bus_count < 1 || c.bus_count > CanPlantConfig::kMaxBuses) {
    std::snprintf(buf, sizeof buf, "bus count %zu: allowed 1..%zu", c.bus_count, CanPlantConfig::kMaxBuses);
    return buf;
  }
  if (std::string e = validate(c.model); !e.empty()) return "model: " + e;
  if (static_cast<std::size_t>(c.model.joints()) != c.joint_count) {
    std::snprintf(buf, sizeof buf, "model: %d joints (%s) for joint count %zu: allowed the same number",
                  c.model.joints(), c.model.kind == ArmModelKind::two_link ? "the two-link arm" : "planar links",
                  c.joint_count);
    return buf;
  }
  for (std::size_t b = 0; b < c.bus_count; ++b)
    if (c.host_ids[b] > CAN_SFF_MASK) {
      std::snprintf(buf, sizeof buf, "host id 0x%" PRIX32 " of bus %zu: allowed 0..0x7FF",
                    static_cast<std::uint32_t>(c.host_ids[b]), b);
      return buf;
    }
  if (std::string e = hal::validate_mit_limits(c.limits); !e.empty()) return "limits: " + e;
  const std::size_t n = c.joint_count;
  for (std::size_t j = 0; j < n; ++j) {
    const CanPlantJoint& jt = c.joints[j];
    if (jt.bus >= c.bus_count) {
      std::snprintf(buf, sizeof buf, "bus %zu of joint %zu: allowed 0..%zu (bus count %zu)", jt.bus, j,
                    c.bus_count - 1, c.bus_count);
      return buf;
    }
    const std::uint32_t id = jt.motor_id;
    const auto host = static_cast<std::uint32_t>(c.host_ids[jt.bus]);
    if (c.protocol_of(j) == hal::MotorProtocol::mit && (id < 1 || id > 255 || id == host)) {
      std::snprintf(buf, sizeof buf, "motor id %" PRIu32 " of joint %zu: allowed 1..255 and != host id %" PRIu32,
                    id, j, host);
      return buf;
    }
    if (c.protocol_of(j) == hal::MotorProtocol::odrive && id > od::kMaxNodeId) {
      std::snprintf(buf, sizeof buf, "node id %" PRIu32 " of joint %zu: allowed 0..63", id, j);
      return buf;
    }
    if (jt.limits) {
      if (std::string e = hal::validate_mit_limits(*jt.limits); !e.empty()) {
        std::snprintf(buf, sizeof buf, "limits of joint %zu: ", j);
        return buf + e;
      }
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    const CanPlantJoint& a = c.joints[j];
    for (std::size_t k = j + 1; k < n; ++k) {
      const CanPlantJoint& b = c.joints[k];
      if (a.bus != b.bus) continue;
      const hal::MotorProtocol pa = c.protocol_of(j), pb = c.protocol_of(k);
      if (pa == pb && a.motor_id == b.motor_id) {
        std::snprintf(buf, sizeof buf, "motor id %" PRIu32 " of joints %zu and %zu on bus %zu: allowed once per bus",
                      a.motor_id, j, k, a.bus);
        return buf;
      }
      if (pa == pb) continue;
      const std::size_t mit = pa == hal::MotorProtocol::mit ? j : k, odrive = mit == j ? k : j;
      const std::uint32_t node = c.joints[odrive].motor_id;
      if (odrive_node_of_id(c.joints[mit].motor_id) == node) {
        std::snprintf(buf, sizeof buf,
                      "motor id %" PRIu32 " of joint %zu (MIT) on bus %zu: allowed outside %" PRIu32 "..%" PRIu32
                      ", the CAN IDs of node %" PRIu32 " of joint %zu (ODrive)",
                      c.joints[mit].motor_id, mit, a.bus, node << 5, (node << 5) | 31U, node, odrive);
        return buf;
      }
      const auto host = static_cast<std::uint32_t>(c.host_ids[a.bus]);
      if (odrive_node_of_id(host) == node) {
        std::snprintf(buf, sizeof buf,
                      "host id %" PRIu32 " of bus %zu (MIT replies): allowed outside %" PRIu32 "..%" PRIu32
                      ", the CAN IDs of node %" PRIu32 " of joint %zu (ODrive)",
                      host, a.bus, node << 5, (node << 5) | 31U, node, odrive);
        return buf;
      }
    }
  }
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
  if (c.error_frame_at_s >= 0.0 && c.error_frame_bus >= c.bus_count) {
    std::snprintf(buf, sizeof buf, "error frame bus %zu: allowed 0..%zu (bus count %zu)", c.error_frame_bus,
                  c.bus_count - 1, c.bus_count);
    return buf;
  }
  for (std::size_t j = 0; j < n; ++j)
    if (!(std::abs(c.joints[j].q0) <= 1e4)) {
      std::snprintf(buf, sizeof buf, "q0 %g rad of joint %zu: allowed [-1e4, 1e4] rad", c.joints[j].q0, j);
      return buf;
    }
  if (c.drive_fault_at_s >= 0.0) {
    if (c.drive_fault_joint >= n) {
      std::snprintf(buf, sizeof buf, "drive fault joint %zu: allowed 0..%zu", c.drive_fault_joint, n - 1);
      return buf;
    }
    const bool mit = c.protocol_of(c.drive_fault_joint) == hal::MotorProtocol::mit;
    if (c.drive_fault_code == 0 || (mit && c.drive_fault_code > 0xFF)) {
      std::snprintf(buf, sizeof buf, "drive fault code %" PRIu32 ": allowed %s", c.drive_fault_code,
                    mit ? "1..255 (the MIT error byte)" : "non-zero ODrive axis_error bits");
      return buf;
    }
    if (mit && !c.mit_reply_dlc8) return "drive fault: MIT drives report error codes only in DLC-8 replies (reply dlc8)";
  }
  return {};
}

CanPlant::CanPlant(std::span<hal::CanBus* const> buses, const CanPlantConfig& config)
    : cfg_(config),
      n_(config.joint_count),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / config.rate_hz))),
      sim_(make_simulation(config)),
      mit_(make_mits(config, std::make_index_sequence<kMaxJoints>{})),
      odrive_(make_odrives(config, std::make_index_sequence<kMaxJoints>{})) {
  if (buses.size() != cfg_.bus_count || std::find(buses.begin(), buses.end(), nullptr) != buses.end()) {
    throw std::invalid_argument("CanPlant: " + std::to_string(buses.size()) + " buses for bus count " +
                                std::to_string(cfg_.bus_count) + "; allowed: one non-null bus per bus index");
  }
  std::copy(buses.begin(), buses.end(), buses_.begin());
  for (std::size_t j = 0; j < n_; ++j) any_odrive_ = any_odrive_ || !is_mit(j);
  sim_->measure({q_meas_.data(), n_}, {qd_meas_.data(), n_});
}

CanPlant::CanPlant(hal::CanBus& bus, const CanPlantConfig& config)
    : CanPlant(std::array<hal::CanBus*, 1>{&bus}, config) {}

MotorState CanPlant::motor_state(std::size_t j) const noexcept { return MotorState{q_meas_[j], qd_meas_[j], tau_[j]}; }

hal::CanFrame CanPlant::mit_reply(std::size_t j) const noexcept {
  hal::MitReply r;
  r.motor_id = static_cast<std::uint8_t>(cfg_.joints[j].motor_id);
  const MotorState s = motor_state(j);
  r.p = s.position - mit_[j].zero_offset();
  r.v = s.velocity;
  r.t = s.torque;
  r.has_status = cfg_.mit_reply_dlc8;
  r.error_code = mit_[j].error_code();
  return hal::mit::encode_reply(cfg_.host_ids[cfg_.joints[j].bus], r, cfg_.limits_of(j), cfg_.mit_reply_dlc8);
}

void CanPlant::send_now(const hal::CanFrame& f, std::size_t bus) noexcept {
  if (buses_[bus]->send(f) == hal::SendStatus::ok) {
    ++stats_.frames_out;
    ++stats_.bus[bus].frames_out;
  } else {
    ++stats_.send_failures;
    ++stats_.bus[bus].send_failures;
  }
}

void CanPlant::emit(const hal::CanFrame& f, std::size_t bus, std::int64_t now_ns, bool is_reply) noexcept {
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
    held_[(held_head_ + held_count_) % kHeldCapacity] = Held{now_ns + cfg_.delay_ns, bus, f};
    ++held_count_;
    ++stats_.delayed;
    return;
  }
  send_now(f, bus);
}

void CanPlant::flush_held(std::int64_t now_ns) noexcept {
  // One delay for every frame: the queue is in due order across the buses.
  while (held_count_ > 0 && held_[held_head_].due_ns <= now_ns) {
    send_now(held_[held_head_].frame, held_[held_head_].bus);
    held_head_ = (held_head_ + 1) % kHeldCapacity;
    --held_count_;
  }
}

void CanPlant::integrate() noexcept {
  for (std::size_t j = 0; j < n_; ++j) tau_[j] = is_mit(j) ? mit_[j].torque(motor_state(j)) : odrive_[j].torque();
  sim_->step({tau_.data(), n_}, 1.0 / cfg_.rate_hz);
  plant_time_ns_ += period_ns_;
  ++stats_.rounds;
  for (std::size_t j = 0; j < n_; ++j) {
    if (!is_mit(j)) continue;
    mit_[j].step();
    if (mit_[j].watchdog_expired() && !watchdog_was_expired_[j]) ++stats_.watchdog_expiries;
    watchdog_was_expired_[j] = mit_[j].watchdog_expired();
  }
  sim_->measure({q_meas_.data(), n_}, {qd_meas_.data(), n_});
}

void CanPlant::poll_odrive(std::size_t j, std::int64_t at_ns) noexcept {
  const bool was_error = (odrive_[j].axis_error() & od::kErrorWatchdogTimerExpired) != 0;
  std::array<hal::CanFrame, OdriveAxisEmulator::kMaxFramesOut> out{};
  const std::size_t n = odrive_[j].poll(at_ns, motor_state(j), out);
  if (!was_error && (odrive_[j].axis_error() & od::kErrorWatchdogTimerExpired) != 0) ++stats_.watchdog_expiries;
  for (std::size_t k = 0; k < n; ++k) {
    const bool estimate = od::cmd_of(out[k].id()) == od::kGetEncoderEstimates;
    if (!estimate) ++stats_.heartbeats;
    emit(out[k], cfg_.joints[j].bus, at_ns, estimate);
  }
}

void CanPlant::finish_round(std::int64_t now_ns) noexcept {
  integrate();
  pending_.fill(false);
  for (std::size_t j = 0; j < n_; ++j) {
    if (is_mit(j)) {
      emit(mit_reply(j), cfg_.joints[j].bus, now_ns, true);
    } else {
      // The axes' own clock is plant time: one estimate per round, a heartbeat every 100 ms of it.
      poll_odrive(j, plant_time_ns_);
    }
  }
}

void CanPlant::command_arrived(std::size_t j, std::int64_t now_ns) noexcept {
  pending_[j] = true;
  if (std::all_of(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n_), [](bool p) { return p; }))
    finish_round(now_ns);
}

void CanPlant::handle_mit(std::size_t j, const hal::CanFrame& f, std::int64_t now_ns) noexcept {
  const std::size_t bus = cfg_.joints[j].bus;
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
    emit(reply, bus, now_ns, true);
    return;
  }
  if (pending_[j]) {
    // The joint's previous command of this round is superseded: answer it now, unintegrated.
    ++stats_.round_overruns;
    emit(mit_reply(j), bus, now_ns, true);
  }
  command_arrived(j, now_ns);
}

void CanPlant::handle_odrive(std::size_t j, const hal::CanFrame& f, std::int64_t now_ns) noexcept {
  const std::size_t bus = cfg_.joints[j].bus;
  const bool torque = !f.remote() && od::cmd_of(f.id()) == od::kSetInputTorque;
  const std::int64_t axis_now = cfg_.lockstep ? plant_time_ns_ : now_ns;
  const std::uint8_t state_before = odrive_[j].axis_state();
  const std::uint32_t error_before = odrive_[j].axis_error();
  std::array<hal::CanFrame, OdriveAxisEmulator::kMaxFramesOut> out{};
  const std::size_t n = odrive_[j].on_frame(f, axis_now, motor_state(j), out);
  for (std::size_t k = 0; k < n; ++k) emit(out[k], bus, now_ns, false);
  if (cfg_.lockstep && (odrive_[j].axis_state() != state_before || odrive_[j].axis_error() != error_before)) {
    // Plant time stands still between rounds and idle feedback runs on its own timer: without
    // this heartbeat the host would see the new state only up to one idle period later, whichever
    // side of an idle tick its frames fell on, and stream estimates into its wait meanwhile.
    hal::OdriveHeartbeat hb;
    hb.axis_error = odrive_[j].axis_error();
    hb.axis_state = odrive_[j].axis_state();
    ++stats_.heartbeats;
    emit(od::encode_heartbeat(cfg_.joints[j].motor_id, hb), bus, now_ns, false);
  }
  if (!torque) return;
  ++stats_.commands;
  last_torque_rx_ns_ = now_ns;
  if (!cfg_.lockstep) return;
  if (pending_[j]) ++stats_.round_overruns;
  command_arrived(j, now_ns);
}

void CanPlant::handle(const hal::CanFrame& f, std::size_t bus, std::int64_t now_ns) noexcept {
  ++stats_.frames_in;
  ++stats_.bus[bus].frames_in;
  // validate() keeps the MIT ids and the ODrive nodes' ID ranges of one bus apart: one joint matches at most.
  for (std::size_t j = 0; j < n_; ++j) {
    if (cfg_.joints[j].bus != bus) continue;
    const std::uint32_t id = cfg_.joints[j].motor_id;
    if (is_mit(j)) {
      if (f.is_classic_data() && f.id() == id) return handle_mit(j, f, now_ns);
    } else if (!f.error() && !f.extended() && !f.fd && od::node_of(f.id()) == id) {
      return handle_odrive(j, f, now_ns);
    }
  }
  ++stats_.frames_ignored;
}

void CanPlant::advance_realtime(std::int64_t now_ns) noexcept {
  // Step k covers [t0 + (k-1) T, t0 + k T): a late call catches up step by step.
  while (t0_ns_ + plant_time_ns_ + period_ns_ <= now_ns) {
    integrate();
    for (std::size_t j = 0; j < n_; ++j)
      if (!is_mit(j)) poll_odrive(j, t0_ns_ + plant_time_ns_);
    timed_faults(now_ns);
  }
}

void CanPlant::idle_feedback(std::int64_t now_ns) noexcept {
  if (now_ns - last_torque_rx_ns_ < cfg_.idle_quiet_ns || now_ns < next_idle_ns_) return;
  next_idle_ns_ = now_ns + cfg_.idle_period_ns;
  for (std::size_t j = 0; j < n_; ++j) {
    if (is_mit(j)) continue;
    const std::uint32_t id = cfg_.joints[j].motor_id;
    const std::size_t bus = cfg_.joints[j].bus;
    hal::OdriveHeartbeat hb;
    hb.axis_error = odrive_[j].axis_error();
    hb.axis_state = odrive_[j].axis_state();
    ++stats_.heartbeats;
    emit(od::encode_heartbeat(id, hb), bus, now_ns, false);
    const MotorState s = motor_state(j);
    emit(od::encode_encoder_estimates(id, static_cast<float>(s.position / od::kRadPerRev),
                                      static_cast<float>(s.velocity / od::kRadPerRev)),
         bus, now_ns, false);
  }
}

void CanPlant::timed_faults(std::int64_t now_ns) noexcept {
  if (!error_frame_sent_ && cfg_.error_frame_at_s >= 0.0 && plant_time_ns_ >= seconds_to_ns(cfg_.error_frame_at_s)) {
    error_frame_sent_ = true;
    ++stats_.error_frames;
    emit(hal::make_bus_off_error_frame(), cfg_.error_frame_bus, now_ns, false);
  }
  if (!drive_fault_raised_ && cfg_.drive_fault_at_s >= 0.0 && plant_time_ns_ >= seconds_to_ns(cfg_.drive_fault_at_s)) {
    drive_fault_raised_ = true;
    ++stats_.drive_faults;
    const std::size_t j = cfg_.drive_fault_joint;
    if (is_mit(j)) {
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
  // The buses' frames in the order they were received (their stamps), not bus by bus: a host
  // that sends a round on each bus must not find its next round on one bus taken before this round
  // on another (a lock-step round would see a joint's command twice).
  std::array<std::array<hal::ReceivedFrame, 32>, CanPlantConfig::kMaxBuses> rx{};
  std::array<std::size_t, CanPlantConfig::kMaxBuses> count{}, next{};
  for (int batch = 0; batch < 64; ++batch) {
    std::size_t total = 0;
    for (std::size_t b = 0; b < cfg_.bus_count; ++b) {
      count[b] = buses_[b]->receive(rx[b]);
      next[b] = 0;
      total += count[b];
    }
    if (total == 0) break;
    for (std::size_t k = 0; k < total; ++k) {
      std::size_t b = CanPlantConfig::kMaxBuses;
      for (std::size_t c = 0; c < cfg_.bus_count; ++c)
        if (next[c] < count[c] && (b == CanPlantConfig::kMaxBuses || rx[c][next[c]].rx_time_ns < rx[b][next[b]].rx_time_ns)) b = c;
      const hal::ReceivedFrame& f = rx[b][next[b]++];
      if (!cfg_.lockstep) advance_realtime(f.rx_time_ns > 0 ? std::min(f.rx_time_ns, now_ns) : now_ns);
      handle(f.frame, b, now_ns);
      if (cfg_.lockstep) timed_faults(now_ns);
    }
  }
  if (cfg_.lockstep) {
    if (any_odrive_) idle_feedback(now_ns);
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
  if (cfg_.lockstep && any_odrive_) d = std::min(d, std::max(next_idle_ns_, last_torque_rx_ns_ + cfg_.idle_quiet_ns));
  return std::max(d, now_ns);
}

std::string CanPlant::summary() const {
  const CanPlantStats& s = stats_;
  std::string out;
  char buf[64];
  const auto line = [&](const char* key, std::uint64_t v) {
    std::snprintf(buf, sizeof buf, "=%" PRIu64 "\n", v);
    out.append(key).append(buf);
  };
  const auto values = [&](const char* key, std::span<const double> v) {
    out.append(key).append("=");
    for (std::size_t j = 0; j < v.size(); ++j) {
      std::snprintf(buf, sizeof buf, j == 0 ? "%.9f" : ",%.9f", v[j]);
      out.append(buf);
    }
    out.append("\n");
  };
  bool mixed = false;
  for (std::size_t j = 1; j < n_; ++j) mixed = mixed || cfg_.protocol_of(j) != cfg_.protocol_of(0);
  out.append("protocol=").append(mixed ? "mixed" : protocol_name(cfg_.protocol_of(0))).append("\njoints=");
  for (std::size_t j = 0; j < n_; ++j) {
    std::snprintf(buf, sizeof buf, "%s%s:%zu:%" PRIu32, j == 0 ? "" : ",", protocol_name(cfg_.protocol_of(j)),
                  cfg_.joints[j].bus, cfg_.joints[j].motor_id);
    out.append(buf);
  }
  std::snprintf(buf, sizeof buf, "\nlockstep=%d\nplant_time_s=%.6f\n", cfg_.lockstep ? 1 : 0, time_s());
  out.append(buf);
  line("rounds", s.rounds);
  line("frames_in", s.frames_in);
  line("frames_ignored", s.frames_ignored);
  line("frames_out", s.frames_out);
  line("send_failures", s.send_failures);
  line("commands", s.commands);
  line("replies", s.replies);
  line("heartbeats", s.heartbeats);
  line("round_overruns", s.round_overruns);
  line("fault_dropped", s.dropped);
  line("fault_delayed", s.delayed);
  line("fault_suppressed", s.suppressed);
  line("fault_error_frames", s.error_frames);
  line("fault_drive_faults", s.drive_faults);
  line("watchdog_expiries", s.watchdog_expiries);
  line("delay_queue_full", s.delay_queue_full);
  for (std::size_t b = 0; b < cfg_.bus_count; ++b) {
    const std::string p = "bus" + std::to_string(b) + "_";
    line((p + "frames_in").c_str(), s.bus[b].frames_in);
    line((p + "frames_out").c_str(), s.bus[b].frames_out);
    line((p + "send_failures").c_str(), s.bus[b].send_failures);
  }
  values("q", q());
  values("qd", qd());
  return out;
}

}  // namespace sslbpinn::sim
