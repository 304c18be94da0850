// SPDX-License-Identifier: Apache-2.0
// sslbpinn-plant: a simulated arm on CAN interfaces, its joints MIT motors or ODrive axes.
//   sslbpinn-plant --bus can:vcan0 [--protocol mit|odrive] [--lockstep] [--t-max 60] ...   (two-link arm)
//   sslbpinn-plant --bus can:vcan0 --bus can:vcan1 --joint mit:0:1 --joint odrive:1:3
//                  --planar-links "2,0.5,0.25,0.05,1,0;1,0.4,0.2,0.02,0.5,0" --q0 0.2,-0.1
// Runs until SIGINT/SIGTERM (or --duration), then prints a key=value summary.
#include <poll.h>
#include <signal.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/socketcan_bus.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
#include "sslbpinn/version.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int /*sig*/) { g_stop.store(true); }

// Validators that run on a flag's text before CLI11 converts it, so "nan", "-1", "1.9" or "" stop
// with exit code 2 and "--flag: <value>; allowed: <range>" instead of being truncated or wrapped.
std::string shown(const std::string& s) { return s.empty() ? std::string("\"\"") : s; }

// 1e7 rather than %g's 1e+07.
std::string bound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string s = buf;
  if (const std::size_t e = s.find("e+"); e != std::string::npos) {
    std::size_t digits = e + 2;
    while (digits + 1 < s.size() && s[digits] == '0') ++digits;
    s = s.substr(0, e + 1) + s.substr(digits);
  }
  return s;
}

CLI::Validator number_in(double lo, double hi, bool lo_open, const std::string& unit, const std::string& note = "") {
  const std::string allowed = "a number in " + std::string(lo_open ? "(" : "[") + bound(lo) + ", " + bound(hi) +
                              "] [" + unit + "]" + (note.empty() ? "" : " (" + note + ")");
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        const bool in = (lo_open ? v > lo : v >= lo) && v <= hi;  // false for NaN
        if (!s.empty() && end == s.c_str() + s.size() && in) return {};
        return shown(s) + "; allowed: " + allowed;
      },
      allowed);
}

CLI::Validator integer_in(std::uint64_t lo, std::uint64_t hi, const std::string& note = "") {
  const std::string allowed =
      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" + (note.empty() ? "" : " (" + note + ")");
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        std::uint64_t v = 0;  // from_chars reads no sign: "-1" is refused, not wrapped
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (!s.empty() && r.ec == std::errc{} && r.ptr == s.data() + s.size() && v >= lo && v <= hi) return {};
        return shown(s) + "; allowed: " + allowed;
      },
      allowed);
}

// The joints --joint defines: PROTOCOL:BUS:ID, e.g. mit:0:1 or odrive:1:3.
bool parse_joint(const std::string& spec, sslbpinn::sim::CanPlantJoint& out) {
  const std::size_t c1 = spec.find(':');
  const std::size_t c2 = c1 == std::string::npos ? c1 : spec.find(':', c1 + 1);
  if (c2 == std::string::npos) return false;
  const std::string protocol = spec.substr(0, c1);
  if (protocol != "mit" && protocol != "odrive") return false;
  const auto number = [](const std::string& s, auto& v) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return !s.empty() && r.ec == std::errc{} && r.ptr == s.data() + s.size();
  };
  if (!number(spec.substr(c1 + 1, c2 - c1 - 1), out.bus) || !number(spec.substr(c2 + 1), out.motor_id)) return false;
  out.protocol = protocol == "mit" ? sslbpinn::hal::MotorProtocol::mit : sslbpinn::hal::MotorProtocol::odrive;
  return true;
}

