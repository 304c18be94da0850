// SPDX-License-Identifier: Apache-2.0
// CanArm: an arm's drive groups on several buses behind one JointActuators, with one deadline per read.
#include "sslbpinn/hal/can_arm.hpp"

#include <poll.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "arm_layout.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_drives.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/odrive_drives.hpp"

namespace sslbpinn::hal {

namespace detail {

ArmLayout arm_layout(const CanArmConfig& c) noexcept {
  ArmLayout out;
  for (std::size_t j = 0; j < std::min(c.joint_count, kMaxJoints); ++j) {
    const CanArmJoint& joint = c.joints[j];
    if (joint.bus >= c.bus_count) continue;
    std::size_t g = 0;
    while (g < out.count && (out.groups[g].bus != joint.bus || out.groups[g].protocol != joint.protocol)) ++g;
    if (g == out.count) {
      out.groups[g].bus = joint.bus;
      out.groups[g].protocol = joint.protocol;
      ++out.count;
    }
    GroupLayout& group = out.groups[g];
    group.joints[group.count++] = j;
  }
  return out;
}

DriveGroupConfig group_config(const CanArmConfig& c, const GroupLayout& g) noexcept {
  DriveGroupConfig out;
  out.joint_count = g.count;
  for (std::size_t l = 0; l < g.count; ++l) {
    const CanArmJoint& joint = c.joints[g.joints[l]];
    out.joints[l] = joint.mapping;
    out.arm_index[l] = g.joints[l];
    out.names[l] = joint.name;
  }
  out.mit_host_id = c.buses[g.bus].mit_host_id;
  out.max_consecutive_tx_drops = c.max_consecutive_tx_drops;
  if (c.bus_count > 1) out.bus_name = c.buses[g.bus].name;
  return out;
}

}  // namespace detail

namespace {

constexpr std::int64_t kSliceNs = 100'000;  // longest wait on one bus of several without file descriptors
constexpr JointFeedback kNoFeedback{};

std::uint32_t bit(std::size_t i) noexcept { return 1U << i; }

// The configuration with every unnamed joint "joint <i>" and every unnamed bus "<i>".
CanArmConfig with_names(const CanArmConfig& config) noexcept {
  CanArmConfig c = config;
  for (std::size_t i = 0; i < kMaxJoints; ++i) c.joints[i].name = joint_name_or_default(c.joints[i].name, i);
  for (std::size_t i = 0; i < kMaxBuses; ++i) {
    if (c.buses[i].name[0] == '\0') std::snprintf(c.buses[i].name.data(), c.buses[i].name.size(), "%zu", i);
  }
  return c;
}

std::string joint_text(const CanArmConfig& c, std::size_t j) {
  return concat({"joints[", std::to_string(j), "] (", c.joints[j].name.data(), ")"});
}

std::string bus_text(const CanArmConfig& c, std::size_t b) {
  return concat({"buses[", std::to_string(b), "] (", c.buses[b].name.data(), ")"});
}

// "32..63, the CAN IDs of ODrive node 1 (joints[2] (elbow))"
std::string node_ids_text(const CanArmConfig& c, std::size_t odrive_joint) {
  const std::uint32_t node = c.joints[odrive_joint].mapping.motor_id;
  const canid_t lo = odrive::make_id(node, 0);
  return concat({std::to_string(lo), "..", std::to_string(lo + 31), ", the CAN IDs of ODrive node ", std::to_string(node),
                 " (", joint_text(c, odrive_joint), ")"});
}

bool in_node_ids(canid_t id, std::uint32_t node) noexcept { return odrive::node_of(id) == node && id <= CAN_SFF_MASK; }

// The status that matters most for the loop: a bus gone, then a failed wait, then a drive fault,
// then a missing reply; the lower joint among equals.
int rank(const ActuatorStatus& s) noexcept {
  switch (s.error) {
    case ActuatorError::bus_off: return 4;
    case ActuatorError::bus_error: return 3;
    case ActuatorError::drive_fault: return 2;
    case ActuatorError::no_reply: return 1;
    default: return s.ok() ? 0 : 1;
  }
}

bool worse(const ActuatorStatus& s, const ActuatorStatus& than) noexcept {
  if (rank(s) != rank(than)) return rank(s) > rank(than);
  return s.joint >= 0 && (than.joint < 0 || s.joint < than.joint);
}

bool stops_writes(const ActuatorStatus& s) noexcept {
  return s.error == ActuatorError::tx_queue_stuck || s.error == ActuatorError::bus_off;
}

void add(ActuatorCounters& to, const ActuatorCounters& c) noexcept {
  // Every field, so a counter added to ActuatorCounters must be added here too.
  static_assert(sizeof(ActuatorCounters) == 16 * sizeof(std::uint64_t));
  to.writes += c.writes;
  to.reads += c.reads;
  to.commands_sent += c.commands_sent;
  to.tx_queue_full += c.tx_queue_full;
  to.tx_errors += c.tx_errors;
  to.replies += c.replies;
  to.missing_replies += c.missing_replies;
  to.duplicate_replies += c.duplicate_replies;
  to.late_replies += c.late_replies;
  to.wrong_id += c.wrong_id;
  to.unknown_motor += c.unknown_motor;
  to.malformed += c.malformed;
  to.out_of_range += c.out_of_range;
  to.command_clamped += c.command_clamped;
  to.command_not_finite += c.command_not_finite;
  to.drive_faults += c.drive_faults;
}

}  // namespace

std::string CanArm::validate(const CanArmConfig& config) {
  const CanArmConfig c = with_names(config);
  if (c.joint_count < 1 || c.joint_count > kMaxJoints) {
    return concat({"joint_count = ", std::to_string(c.joint_count), ": must be 1..", std::to_string(kMaxJoints)});
  }
  if (c.bus_count < 1 || c.bus_count > kMaxBuses) {
    return concat({"bus_count = ", std::to_string(c.bus_count), ": must be 1..", std::to_string(kMaxBuses)});
  }
  for (std::size_t b = 0; b < c.bus_count; ++b) {
    const BusName& name = c.buses[b].name;
    if (std::string e = validate_bus_name(name, concat({"buses[", std::to_string(b), "]"})); !e.empty()) return e;
    for (std::size_t k = 0; k < b; ++k) {
      if (std::strcmp(c.buses[k].name.data(), name.data()) == 0) {
        return concat({bus_text(c, b), ".name = ", name.data(), ": already the name of buses[", std::to_string(k),
                       "] (it prefixes the bus's counters)"});
      }
    }
    if (c.buses[b].mit_host_id > CAN_SFF_MASK) {
      return concat({bus_text(c, b), ".mit_host_id = ", std::to_string(c.buses[b].mit_host_id),
                     ": must be a standard ID 0..2047"});
    }
  }
  for (std::size_t j = 0; j < c.joint_count; ++j) {
    const CanArmJoint& joint = c.joints[j];
    if (std::string e = validate_joint_name(joint.name, concat({"joints[", std::to_string(j), "]"})); !e.empty()) {
      return e;
    }
    const std::string named = joint_text(c, j);
    if (joint.bus >= c.bus_count) {
      return concat({named, ".bus = ", std::to_string(joint.bus), ": must be 0..", std::to_string(c.bus_count - 1),
                     " (bus_count = ", std::to_string(c.bus_count), ")"});
    }
    const canid_t host = c.buses[joint.bus].mit_host_id;
    if (std::string e = validate_joint_mapping(joint.mapping, joint.protocol, host, named); !e.empty()) return e;
    const std::string on_bus = concat({" on bus ", std::to_string(joint.bus), " (", c.buses[joint.bus].name.data(), ")"});
    const std::string id = std::to_string(joint.mapping.motor_id);
    for (std::size_t k = 0; k < j; ++k) {
      const CanArmJoint& other = c.joints[k];
      if (other.bus != joint.bus) continue;
      if (other.protocol == joint.protocol) {
        if (other.mapping.motor_id == joint.mapping.motor_id) {
          return concat({named, ".motor_id = ", id, ": already used by ", joint_text(c, k), on_bus});
        }
        continue;
      }
      // An ODrive node owns the 32 identifiers node << 5 | cmd: an MIT motor there would read the
      // axis's frames as commands, and the axis the motor's.
      if (joint.protocol == MotorProtocol::mit && in_node_ids(joint.mapping.motor_id, other.mapping.motor_id)) {
        return concat({named, ".motor_id = ", id, on_bus, ": must be outside ", node_ids_text(c, k)});
      }
      if (joint.protocol == MotorProtocol::odrive && in_node_ids(other.mapping.motor_id, joint.mapping.motor_id)) {
        return concat({named, ".motor_id = ", id, on_bus, ": ODrive node ", id,
                       " would use the CAN IDs of MIT motor id ", std::to_string(other.mapping.motor_id), " (",
                       joint_text(c, k), "): the node's 32 IDs must not include it"});
      }
    }
  }
  for (std::size_t b = 0; b < c.bus_count; ++b) {
    bool used = false, mit = false;
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      used = used || c.joints[j].bus == b;
      mit = mit || (c.joints[j].bus == b && c.joints[j].protocol == MotorProtocol::mit);
    }
    if (!used) return concat({bus_text(c, b), ": no joint is on it (its receive filter would accept every frame)"});
    if (!mit) continue;
    const canid_t host = c.buses[b].mit_host_id;
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      const CanArmJoint& joint = c.joints[j];
      if (joint.bus == b && joint.protocol == MotorProtocol::odrive && in_node_ids(host, joint.mapping.motor_id)) {
        return concat({bus_text(c, b), ".mit_host_id = ", std::to_string(host), ": must be outside ",
                       node_ids_text(c, j)});
      }
    }
  }
  return {};
}

