// SPDX-License-Identifier: Apache-2.0
// Parses and validates the sslbpinn-fw configuration file (see fw_config.hpp).
#include "sslbpinn/firmware/fw_config.hpp"


#include <algorithm>
#include <cmath>
#include <cstdio>

#include <toml++/toml.h>

#include "sslbpinn/firmware/joint_limits.hpp"
#include "sslbpinn/firmware/udp_endpoint.hpp"
#include "sslbpinn/hal/bus_load.hpp"
#include "sslbpinn/firmware/safety_supervisor.hpp"
#include "toml_reader.hpp"

namespace sslbpinn::firmware {
namespace {

using detail::node_text;
using detail::TableReader;

constexpr const char* kControllerTables[] = {"gains", "projection", "options", "network", "plant", "simulation",
                                             "trajectory"};
constexpr const char* kFwTables[] = {"loop", "bus", "buses", "joints", "safety", "telemetry", "weights"};

bool valid_interface(const std::string& s) { return !s.empty() && s.size() <= 15; }

[[noreturn]] void bad(const std::string& file, const std::string& key, double v, const std::string& allowed) {
  throw ConfigError(file, key, format_double(v), allowed);
}
void require(bool ok, const std::string& file, const std::string& key, double v, const std::string& allowed) {
  if (!ok) bad(file, key, v, allowed);
}
bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

void read_joint(const toml::table* t, std::size_t j, const std::string& source, JointConfig& out) {
  const std::string name = "joints[" + std::to_string(j) + "]";
  TableReader r(t, name, source);
  r.text("name", out.name);
  r.choice("protocol", out.protocol, {{"mit", hal::MotorProtocol::mit}, {"odrive", hal::MotorProtocol::odrive}});
  r.text("bus", out.bus);
  std::int64_t id = out.motor_id;
  r.integer64("motor_id", id, 0, 255);
  out.motor_id = static_cast<std::uint32_t>(id);
  std::string preset;
  r.text("limits", preset);
  if (!preset.empty()) {
    const hal::Result<hal::MitLimits> found = hal::find_mit_preset(preset);
    if (!found) throw ConfigError(source, name + ".limits", '"' + preset + '"', found.error().message);
    out.limits = found.value();
    out.limits_name = preset;
  }
  if (const toml::table* ranges = r.subtable("ranges")) {
    if (!preset.empty())
      throw ConfigError(source, name + ".ranges", "a table", "either " + name + ".limits or " + name + ".ranges, not both");
    TableReader rr(ranges, name + ".ranges", source);
    hal::MitLimits& l = out.limits;
    rr.number("p_min", l.p_min);
    rr.number("p_max", l.p_max);
    rr.number("v_min", l.v_min);
    rr.number("v_max", l.v_max);
    rr.number("t_min", l.t_min);
    rr.number("t_max", l.t_max);
    rr.number("kp_min", l.kp_min);
    rr.number("kp_max", l.kp_max);
    rr.number("kd_min", l.kd_min);
    rr.number("kd_max", l.kd_max);
    rr.reject_unknown();
    out.limits_name = "custom";
  }
  r.number("sign", out.sign);
  r.number("gear_ratio", out.gear_ratio);
  r.number("zero_offset", out.zero_offset);
  r.number("torque_max", out.torque_max);
  r.number("velocity_max", out.velocity_max);
  r.number("position_min", out.position_min);
  r.number("position_max", out.position_max);
  r.number("tracking_error_max", out.tracking_error_max);
  r.reject_unknown();
}

}  // namespace

FwConfig::FwConfig() : joints(2) {
  // A real arm holds where it is unless told otherwise (sslbpinn-sim's default is the paper's).
  runtime.trajectory.source = TrajectorySource::hold;
  joints[0].name = "joint1";
  joints[0].motor_id = 1;
  joints[1].name = "joint2";
  joints[1].motor_id = 2;
}

std::string_view to_string(hal::MotorProtocol p) noexcept { return p == hal::MotorProtocol::mit ? "mit" : "odrive"; }
std::string_view to_string(OnSafeStop s) noexcept { return s == OnSafeStop::exit ? "exit" : "hold"; }

FwConfig read_fw_config(std::string_view text, const std::string& source) {
  const toml::table root = detail::parse_document(text, source);

  // The controller tables go through the parser sslbpinn-sim uses, so both read them alike.
  toml::table controller;
  for (auto&& [k, v] : root) {
    bool ctl = false, fw = false;
    for (const char* t : kControllerTables) ctl = ctl || k.str() == t;
    for (const char* t : kFwTables) fw = fw || k.str() == t;
    const bool shape_ok = k.str() == "joints" ? v.is_array_of_tables() : v.is_table();
    if (!(ctl || fw) || !shape_ok)
      throw ConfigError(source, std::string(k.str()), node_text(v),
                        "the tables [gains], [projection], [options], [network], [plant], [simulation], [trajectory], [loop], "
                        "[bus], [buses.NAME], [safety], [telemetry], [weights] and 1 to 8 [[joints]]");
    if (ctl) controller.insert(k, v);
  }
  if (const toml::table* sim = root["simulation"].as_table()) {
    for (const char* moved : {"rate", "duration", "weight_init_bound"})
      if (const toml::node* n = sim->get(moved))
        throw ConfigError(source, std::string("simulation.") + moved, node_text(*n),
                          "not a key of sslbpinn-fw: use loop.rate, loop.duration (--duration) and weights.init_bound");
  }

  FwConfig c;
  // The tables themselves, not their text: printing them back through toml++ 3.3's formatter
  // casts log10 of a float below 0.1 in an array (qd0 = [0.0, 0.05]) to size_t, which is undefined.
  c.runtime = detail::read_config_tables(controller, source, c.runtime);

  {
    LoopConfig& l = c.loop;
    TableReader r(root["loop"].as_table(), "loop", source);
    r.number("rate", l.rate);
    r.integer("priority", l.priority, 0, 99);
    r.integer("cpu", l.cpu, -1, 1023);
    r.number("read_timeout", l.read_timeout);
    r.number("duration", l.duration);
    r.boolean("lock_memory", l.lock_memory);
    r.boolean("dma_latency", l.dma_latency);
    r.reject_unknown();
  }
  {
    BusConfig& b = c.bus;
    TableReader r(root["bus"].as_table(), "bus", source);
    r.text("interface", b.interface);
    std::int64_t host = b.host_id, drops = b.max_consecutive_tx_drops;
    r.integer64("host_id", host, 0, 0x7FF);
    r.integer64("max_consecutive_tx_drops", drops, 1, 1000);
    b.host_id = static_cast<std::uint32_t>(host);
    b.max_consecutive_tx_drops = static_cast<std::uint32_t>(drops);
    r.number("bitrate", b.bitrate);
    r.number("max_load", b.max_load);
    r.reject_unknown();
  }
  if (const toml::table* buses = root["buses"].as_table()) {
    for (auto&& [k, v] : *buses) {
      ExtraBusConfig& b = c.buses.emplace_back();
      b.interface = std::string(k.str());
      b.bitrate = c.bus.bitrate;
      b.host_id = c.bus.host_id;
      const std::string name = "buses." + b.interface;
      if (!v.is_table()) throw ConfigError(source, name, node_text(v), "a table of bitrate and host_id");
      TableReader r(v.as_table(), name, source);
      std::int64_t host = b.host_id;
      r.integer64("host_id", host, 0, 0x7FF);
      b.host_id = static_cast<std::uint32_t>(host);
      r.number("bitrate", b.bitrate);
      r.reject_unknown();
    }
  }
  if (const toml::array* joints = root["joints"].as_array()) {
    if (joints->empty() || joints->size() > static_cast<std::size_t>(kMaxConfigJoints))
      throw ConfigError(source, "joints", std::to_string(joints->size()) + " [[joints]] tables",
                        "1 to " + std::to_string(kMaxConfigJoints) + " [[joints]] tables (one per joint)");
    // Defaults of an omitted name and id: joint<k> with motor id k, as the built-in two joints.
    c.joints.assign(joints->size(), JointConfig{});
    for (std::size_t j = 0; j < joints->size(); ++j) {
      c.joints[j].name = "joint" + std::to_string(j + 1);
      c.joints[j].motor_id = static_cast<std::uint32_t>(j + 1);
      read_joint((*joints)[j].as_table(), j, source, c.joints[j]);
    }
  }
  {
    SafetyConfig& s = c.safety;
    TableReader r(root["safety"].as_table(), "safety", source);
    r.integer("stale_ticks", s.stale_ticks, 1, 1000);
    r.number("feedback_max_age", s.feedback_max_age);
    r.integer("overrun_budget", s.overrun_budget, 0, kMaxOverrunBudget);
    r.number("overrun_window", s.overrun_window);
    r.integer("stall_periods", s.stall_periods, 1, 100000);
    r.integer("max_dt_periods", s.max_dt_periods, 1, 100);
    r.integer("frozen_ticks", s.frozen_ticks, 0, 1000000);
    r.number("frozen_torque", s.frozen_torque);
    r.number("jump_margin", s.jump_margin);
    r.choice("on_safe_stop", s.on_safe_stop, {{"exit", OnSafeStop::exit}, {"hold", OnSafeStop::hold}});
    r.number("enable_timeout", s.enable_timeout);
    r.number("disable_timeout", s.disable_timeout);
    r.reject_unknown();
  }
  {
    TelemetryConfig& t = c.telemetry;
    TableReader r(root["telemetry"].as_table(), "telemetry", source);
    r.text("csv", t.csv);
    r.integer("decimation", t.decimation, 1, 1000000);
    r.boolean("status", t.status);
    r.text("udp", t.udp);
    r.integer("udp_decimation", t.udp_decimation, 1, 1000000);
    r.reject_unknown();
  }
  {
    WeightsConfig& w = c.weights;
    TableReader r(root["weights"].as_table(), "weights", source);
    r.text("initial", w.initial);
    r.text("save", w.save);
    r.number("init_bound", w.init_bound);
    std::int64_t seed = 0;
    r.integer64("seed", seed, 0, INT64_MAX);
    w.seed = static_cast<std::uint64_t>(seed);
    r.reject_unknown();
  }
  return c;
}

FwConfig parse_fw_config(std::string_view text, const std::string& source) {
  FwConfig c = read_fw_config(text, source);
  validate(c, source);
  return c;
}

FwConfig read_fw_config_file(const std::filesystem::path& file) {
  return read_fw_config(read_text_file(file), file.string());
}

FwConfig load_fw_config(const std::filesystem::path& file) {
  return parse_fw_config(read_text_file(file), file.string());
}

void validate(const FwConfig& c, const std::string& source) {
  if (c.joints.empty() || c.joints.size() > static_cast<std::size_t>(kMaxConfigJoints))
    throw ConfigError(source, "joints", std::to_string(c.joints.size()) + " [[joints]] tables",
                      "1 to " + std::to_string(kMaxConfigJoints) + " [[joints]] tables (one per joint)");
  const int n = static_cast<int>(c.joints.size());
  validate(c.runtime, source, n);
  if (c.bus.is_sim() && c.runtime.plant.joints() != n)
    throw ConfigError(source, "plant", std::string(to_string(c.runtime.plant.kind)) + " arm of " +
                                           std::to_string(c.runtime.plant.joints()) + " joints",
                      "an arm of as many joints as [[joints]] (" + std::to_string(n) +
                          ") for the in-process plant: plant.model = \"planar\" with plant.links = " + std::to_string(n) +
                          (n == 2 ? ", or the default two-link arm" : ""));
  const LoopConfig& l = c.loop;
  check_range(kLoopRateRange, l.rate, source, "loop.rate");
  if (l.priority < 0 || l.priority > 99) bad(source, "loop.priority", l.priority, "an integer in [0, 99]");
  if (l.cpu < -1 || l.cpu > 1023) bad(source, "loop.cpu", l.cpu, "an integer in [-1, 1023]");
  require(std::isfinite(l.read_timeout) && l.read_timeout >= 0.0 && l.read_timeout <= 0.9, source,
          "loop.read_timeout", l.read_timeout, "a number in [0, 0.9] (fraction of the period)");
  check_range(kLoopDurationRange, l.duration, source, "loop.duration");

  const BusConfig& b = c.bus;
  if (!valid_interface(b.interface))
    throw ConfigError(source, "bus.interface", '"' + b.interface + '"',
                      "\"sim\" or a SocketCAN interface name of 1 to 15 characters");
  check_range(kBusBitrateRange, b.bitrate, source, "bus.bitrate");
  check_range(kBusMaxLoadRange, b.max_load, source, "bus.max_load");
  for (const ExtraBusConfig& eb : c.buses) {
    const std::string k = "buses." + eb.interface;
    if (!valid_interface(eb.interface) || eb.interface == "sim")
      throw ConfigError(source, k, '"' + eb.interface + '"', "a SocketCAN interface name of 1 to 15 characters");
    if (eb.interface == b.interface)
      throw ConfigError(source, k, '"' + eb.interface + '"', "a bus other than bus.interface (set it in [bus])");
    check_range(kBusBitrateRange, eb.bitrate, source, k + ".bitrate");
    bool used = false;
    for (const JointConfig& jc : c.joints) used = used || jc.bus == eb.interface;
    if (!used && !b.is_sim())
      throw ConfigError(source, k, "a table", "a bus some [[joints]] entry names with bus = \"" + eb.interface + "\"");
  }

  for (std::size_t j = 0; j < c.joints.size(); ++j) {
    const JointConfig& jc = c.joints[j];
    const std::string k = "joints[" + std::to_string(j) + "].";
    const bool name_ok = !jc.name.empty() && jc.name.size() <= kMaxJointNameLength &&
                         jc.name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.") ==
                             std::string::npos;
    if (!name_ok)
      throw ConfigError(source, k + "name", '"' + jc.name + '"',
                        "1 to " + std::to_string(kMaxJointNameLength) +
                            " letters, digits, '_', '-' or '.' (it names the joint in logs and CSV columns)");
    for (std::size_t i = 0; i < j; ++i)
      if (jc.name == c.joints[i].name)
        throw ConfigError(source, k + "name", '"' + jc.name + '"',
                          "a name no other joint has (joints[" + std::to_string(i) + "] has it)");
    if (!jc.bus.empty() && (!valid_interface(jc.bus) || jc.bus == "sim"))
      throw ConfigError(source, k + "bus", '"' + jc.bus + '"',
                        "a SocketCAN interface name of 1 to 15 characters (empty: bus.interface)");
    require(jc.sign == 1.0 || jc.sign == -1.0, source, k + "sign", jc.sign, "1 or -1");
    check_range(kGearRatioRange, jc.gear_ratio, source, k + "gear_ratio");
    check_range(kAngleRange, jc.zero_offset, source, k + "zero_offset");
    check_range(kJointTorqueRange, jc.torque_max, source, k + "torque_max");
    check_range(kJointVelocityRange, jc.velocity_max, source, k + "velocity_max");
    check_range(kAngleRange, jc.position_min, source, k + "position_min");
    require(jc.position_max > jc.position_min && jc.position_max <= kAngleRange.hi, source, k + "position_max",
            jc.position_max, "a number > position_min = " + format_double(jc.position_min) + " and <= 1e4 [rad]");
    require(std::isfinite(jc.tracking_error_max) && jc.tracking_error_max >= 0.0 && jc.tracking_error_max <= 100.0,
            source, k + "tracking_error_max", jc.tracking_error_max, "a number in [0, 100] [rad] (0 = no check)");
    if (const std::string e = hal::validate_mit_limits(jc.limits); !e.empty())
      throw ConfigError(source, k + "ranges", jc.limits_name, e);
  }
  if (!b.is_sim()) {
    // Before anything moves: a bus that cannot carry a tick's frames in a period delays every reply.
    for (const BusLoad& load : bus_loads(c))
      if (load.load > b.max_load)
        throw ConfigError(source, "load of bus " + load.interface,
                          format_double(std::round(load.load * 1000.0) / 10.0) + " % (" + describe(load, c) + ")",
                          "at most bus.max_load = " + format_double(std::round(b.max_load * 1000.0) / 10.0) +
                              " %: lower loop.rate, raise " +
                              (load.interface == b.interface ? std::string("bus.bitrate") : "buses." + load.interface + ".bitrate") +
                              " or spread the joints over more buses");
    const std::string e = hal::CanArm::validate(can_arm_config(c));
    if (!e.empty()) throw ConfigError(source, "joints", "motor ids and mapping", e);
    check_joint_limits_against_drive(c, source);
  }

  const SafetyConfig& s = c.safety;
  if (s.stale_ticks < 1 || s.stale_ticks > 1000) bad(source, "safety.stale_ticks", s.stale_ticks, "an integer in [1, 1000]");
  if (s.overrun_budget < 0 || s.overrun_budget > kMaxOverrunBudget)
    bad(source, "safety.overrun_budget", s.overrun_budget, "an integer in [0, " + std::to_string(kMaxOverrunBudget) + "]");
  require(std::isfinite(s.feedback_max_age) && s.feedback_max_age >= 0.0 && s.feedback_max_age <= 10.0, source,
          "safety.feedback_max_age", s.feedback_max_age,
          "a number in [0, 10] [s] (0 = one period plus the read timeout)");
  if (s.feedback_max_age > 0.0 && s.feedback_max_age * l.rate < 1.0)
    bad(source, "safety.feedback_max_age", s.feedback_max_age,
        "at least one period (" + format_double(1.0 / l.rate) + " s at loop.rate " + format_double(l.rate) +
            " Hz), or 0 for one period plus the read timeout");
  if (s.stall_periods < 1 || s.stall_periods > 100000)
    bad(source, "safety.stall_periods", s.stall_periods, "an integer in [1, 100000]");
  if (s.max_dt_periods < 1 || s.max_dt_periods > 100)
    bad(source, "safety.max_dt_periods", s.max_dt_periods, "an integer in [1, 100]");
  if (s.frozen_ticks < 0 || s.frozen_ticks > 1000000)
    bad(source, "safety.frozen_ticks", s.frozen_ticks, "an integer in [0, 1000000] (0 = no check)");
  require(std::isfinite(s.frozen_torque) && s.frozen_torque >= 0.0 && s.frozen_torque <= 1.0, source,
          "safety.frozen_torque", s.frozen_torque, "a number in [0, 1] (fraction of each joint's torque_max)");
  require(std::isfinite(s.jump_margin) && s.jump_margin >= 0.0 && s.jump_margin <= 10.0, source,
          "safety.jump_margin", s.jump_margin, "a number in [0, 10] [rad]");
  require(finite_positive(s.overrun_window) && s.overrun_window <= 3600.0, source, "safety.overrun_window",
          s.overrun_window, "a number in (0, 3600] [s]");
  require(finite_positive(s.enable_timeout) && s.enable_timeout <= 10.0, source, "safety.enable_timeout",
          s.enable_timeout, "a number in (0, 10] [s]");
  require(finite_positive(s.disable_timeout) && s.disable_timeout <= 10.0, source, "safety.disable_timeout",
          s.disable_timeout, "a number in (0, 10] [s]");
  if (c.telemetry.decimation < 1) bad(source, "telemetry.decimation", c.telemetry.decimation, "an integer in [1, 1000000]");
  check_range(kWeightInitBoundRange, c.weights.init_bound, source, "weights.init_bound");
  // The whole trajectory against the joints' limits, before anything moves.
  if (c.runtime.trajectory.source != TrajectorySource::stream)
    (void)make_trajectory(c.runtime.trajectory, joint_limits(c), source);
  else
    (void)parse_udp_endpoint(c.runtime.trajectory.udp, source, "trajectory.udp");
  if (!c.telemetry.udp.empty()) (void)parse_udp_endpoint(c.telemetry.udp, source, "telemetry.udp");
}

std::vector<JointLimitsView> joint_limits(const FwConfig& c) {
  std::vector<JointLimitsView> v;
  for (const JointConfig& j : c.joints) v.push_back({j.name, j.position_min, j.position_max, j.velocity_max});
  return v;
}

std::int64_t feedback_max_age_ns(const FwConfig& c) noexcept {
  const double age = c.safety.feedback_max_age > 0.0 ? c.safety.feedback_max_age
                                                     : (1.0 + c.loop.read_timeout) / c.loop.rate;
  return std::llround(age * 1e9);
}

const std::string& bus_of(const FwConfig& c, const JointConfig& j) noexcept {
  return j.bus.empty() ? c.bus.interface : j.bus;
}

std::vector<ArmBus> arm_buses(const FwConfig& c) {
  std::vector<ArmBus> out;
  if (c.bus.is_sim()) return out;
  for (std::size_t j = 0; j < c.joints.size(); ++j) {
    const std::string& name = bus_of(c, c.joints[j]);
    auto it = std::find_if(out.begin(), out.end(), [&](const ArmBus& b) { return b.interface == name; });
    if (it == out.end()) {
      ArmBus b{name, c.bus.bitrate, c.bus.host_id, {}};
      for (const ExtraBusConfig& eb : c.buses)
        if (eb.interface == name) {
          b.bitrate = eb.bitrate;
          b.host_id = eb.host_id;
        }
      out.push_back(std::move(b));
      it = out.end() - 1;
    }
    it->joints.push_back(j);
  }
  return out;
}

std::vector<BusLoad> bus_loads(const FwConfig& c) {
  std::vector<BusLoad> loads;
  for (const ArmBus& b : arm_buses(c)) {
    BusLoad l;
    l.interface = b.interface;
    l.bitrate = b.bitrate;
    for (std::size_t j : b.joints) {
      const hal::DriveTraffic t = hal::drive_traffic(c.joints[j].protocol, c.loop.rate);
      ++l.drives;
      l.frames_per_tick += t.frames_per_tick;
      l.bits_per_tick += t.bits_per_tick;
    }
    l.load = hal::bus_load(l.bits_per_tick, c.loop.rate, b.bitrate);
    loads.push_back(std::move(l));
  }
  return loads;
}

std::string describe(const BusLoad& l, const FwConfig& c) {
  char text[256];
  std::snprintf(text, sizeof text,
                "%zu drive%s, %.3g frames (%.0f bits) per tick at %.6g Hz on %.6g kbit/s, worst case",
                l.drives, l.drives == 1 ? "" : "s", l.frames_per_tick, l.bits_per_tick, c.loop.rate,
                l.bitrate / 1e3);
  return text;
}

std::string load_line(const BusLoad& l, const FwConfig& c) {
  char head[96];
  std::snprintf(head, sizeof head, "bus %s: load %.1f %% (limit %.0f %%): ", l.interface.c_str(), l.load * 100.0,
                c.bus.max_load * 100.0);
  return head + describe(l, c);
}

hal::CanArmConfig can_arm_config(const FwConfig& c) {
  hal::CanArmConfig m;
  const std::vector<ArmBus> buses = arm_buses(c);
  m.joint_count = c.joints.size();
  m.bus_count = std::max<std::size_t>(1, buses.size());
  for (std::size_t i = 0; i < buses.size(); ++i) {
    std::snprintf(m.buses[i].name.data(), m.buses[i].name.size(), "%s", buses[i].interface.c_str());
    m.buses[i].mit_host_id = buses[i].host_id;
    for (std::size_t j : buses[i].joints) m.joints[j].bus = i;
  }
  m.max_consecutive_tx_drops = c.bus.max_consecutive_tx_drops;
  for (std::size_t j = 0; j < c.joints.size(); ++j) {
    const JointConfig& jc = c.joints[j];
    m.joints[j].name = hal::joint_name(jc.name);
    m.joints[j].protocol = jc.protocol;
    hal::JointMapping& jm = m.joints[j].mapping;
    jm.motor_id = jc.motor_id;
    jm.sign = jc.sign;
    jm.gear_ratio = jc.gear_ratio;
    jm.zero_offset = jc.zero_offset;
    jm.torque_max = jc.torque_max / jc.gear_ratio;
    jm.mit_limits = jc.limits;
  }
  return m;
}

hal::Result<std::unique_ptr<hal::CanArm>> make_can_arm(std::span<hal::CanBus* const> buses, const FwConfig& c) {
  hal::Result<hal::CanArm> a = hal::CanArm::create(buses, can_arm_config(c));
  if (!a) return a.error();
  return std::make_unique<hal::CanArm>(std::move(a).value());
}

hal::Result<std::unique_ptr<hal::CanArm>> make_can_arm(hal::CanBus& bus, const FwConfig& c) {
  hal::CanBus* const buses[] = {&bus};
  return make_can_arm(buses, c);
}

}  // namespace sslbpinn::firmware