// --planar-links "m,l,com,I,visc,coulomb;...": the links from the base out. Returns what is wrong
// with the text, empty when it parsed (the values' ranges are validate()'s).
std::string parse_planar_links(const std::string& spec, std::vector<sslbpinn::sim::PlanarLink>& out) {
  constexpr std::size_t kFields = 6;
  std::size_t pos = 0;
  while (pos <= spec.size()) {
    const std::size_t end = std::min(spec.find(';', pos), spec.size());
    const std::string link = spec.substr(pos, end - pos);
    const std::string which = "link " + std::to_string(out.size()) + " '" + link + "'";
    if (link.empty()) return "link " + std::to_string(out.size()) + " is empty";
    std::array<double, kFields> v{};
    std::size_t k = 0, p = 0;
    for (; p <= link.size(); ++k) {
      const std::size_t comma = std::min(link.find(',', p), link.size());
      if (k == kFields) return which + " has more than 6 values";
      const std::string field = link.substr(p, comma - p);
      char* stop = nullptr;
      v[k] = std::strtod(field.c_str(), &stop);
      if (field.empty() || stop != field.c_str() + field.size()) return which + ": '" + field + "' is not a number";
      p = comma + 1;
    }
    if (k != kFields) return which + " has " + std::to_string(k) + " values";
    out.push_back({v[0], v[1], v[2], v[3], v[4], v[5]});
    pos = end + 1;
  }
  return {};
}