std::size_t CanArm::expected_reply_ids(const CanArmConfig& config, std::size_t bus, std::span<canid_t> out) noexcept {
  const detail::ArmLayout layout = detail::arm_layout(config);
  std::size_t n = 0;
  // MIT first: one host ID, whatever the order of the groups.
  for (const MotorProtocol p : {MotorProtocol::mit, MotorProtocol::odrive}) {
    for (std::size_t g = 0; g < layout.count; ++g) {
      const detail::GroupLayout& group = layout.groups[g];
      if (group.bus != bus || group.protocol != p) continue;
      const DriveGroupConfig gc = detail::group_config(config, group);
      const std::span<canid_t> rest = out.subspan(std::min(n, out.size()));
      n += p == MotorProtocol::mit ? MitDrives::expected_reply_ids(gc, rest) : OdriveDrives::expected_reply_ids(gc, rest);
    }
  }
  return n;
}

CanArm::CanArm(std::span<CanBus* const> buses, const CanArmConfig& config) noexcept : config_(with_names(config)) {
  poll_fds_ = config_.bus_count > 1;
  for (std::size_t b = 0; b < config_.bus_count; ++b) {
    buses_[b] = buses[b];
    fds_[b] = buses[b]->native_handle();
    poll_fds_ = poll_fds_ && fds_[b] >= 0;
  }
}

