// sslbpinn-plant: the simulated two-link arm on a CAN interface, as two MIT motors or ODrive axes.
//   sslbpinn-plant --bus can:vcan0 [--protocol mit|odrive] [--lockstep] [--t-max 60] ...
// Runs until SIGINT/SIGTERM (or --duration), then prints a key=value summary.
#include <poll.h>
#include <signal.h>

#include <algorithm>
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sslbpinn-plant: the simulated two-link arm behind CAN motor drives"};
  std::string bus_spec, protocol = "mit", limits_name = "ak80-9";
  std::string summary_path;
  std::vector<std::uint32_t> motor_ids{1, 2};
  std::vector<double> q0{0.4, -0.3};
  unsigned host_id = 0;
  double t_max = 0.0, rate = 1000.0, duration = 0.0, snr_db = 60.0, stop_after = -1.0, error_at = -1.0,
         delay_from = 0.0, drive_fault_at = -1.0;
  bool lockstep = false, no_noise = false, dlc8 = false;
  std::uint64_t seed = 0;
  std::uint32_t drop_every = 0, watchdog_ms = 25, drive_fault_code = 0;
  std::size_t drive_fault_joint = 0;
  std::int64_t delay_us = 0;
  const double max_time = 1e7;  // [s], plant time and wall time
  app.add_option("--bus", bus_spec, "can:IFACE, e.g. can:vcan0")->required();
  app.add_option("--protocol", protocol, "mit (default) or odrive")->check(CLI::IsMember({"mit", "odrive"}));
  app.add_option("--motor-ids", motor_ids,
                 "MIT motor ids (1..255, != --host-id) / ODrive node ids (0..63) of joints 1,2 (default 1,2)")
      ->delimiter(',')
      ->expected(2)
      ->check(integer_in(0, 255));
  app.add_option("--host-id", host_id, "MIT host (master) id the replies go to (default 0)")
      ->check(integer_in(0, 0x7FF));
  app.add_option("--limits", limits_name, "MIT range preset: ak80-9 (T +-18) or ak70-10 (T +-25)")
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
  app.add_option("--q0", q0, "initial joint angles [rad] (default 0.4,-0.3; --q0=-0.1,0.2 for a leading minus)")
      ->delimiter(',')
      ->expected(2)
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
  app.add_option("--drive-fault-at-s", drive_fault_at,
                 "fault: from this plant time [s] the drive of --drive-fault-joint reports --drive-fault-code "
                 "(MIT: error byte, needs --reply-dlc8; ODrive: axis_error bits, the axis idles)")
      ->check(number_in(0.0, max_time, false, "s", "omit for never"));
  app.add_option("--drive-fault-joint", drive_fault_joint, "joint of --drive-fault-at-s: 0 or 1 (default 0)")
      ->check(integer_in(0, 1));
  app.add_option("--drive-fault-code", drive_fault_code, "code of --drive-fault-at-s (MIT 1..255; ODrive bits)")
      ->check(integer_in(1, UINT32_MAX));
  app.add_option("--watchdog-ms", watchdog_ms, "drive watchdog [ms] (default 25, 0 = off)")
      ->check(integer_in(0, 60'000, "0 = off"));
  app.add_option("--summary", summary_path, "also write the exit summary to this file")
      ->check(CLI::Validator(
          [](std::string& s) { return s.empty() ? std::string("\"\"; allowed: a file path") : std::string(); },
          "PATH"));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // every usage error is exit code 2
  }

  if (bus_spec.rfind("can:", 0) != 0 || bus_spec.size() <= 4 || bus_spec.size() > 4 + 15) {
    std::fprintf(stderr, "sslbpinn-plant: --bus '%s': allowed: can:IFACE with IFACE 1 to 15 characters (e.g. can:vcan0)\n",
                 bus_spec.c_str());
    return 2;
  }
  const std::string iface = bus_spec.substr(4);

  sslbpinn::sim::CanPlantConfig cfg;
  cfg.protocol = protocol == "odrive" ? sslbpinn::hal::MotorProtocol::odrive : sslbpinn::hal::MotorProtocol::mit;
  if (motor_ids[0] == motor_ids[1]) {
    std::fprintf(stderr, "sslbpinn-plant: motor ids %" PRIu32 ",%" PRIu32 ": the two joints need different ids\n",
                 motor_ids[0], motor_ids[1]);
    return 2;
  }
  for (std::size_t j = 0; j < 2; ++j) {
    cfg.joints[j].motor_id = motor_ids[j];
    cfg.joints[j].q0 = q0[j];
  }
  cfg.host_ids[0] = static_cast<canid_t>(host_id);
  cfg.limits = limits_name == "ak70-10" ? sslbpinn::hal::kAk70_10Limits : sslbpinn::hal::kAk80_9Limits;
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
  cfg.drive_fault_at_s = drive_fault_at;
  cfg.drive_fault_joint = drive_fault_joint;
  cfg.drive_fault_code = drive_fault_code;
  if (const std::string e = sslbpinn::sim::validate(cfg); !e.empty()) {
    std::fprintf(stderr, "sslbpinn-plant: %s\n", e.c_str());
    return 2;
  }

  // Receive only what the host sends to these drives.
  std::vector<canid_t> expected;
  namespace od = sslbpinn::hal::odrive;
  for (std::size_t j = 0; j < cfg.joint_count; ++j) {
    const std::uint32_t id = cfg.joints[j].motor_id;
    if (cfg.protocol_of(j) == sslbpinn::hal::MotorProtocol::mit) {
      expected.push_back(id);
    } else {
      for (const std::uint32_t cmd : {od::kEstop, od::kSetAxisState, od::kSetControllerMode, od::kSetInputTorque,
                                      od::kClearErrors})
        expected.push_back(od::make_id(id, cmd));
      expected.push_back(od::make_id(id, od::kGetEncoderEstimates) | CAN_RTR_FLAG);
    }
  }
  auto bus = sslbpinn::hal::SocketCanBus::open(iface, expected, {.allow_fd = false});
  if (!bus) {
    std::fprintf(stderr,
                 "sslbpinn-plant: --bus can:%s: %s\n"
                 "  (a virtual bus: `sudo ip link add dev %s type vcan && sudo ip link set %s up`; on a kernel "
                 "without CAN use tests/hil/vcan_vm.sh)\n",
                 iface.c_str(), bus.error().message.c_str(), iface.c_str(), iface.c_str());
    return 1;
  }

  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  sslbpinn::sim::CanPlant plant(*bus, cfg);
  const std::int64_t start = sslbpinn::hal::monotonic_now_ns();
  const std::int64_t end = duration > 0.0 ? start + static_cast<std::int64_t>(duration * 1e9) : INT64_MAX;
  std::fprintf(stderr, "sslbpinn-plant: %s on %s, %s, %g Hz, T range +-%g N m\n", protocol.c_str(),
               iface.c_str(), lockstep ? "lock step" : "real time", rate, cfg.limits.t_max);
  while (!g_stop.load()) {
    const std::int64_t now = sslbpinn::hal::monotonic_now_ns();
    if (now >= end) break;
    plant.service(now);
    (void)bus->wait_readable_until(std::min(plant.next_deadline_ns(now), end));
  }
  const std::string summary = plant.summary();
  std::fputs(summary.c_str(), stdout);
  std::fflush(stdout);
  if (!summary_path.empty()) std::ofstream(summary_path) << summary;
  return 0;
}