std::string joined(const std::vector<std::string>& v, std::size_t from = 0) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i == 0 ? "" : ",") + v[i].substr(from);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  namespace hal = sslbpinn::hal;
  namespace sim = sslbpinn::sim;
  constexpr std::size_t kMaxJoints = sim::CanPlantConfig::kMaxJoints;
  constexpr std::size_t kMaxBuses = sim::CanPlantConfig::kMaxBuses;
  CLI::App app{"sslbpinn-plant: a simulated arm behind CAN motor drives (default: the paper's two-link arm)",
               "sslbpinn-plant"};
  app.set_version_flag("--version", "sslbpinn-plant " + std::string(sslbpinn::kVersion), "print the version and exit");
  std::vector<std::string> bus_specs, joint_specs;
  std::string protocol = "mit", limits_name = "ak80-9", planar_spec;
  std::string summary_path;
  std::vector<std::uint32_t> motor_ids{1, 2};
  std::vector<double> q0;
  std::vector<unsigned> host_ids{0};
  double t_max = 0.0, rate = 1000.0, duration = 0.0, snr_db = 60.0, stop_after = -1.0, error_at = -1.0,
         delay_from = 0.0, drive_fault_at = -1.0;
  bool lockstep = false, no_noise = false, dlc8 = false;
  std::uint64_t seed = 0;
  std::uint32_t drop_every = 0, watchdog_ms = 25, drive_fault_code = 0;
  std::size_t drive_fault_joint = 0, error_frame_bus = 0;
  std::int64_t delay_us = 0;
  const double max_time = 1e7;  // [s], plant time and wall time
  app.add_option("--bus", bus_specs, "can:IFACE, e.g. can:vcan0; repeat for more buses (bus 0, 1, ... in order)")
      ->required()
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  auto* o_joint =
      app.add_option("--joint", joint_specs,
                     "PROTOCOL:BUS:ID, once per joint from the base out (1..8), e.g. --joint mit:0:1 --joint "
                     "odrive:1:3: mit or odrive, the --bus index, the MIT motor id (1..255, != --host-id) or "
                     "ODrive node id (0..63), unique on its bus (default: two joints from --protocol, --motor-ids)")
          ->expected(1)
          ->allow_extra_args(false)
          ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  auto* o_protocol = app.add_option("--protocol", protocol, "mit (default) or odrive, both joints without --joint")
                         ->check(CLI::IsMember({"mit", "odrive"}));
  auto* o_motor_ids =
      app.add_option("--motor-ids", motor_ids,
                     "MIT motor ids (1..255, != --host-id) / ODrive node ids (0..63) of joints 1,2 on bus 0 "
                     "without --joint (default 1,2)")
          ->delimiter(',')
          ->expected(2)
          ->check(integer_in(0, 255));
  o_joint->excludes(o_protocol)->excludes(o_motor_ids);
  app.add_option("--host-id", host_ids,
                 "MIT host (master) id the replies go to: one for every bus, or one per --bus (default 0)")
      ->delimiter(',')
      ->expected(1, static_cast<int>(kMaxBuses))
      ->check(integer_in(0, 0x7FF));
  std::vector<std::string> planar_specs;
  app.add_option("--planar-links", planar_specs,
                 "an N-link planar arm instead of the two-link arm: \"m,l,com,I,viscous,coulomb;...\" per link "
                 "from the base out, one per joint [kg, m, m, kg m^2, N m s, N m]; may be repeated, the links of "
                 "each in turn")
      ->check(CLI::Validator(
          [](std::string& s) { return s.empty() ? std::string("\"\"; allowed: one or more links") : std::string(); },
          "LINKS"));
  app.add_option("--limits", limits_name, "MIT range preset of every drive: ak80-9 (T +-18) or ak70-10 (T +-25)")
      ->check(CLI::IsMember({"ak80-9", "ak70-10"}));
  auto* o_t_max = app.add_option("--t-max", t_max,
                                 "custom torque range +-T [N m] replacing the preset's (the paper's arm needs about "
                                 "50 on joint 1 at start; the host must use the same range)")
                      ->check(number_in(0.0, sslbpinn::hal::kMitMaxTorque, true, "N m"));
  app.add_flag("--reply-dlc8", dlc8, "MIT replies with DLC 8 (CubeMars) instead of 6");
  app.add_flag("--lockstep", lockstep, "advance the plant one period per command round, then reply");
  app.add_option("--rate", rate, "control rate [Hz] (default 1000)")
      ->check(number_in(1.0, 10000.0, false, "Hz", "a whole number of nanoseconds per period"));
  app.add_option("--duration", duration, "stop after this many seconds of wall time (default: until SIGTERM)")
      ->check(number_in(0.0, max_time, false, "s", "0 = until SIGINT/SIGTERM"));
  app.add_option("--snr-db", snr_db, "measurement noise SNR [dB] on q and qd (default 60, as in the paper)")
      ->check(number_in(0.0, 200.0, false, "dB"));
  app.add_flag("--no-noise", no_noise, "no measurement noise");
  app.add_option("--seed", seed, "noise seed (default 0)")->check(integer_in(0, UINT64_MAX));
  app.add_option("--q0", q0,
                 "initial joint angles [rad], one per joint (default 0.4,-0.3 then 0; --q0=-0.1,0.2 for a "
                 "leading minus)")
      ->delimiter(',')
      ->expected(1, static_cast<int>(kMaxJoints))
      ->check(number_in(-1e4, 1e4, false, "rad"));
  app.add_option("--drop-every", drop_every, "fault: drop every Nth reply")
      ->check(integer_in(0, 1'000'000, "0 = none"));
  app.add_option("--delay-us", delay_us, "fault: delay every outgoing frame")
      ->check(integer_in(0, 1'000'000, "microseconds"));
  app.add_option("--delay-from-s", delay_from, "fault: apply --delay-us from this plant time [s] on (default 0)")
      ->check(number_in(0.0, max_time, false, "s"));
  app.add_option("--stop-after-s", stop_after, "fault: stop sending at this plant time [s]")
      ->check(number_in(0.0, max_time, false, "s", "omit for never"));
  app.add_option("--error-frame-at-s", error_at, "fault: send a bus-off error frame at this plant time [s]")
      ->check(number_in(0.0, max_time, false, "s", "omit for never"));
  app.add_option("--error-frame-bus", error_frame_bus, "the --bus index --error-frame-at-s goes to (default 0)")
      ->check(integer_in(0, kMaxBuses - 1));
  app.add_option("--drive-fault-at-s", drive_fault_at,
                 "fault: from this plant time [s] the drive of --drive-fault-joint reports --drive-fault-code "
                 "(MIT: error byte, needs --reply-dlc8; ODrive: axis_error bits, the axis idles)")
      ->check(number_in(0.0, max_time, false, "s", "omit for never"));
  app.add_option("--drive-fault-joint", drive_fault_joint, "joint of --drive-fault-at-s, from 0 (default 0)")
      ->check(integer_in(0, kMaxJoints - 1));
  app.add_option("--drive-fault-code", drive_fault_code, "code of --drive-fault-at-s (MIT 1..255; ODrive bits)")
      ->check(integer_in(1, UINT32_MAX));
  app.add_option("--watchdog-ms", watchdog_ms, "drive watchdog [ms] (default 25, 0 = off)")
      ->check(integer_in(0, 60'000, "0 = off"));
  app.add_option("--summary", summary_path, "also write the exit summary to this file")
      ->check(CLI::Validator(
          [](std::string& s) { return s.empty() ? std::string("\"\"; allowed: a file path") : std::string(); },
          "PATH"));
  sim::CanPlantConfig cfg;
  try {
    app.parse(argc, argv);
    for (const std::string& links : planar_specs) planar_spec += (planar_spec.empty() ? "" : ";") + links;
    cfg.joint_count = joint_specs.empty() ? 2 : joint_specs.size();
    // In CLI11's words, as for the flags whose count is fixed.
    if (joint_specs.size() > kMaxJoints) {
      throw CLI::ArgumentMismatch::AtMost("--joint", static_cast<int>(kMaxJoints), joint_specs.size());
    }
    if (bus_specs.size() > kMaxBuses) {
      throw CLI::ArgumentMismatch::AtMost("--bus", static_cast<int>(kMaxBuses), bus_specs.size());
    }
    if (!q0.empty() && q0.size() < cfg.joint_count) {
      throw CLI::ArgumentMismatch::AtLeast("--q0", static_cast<int>(cfg.joint_count), q0.size());
    }
    if (q0.size() > cfg.joint_count) {
      throw CLI::ArgumentMismatch::AtMost("--q0", static_cast<int>(cfg.joint_count), q0.size());
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // every usage error is exit code 2
  }

  for (const std::string& spec : bus_specs) {
    if (spec.rfind("can:", 0) != 0 || spec.size() <= 4 || spec.size() > 4 + 15) {
      std::fprintf(stderr,
                   "sslbpinn-plant: --bus '%s': allowed: can:IFACE with IFACE 1 to 15 characters (e.g. can:vcan0)\n",
                   spec.c_str());
      return 2;
    }
  }
  cfg.bus_count = bus_specs.size();
  if (host_ids.size() != 1 && host_ids.size() != cfg.bus_count) {
    std::fprintf(stderr, "sslbpinn-plant: --host-id: %zu ids for %zu buses; allowed: one for every bus or one per --bus\n",
                 host_ids.size(), cfg.bus_count);
    return 2;
  }
  for (std::size_t b = 0; b < cfg.bus_count; ++b)
    cfg.host_ids[b] = static_cast<canid_t>(host_ids.size() == 1 ? host_ids[0] : host_ids[b]);

  if (joint_specs.empty()) {
    // --motor-ids defines two joints on bus 0; validate() words a clash for any joints and buses.
    if (motor_ids[0] == motor_ids[1]) {
      std::fprintf(stderr, "sslbpinn-plant: motor ids %" PRIu32 ",%" PRIu32 ": the two joints need different ids\n",
                   motor_ids[0], motor_ids[1]);
      return 2;
    }
    cfg.protocol = protocol == "odrive" ? hal::MotorProtocol::odrive : hal::MotorProtocol::mit;
    for (std::size_t j = 0; j < 2; ++j) cfg.joints[j].motor_id = motor_ids[j];
  } else {
    for (std::size_t j = 0; j < joint_specs.size(); ++j) {
      if (!parse_joint(joint_specs[j], cfg.joints[j])) {
        std::fprintf(stderr,
                     "sslbpinn-plant: --joint '%s': allowed: PROTOCOL:BUS:ID with PROTOCOL mit or odrive, BUS a "
                     "--bus index from 0, ID the MIT motor id (1..255) or ODrive node id (0..63)\n",
                     joint_specs[j].c_str());
        return 2;
      }
    }
  }
  if (!q0.empty())
    for (std::size_t j = 0; j < cfg.joint_count; ++j) cfg.joints[j].q0 = q0[j];
  if (planar_spec.empty() && cfg.joint_count != 2) {
    std::fprintf(stderr, "sslbpinn-plant: --joint: %zu joints; allowed: 2 for the two-link arm, 1..%zu with --planar-links\n",
                 cfg.joint_count, kMaxJoints);
    return 2;
  }
  if (!planar_spec.empty()) {
    cfg.model.kind = sim::ArmModelKind::planar;
    if (const std::string e = parse_planar_links(planar_spec, cfg.model.links); !e.empty()) {
      std::fprintf(stderr,
                   "sslbpinn-plant: --planar-links: %s; allowed: links separated by ';', each 6 numbers "
                   "m,l,com,I,viscous,coulomb\n",
                   e.c_str());
      return 2;
    }
    if (cfg.model.links.size() != cfg.joint_count) {
      std::fprintf(stderr, "sslbpinn-plant: --planar-links: %zu links for %zu joints; allowed: one link per joint\n",
                   cfg.model.links.size(), cfg.joint_count);
      return 2;
    }
  }
  cfg.limits = limits_name == "ak70-10" ? hal::kAk70_10Limits : hal::kAk80_9Limits;
  if (*o_t_max) {
    cfg.limits.t_min = -t_max;
    cfg.limits.t_max = t_max;
  }
  cfg.mit_reply_dlc8 = dlc8;
  cfg.lockstep = lockstep;
  cfg.rate_hz = rate;
  if (!no_noise) cfg.snr_db = snr_db;
  cfg.seed = seed;
  cfg.watchdog_ms = watchdog_ms;
  cfg.drop_every = drop_every;
  cfg.delay_ns = delay_us * 1000;
  cfg.delay_from_s = delay_from;
  cfg.stop_after_s = stop_after;
  cfg.error_frame_at_s = error_at;
  cfg.error_frame_bus = error_frame_bus;
  cfg.drive_fault_at_s = drive_fault_at;
  cfg.drive_fault_joint = drive_fault_joint;
  cfg.drive_fault_code = drive_fault_code;
  if (const std::string e = sim::validate(cfg); !e.empty()) {
    std::fprintf(stderr, "sslbpinn-plant: %s\n", e.c_str());
    return 2;
  }

  std::vector<hal::SocketCanBus> buses;
  buses.reserve(cfg.bus_count);
  namespace od = hal::odrive;
  for (std::size_t b = 0; b < cfg.bus_count; ++b) {
    // Receive only what the host sends to the drives on this bus.
    std::vector<canid_t> expected;
    for (std::size_t j = 0; j < cfg.joint_count; ++j) {
      if (cfg.joints[j].bus != b) continue;
      const std::uint32_t id = cfg.joints[j].motor_id;
      if (cfg.protocol_of(j) == hal::MotorProtocol::mit) {
        expected.push_back(id);
      } else {
        for (const std::uint32_t cmd : {od::kEstop, od::kSetAxisState, od::kSetControllerMode, od::kSetInputTorque,
                                        od::kClearErrors})
          expected.push_back(od::make_id(id, cmd));
        expected.push_back(od::make_id(id, od::kGetEncoderEstimates) | CAN_RTR_FLAG);
      }
    }
    const std::string iface = bus_specs[b].substr(4);
    auto bus = hal::SocketCanBus::open(iface, expected, {.allow_fd = false});
    if (!bus) {
      std::fprintf(stderr,
                   "sslbpinn-plant: --bus can:%s: %s\n"
                   "  (a virtual bus: `sudo ip link add dev %s type vcan && sudo ip link set %s up`; on a kernel "
                   "without CAN use tests/hil/vcan_vm.sh)\n",
                   iface.c_str(), bus.error().message.c_str(), iface.c_str(), iface.c_str());
      return 1;
    }
    buses.push_back(std::move(bus).value());
  }
  std::vector<hal::CanBus*> bus_ptrs;
  std::vector<pollfd> fds;
  for (hal::SocketCanBus& b : buses) {
    bus_ptrs.push_back(&b);
    fds.push_back(pollfd{b.native_handle(), POLLIN, 0});
  }

  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  sim::CanPlant plant(bus_ptrs, cfg);
  const std::int64_t start = hal::monotonic_now_ns();
  const std::int64_t end = duration > 0.0 ? start + static_cast<std::int64_t>(duration * 1e9) : INT64_MAX;
  const std::string drives = joint_specs.empty() ? protocol : std::to_string(cfg.joint_count) + " joints " + joined(joint_specs);
  std::fprintf(stderr, "sslbpinn-plant: %s on %s, %s%s, %g Hz, T range +-%g N m\n", drives.c_str(),
               joined(bus_specs, 4).c_str(), planar_spec.empty() ? "" : "planar arm, ",
               lockstep ? "lock step" : "real time", rate, cfg.limits.t_max);
  while (!g_stop.load()) {
    const std::int64_t now = hal::monotonic_now_ns();
    if (now >= end) break;
    plant.service(now);
    // Until a frame arrives on any bus or the plant's next deadline; a signal ends the wait early.
    const std::int64_t left = std::max<std::int64_t>(0, std::min(plant.next_deadline_ns(now), end) - hal::monotonic_now_ns());
    const timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
    (void)::ppoll(fds.data(), fds.size(), &ts, nullptr);
  }
  const std::string summary = plant.summary();
  std::fputs(summary.c_str(), stdout);
  std::fflush(stdout);
  if (!summary_path.empty()) std::ofstream(summary_path) << summary;
  return 0;
}