Result<CanArm> CanArm::create(std::span<CanBus* const> buses, const CanArmConfig& config) {
  if (std::string e = validate(config); !e.empty()) return Error{std::move(e), 0};
  if (buses.size() != config.bus_count) {
    return Error{concat({"buses: ", std::to_string(buses.size()), " given, the configuration has bus_count = ",
                         std::to_string(config.bus_count)}),
                 0};
  }
  for (std::size_t b = 0; b < buses.size(); ++b) {
    if (buses[b] == nullptr) return Error{concat({bus_text(with_names(config), b), ": no bus given (null)"}), 0};
  }
  CanArm arm(buses, config);
  const detail::ArmLayout layout = detail::arm_layout(arm.config_);
  for (std::size_t g = 0; g < layout.count; ++g) {
    const detail::GroupLayout& group = layout.groups[g];
    const DriveGroupConfig gc = detail::group_config(arm.config_, group);
    CanBus& bus = *buses[group.bus];
    if (group.protocol == MotorProtocol::mit) {
      Result<MitDrives> r = MitDrives::create(bus, gc);
      if (!r) return r.error();
      arm.groups_.push_back(std::make_unique<MitDrives>(std::move(r).value()));
    } else {
      Result<OdriveDrives> r = OdriveDrives::create(bus, gc);
      if (!r) return r.error();
      arm.groups_.push_back(std::make_unique<OdriveDrives>(std::move(r).value()));
    }
    arm.group_bus_[g] = group.bus;
    for (std::size_t l = 0; l < group.count; ++l) arm.places_[group.joints[l]] = {g, l};
    for (std::size_t k = 0; k < g; ++k) {
      if (arm.group_bus_[k] == group.bus) arm.groups_[k]->share_bus(*arm.groups_[g]);
    }
  }
  return arm;
}

bool CanArm::enabled() const noexcept {
  return std::all_of(groups_.begin(), groups_.end(), [](const auto& g) { return g->enabled(); });
}

const JointFeedback& CanArm::feedback(std::size_t joint) const noexcept {
  if (joint >= config_.joint_count) return kNoFeedback;
  const JointPlace p = places_[joint];
  return groups_[p.group]->feedback(p.local);
}

BusState CanArm::bus_state() const noexcept {
  BusState worst = BusState::error_active;
  for (std::size_t b = 0; b < config_.bus_count; ++b) worst = std::max(worst, buses_[b]->state());
  return worst;
}

std::uint32_t CanArm::stale_mask() const noexcept {
  std::uint32_t mask = 0;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if ((groups_[places_[j].group]->stale_mask() & bit(places_[j].local)) != 0) mask |= bit(j);
  }
  return mask;
}

std::uint32_t CanArm::saturated_mask() const noexcept {
  std::uint32_t mask = 0;
  for (std::size_t j = 0; j < config_.joint_count; ++j) {
    if (feedback(j).saturated) mask |= bit(j);
  }
  return mask;
}

void CanArm::sum_counters() noexcept {
  counters_ = {};
  for (const auto& g : groups_) add(counters_, g->counters());
}

ActuatorStatus CanArm::command_torque(std::span<const double> tau) noexcept {
  if (tau.size() != config_.joint_count) {
    return ActuatorStatus::failure(ActuatorError::bad_command, -1, "command has %zu torques for %zu joints",
                                   tau.size(), config_.joint_count);
  }
  ActuatorStatus first;
  for (const auto& g : groups_) {
    const DriveGroupConfig& gc = g->config();
    std::array<double, kMaxJoints> local{};
    for (std::size_t l = 0; l < gc.joint_count; ++l) local[l] = tau[gc.arm_index[l]];
    const ActuatorStatus s = g->command_torque(std::span<const double>(local.data(), gc.joint_count));
    if (!s.ok() && (first.ok() || s.joint < first.joint)) first = s;
  }
  sum_counters();
  return first;
}

ActuatorStatus CanArm::write() noexcept {
  ActuatorStatus result;
  for (const auto& g : groups_) {
    const ActuatorStatus s = g->write();
    if (s.ok()) continue;
    if (stops_writes(s) && fault_.ok()) fault_ = s;
    if (result.ok() || (stops_writes(s) && !stops_writes(result))) result = s;
  }
  sum_counters();
  return result;
}

WaitStatus CanArm::poll_all(std::int64_t deadline_ns, std::uint32_t& failed) noexcept {
  std::array<pollfd, kMaxBuses> fds{};
  const auto n = static_cast<nfds_t>(config_.bus_count);
  for (;;) {
    const std::int64_t left = deadline_ns - monotonic_now_ns();
    const timespec ts = to_timespec(left > 0 ? left : 0);
    for (std::size_t b = 0; b < config_.bus_count; ++b) fds[b] = pollfd{fds_[b], POLLIN, 0};
    const int r = ::ppoll(fds.data(), n, &ts, nullptr);
    if (r > 0) {
      // As for one socket: readiness without POLLIN (POLLERR, POLLHUP, POLLNVAL) is a failed wait.
      for (std::size_t b = 0; b < config_.bus_count; ++b) {
        if (fds[b].revents != 0 && (fds[b].revents & POLLIN) == 0) failed |= bit(b);
      }
      return failed == 0 ? WaitStatus::readable : WaitStatus::error;
    }
    if (r == 0) return WaitStatus::timeout;
    if (errno != EINTR) {
      failed = bit(config_.bus_count) - 1U;
      return WaitStatus::error;
    }
  }
}

WaitStatus CanArm::wait_any(std::int64_t deadline_ns, std::uint32_t& failed) noexcept {
  if (config_.bus_count == 1) {
    const WaitStatus w = buses_[0]->wait_readable_until(deadline_ns);
    if (w == WaitStatus::error) failed = 1;
    return w;
  }
  if (poll_fds_) return poll_all(deadline_ns, failed);
  // No descriptor to poll on: each bus in turn for a slice, so a frame on any of them is seen
  // within about (buses - 1) slices, and no slice ends past the deadline.
  for (;;) {
    for (std::size_t b = 0; b < config_.bus_count; ++b) {
      CanBus& bus = *buses_[b];
      const WaitStatus w = bus.wait_readable_until(std::min(deadline_ns, bus.now_ns() + kSliceNs));
      if (w == WaitStatus::readable) return w;
      if (w == WaitStatus::error) {
        failed |= bit(b);
        return w;
      }
    }
    if (buses_[0]->now_ns() >= deadline_ns) return WaitStatus::timeout;
  }
}

std::uint32_t CanArm::collect_until(std::int64_t deadline_ns) noexcept {
  std::uint32_t failed = 0;
  for (;;) {
    bool done = true;
    for (const auto& g : groups_) done = g->collect() && done;
    if (done || wait_any(deadline_ns, failed) != WaitStatus::readable) return failed;
  }
}

ActuatorStatus CanArm::read_until(std::int64_t deadline_ns) noexcept {
  for (const auto& g : groups_) g->begin_read();
  const std::uint32_t failed = collect_until(deadline_ns);
  ActuatorStatus worst;
  int missing = 0;
  std::size_t first_missing = kMaxJoints;  // arm index
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    DriveGroup& group = *groups_[g];
    const ActuatorStatus s = group.finish_read((failed & bit(group_bus_[g])) != 0);
    if (worse(s, worst)) worst = s;
    const std::uint32_t m = group.missing_mask();
    missing += std::popcount(m);
    if (m != 0) first_missing = std::min(first_missing, group.config().arm_index[static_cast<std::size_t>(std::countr_zero(m))]);
  }
  if (worst.error == ActuatorError::no_reply && groups_.size() > 1) {
    // Counted over the arm, not over the group that reports it.
    const JointPlace p = places_[first_missing];
    worst = groups_[p.group]->no_reply_status(p.local, missing, config_.joint_count);
  }
  sum_counters();
  if (worst.error == ActuatorError::drive_fault && fault_.ok()) fault_ = worst;
  return fault_.ok() ? worst : fault_;
}

ActuatorStatus CanArm::enable_groups(std::int64_t deadline_ns) noexcept {
  for (const auto& g : groups_) {
    if (ActuatorStatus s = g->begin_enable(); !s.ok()) return s;
  }
  (void)collect_until(deadline_ns);
  ActuatorStatus first;
  for (const auto& g : groups_) {
    const ActuatorStatus s = g->finish_enable();
    if (!s.ok() && first.ok()) first = s;
  }
  return first;
}

ActuatorStatus CanArm::enable(std::int64_t deadline_ns) noexcept {
  const ActuatorStatus st = enable_groups(deadline_ns);
  sum_counters();
  if (!st.ok() || fault_.ok()) return st;
  const BusState state = bus_state();
  if (state == BusState::error_active) {
    fault_ = {};
    return st;
  }
  // The drives answered, but a bus has not recovered: the first tick would stop on the old fault.
  const std::string_view b = to_string(state);
  const std::string_view f = fault_.what();
  if (config_.bus_count == 1) {
    return ActuatorStatus::failure(ActuatorError::bus_error, fault_.joint,
                                   "drives enabled, but the bus is %.*s, not error-active: still latched: %.*s",
                                   static_cast<int>(b.size()), b.data(), static_cast<int>(f.size()), f.data());
  }
  std::size_t worst = 0;
  while (buses_[worst]->state() != state) ++worst;
  return ActuatorStatus::failure(ActuatorError::bus_error, fault_.joint,
                                 "drives enabled, but bus %s is %.*s, not error-active: still latched: %.*s",
                                 config_.buses[worst].name.data(), static_cast<int>(b.size()), b.data(),
                                 static_cast<int>(f.size()), f.data());
}

ActuatorStatus CanArm::disable(std::int64_t deadline_ns) noexcept {
  // Every group's frames go out before anyone waits: a silent bus must not delay another's disable.
  for (const auto& g : groups_) (void)g->begin_disable();
  (void)collect_until(deadline_ns);
  ActuatorStatus first;
  for (const auto& g : groups_) {
    const ActuatorStatus s = g->finish_disable();
    if (!s.ok() && first.ok()) first = s;
  }
  sum_counters();
  return first;
}

bool CanArm::set_limp(bool limp) noexcept {
  for (const auto& g : groups_) (void)g->set_limp(limp);
  return true;
}

std::string CanArm::flush_tx_queue() {
  if (config_.bus_count == 1) return buses_[0]->flush_tx_queue();
  std::string out;
  for (std::size_t b = 0; b < config_.bus_count; ++b) {
    if (!out.empty()) out += "; ";
    out += concat({config_.buses[b].name.data(), ": ", buses_[b]->flush_tx_queue()});
  }
  return out;
}

CounterList CanArm::counter_list() const {
  CounterList list = JointActuators::counter_list();
  for (std::size_t b = 0; b < config_.bus_count; ++b) {
    const CanCounters c = buses_[b]->counters();
    const std::string prefix = config_.bus_count > 1 ? concat({config_.buses[b].name.data(), "."}) : std::string();
    const std::pair<const char*, std::uint64_t> named[] = {
        {"bus_error_frames", c.error_frames},
        {"bus_off", c.bus_off},
        {"error_passive", c.error_passive},
        {"error_warning", c.error_warning},
        {"bus_restarted", c.restarted},
        {"tx_timeouts", c.tx_timeouts},
        {"controller_overflow", c.controller_overflow},
        {"lost_arbitration", c.lost_arbitration},
        {"protocol_errors", c.protocol_errors},
        {"bus_errors", c.bus_errors},
        {"transceiver_errors", c.transceiver_errors},
        {"ack_errors", c.ack_errors},
        {"rx_overflow", c.rx_overflow},
        {"unexpected_frames", c.unexpected}};
    for (const auto& [k, v] : named) list.emplace_back(prefix + k, v);
  }
  return list;
}

}  // namespace sslbpinn::hal
