// SPDX-License-Identifier: Apache-2.0
// Host-side checker of the hil.tracking_* tests: sslbpinn-fw drives an arm of any number of joints
// on one or two vcan buses against sslbpinn-plant in lock step (see hil_fw_tracking.sh). It reads
// the configuration the run used (fw.toml), what the firmware says of itself (stats.json, fw.csv)
// and what was on each bus (candump_bus<i>.log), and checks:
//   * every frame on a bus is one the joints on that bus use (MIT: DLC-8 commands and enter/exit
//     frames to their motor ids, DLC-6/8 replies to the bus's host id naming one of them; ODrive:
//     node << 5 | cmd of Clear_Errors, Set_Axis_State, Set_Controller_Mode, Set_Input_Torque from
//     the host and Heartbeat, Encoder_Estimates from the axes), with its DLC;
//   * one torque command per joint per tick (fw.csv's rows), each answered once before the next
//     (MIT: enter, commands and exit; ODrive: an estimate per command), at the loop's rate;
//   * the torques on the wire are fw.csv's tau_<joint>, to the protocol's resolution;
//   * the run ended by its duration, no stale tick, no missing, duplicate or foreign reply;
//   * the tracking error is within 10 % (2 mrad at least) of the same configuration's loop over the in-process arm
//     (no noise, the same weights): the CAN path changes nothing the controller sees;
//   * every torque the loop sent (fw.csv's tau_<joint>, which the wire carries) is within the
//     joint's torque_max from the first command: nothing was clamped;
//   * with the approach on: fw.csv's first rows are the approach, starting at the measured pose at
//     rest, and tracking follows.
//
// usage: hil_fw_tracking_check --seconds S   (run in the result directory)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "candump_log.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"

namespace {

using namespace sslbpinn;
namespace fw = sslbpinn::firmware;

int g_failures = 0;
void check(bool ok, const std::string& what) {
  std::fprintf(stderr, "hil_fw_tracking_check: %s: %s\n", ok ? "ok" : "FAIL", what.c_str());
  if (!ok) ++g_failures;
}

std::string read_all(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// fw.csv: the header's columns and the rows.
struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  [[nodiscard]] std::size_t column(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) throw std::runtime_error("fw.csv: no column '" + name + "'");
    return static_cast<std::size_t>(it - columns.begin());
  }
};
Csv read_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  Csv c;
  std::string line, cell;
  std::getline(f, line);
  for (std::stringstream ss(line); std::getline(ss, cell, ',');) c.columns.push_back(cell);
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    for (std::stringstream ss(line); std::getline(ss, cell, ',');) v.push_back(std::strtod(cell.c_str(), nullptr));
    if (v.size() != c.columns.size()) throw std::runtime_error("fw.csv: bad row '" + line + "'");
    c.rows.push_back(std::move(v));
  }
  return c;
}

// What one drive did on its bus.
struct Drive {
  std::vector<std::int64_t> cmd_times;
  std::vector<double> cmd_torque;  // motor side
  std::size_t replies = 0, unanswered = 0, unsolicited = 0, overlapped = 0, enter = 0, exit = 0;
  std::size_t pending = 0;  // frames sent and not yet answered (the stop's disable follows its zero torque at once)
};

// RMS of |e| over the ticks the controller ran, as sslbpinn-fw's rms_e.
class ErrorSink final : public fw::TickSink {
 public:
  void record(const fw::TickRecord& r) noexcept override {
    if (!r.stepped) return;
    const double e = fw::joint_norm(r.e, r.joints);
    sum += e * e;
    ++n;
  }
  double sum = 0.0;
  long n = 0;
};

// The same configuration's loop over the in-process arm, on a virtual clock, without noise.
double in_process_rms(fw::FwConfig c, double seconds) {
  c.bus.interface = "sim";
  c.buses.clear();
  for (fw::JointConfig& j : c.joints) j.bus.clear();
  c.runtime.simulation.noise = false;
  c.loop.duration = seconds;
  hal::VirtualClock clock(1'000'000'000);
  const std::unique_ptr<hal::JointActuators> arm = fw::make_sim_actuators(c, clock, c.weights.seed);
  ErrorSink sink;
  const std::unique_ptr<fw::ControlLoop> loop = fw::make_control_loop(c, *arm, clock, fw::LoopOptions{.sink = &sink});
  loop->set_weights(fw::draw_initial_weights(c.weights.seed, c.weights.init_bound, static_cast<int>(c.joints.size()),
                                             c.runtime.controller.gravity_net));
  fw::LoopRequests rq;
  if (loop->enable()) loop->run(rq);
  return std::sqrt(sink.sum / static_cast<double>(sink.n));
}

int run(int argc, char** argv) {
  double seconds = 0.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--seconds") {
      seconds = std::stod(argv[i + 1]);
    } else {
      throw std::invalid_argument(std::string("unknown argument ") + argv[i]);
    }
  }
  if (!(seconds > 0.0)) throw std::invalid_argument("--seconds S is required");

  const fw::FwConfig cfg = fw::load_fw_config("fw.toml");
  const std::vector<fw::ArmBus> buses = fw::arm_buses(cfg);
  const Csv csv = read_csv("fw.csv");
  const nlohmann::json stats = nlohmann::json::parse(read_all("stats.json"));
  const std::size_t ticks = csv.rows.size();
  const double rate = cfg.loop.rate;

  check(stats["safe_stop_reason"] == "shutdown", "the run ended by its duration (" +
                                                     stats["safe_stop_reason"].get<std::string>() + ")");
  check(stats["ticks"].get<std::size_t>() == ticks, "fw.csv has a row for each of the " +
                                                        std::to_string(stats["ticks"].get<std::size_t>()) + " ticks");
  check(std::abs(static_cast<double>(ticks) - seconds * rate) <= 0.01 * seconds * rate,
        std::to_string(ticks) + " ticks for " + std::to_string(seconds) + " s at " + std::to_string(rate) + " Hz");
  check(stats["stale_ticks"] == 0, "no stale tick (" + stats["stale_ticks"].dump() + ")");
  const nlohmann::json& counters = stats["backend"];
  for (const char* k : {"missing_replies", "duplicate_replies", "late_replies", "wrong_id", "unknown_motor", "malformed",
                        "out_of_range", "tx_queue_full", "tx_errors", "drive_faults"})
    check(counters.value(k, -1) == 0, std::string("sslbpinn-fw ") + k + " = " + counters.value(k, nlohmann::json(-1)).dump());

  for (std::size_t b = 0; b < buses.size(); ++b) {
    const std::string file = "candump_bus" + std::to_string(b) + ".log";
    const hil::CandumpLog log = hil::read_candump_log(file);
    for (const auto& e : log.errors) check(false, file + " line " + std::to_string(e.line) + ": " + e.message);
    std::map<std::uint32_t, std::size_t> mit, odrive;  // motor / node id -> joint
    for (std::size_t j : buses[b].joints)
      (cfg.joints[j].protocol == hal::MotorProtocol::mit ? mit : odrive)[cfg.joints[j].motor_id] = j;
    std::map<std::size_t, Drive> d;
    std::size_t foreign = 0;
    std::string first_foreign;
    const auto bad = [&](const hil::CandumpRecord& r) {
      if (foreign++ == 0) first_foreign = hil::format_candump_frame(r);
    };
    for (const hil::CandumpRecord& r : log.records) {
      if (r.error || r.extended || r.fd || r.rtr) {
        bad(r);
        continue;
      }
      if (const auto m = mit.find(r.id); m != mit.end()) {
        const fw::JointConfig& jc = cfg.joints[m->second];
        Drive& t = d[m->second];
        const hal::CanFrame f = hal::CanFrame::classic(r.id, r.data());
        const hal::mit::Special s = r.len == 8 ? hal::mit::special_of(f) : hal::mit::Special::none;
        if (r.len != 8) {
          bad(r);
          continue;
        }
        if (s == hal::mit::Special::enter_motor_mode) {
          ++t.enter;
        } else if (s == hal::mit::Special::exit_motor_mode) {
          ++t.exit;
        } else if (s == hal::mit::Special::none) {
          if (t.pending > 0) ++t.overlapped;  // lock step: a command only once the previous one is answered
          const auto c = hal::mit::decode_command(f, r.id, jc.limits);
          if (!c.ok() || c.value.kp != 0.0 || c.value.kd != 0.0) {
            bad(r);
            continue;
          }
          t.cmd_times.push_back(r.time_ns);
          t.cmd_torque.push_back(c.value.t);
        } else {
          bad(r);
          continue;
        }
        ++t.pending;
        continue;
      }
      if (r.id == buses[b].host_id && (r.len == 6 || r.len == 8) && mit.count(r.bytes[0]) != 0) {
        Drive& t = d[mit[r.bytes[0]]];
        if (t.pending == 0) {
          ++t.unsolicited;
          continue;
        }
        --t.pending;
        ++t.replies;
        continue;
      }
      const auto o = odrive.find(r.id >> 5U);
      if (o == odrive.end()) {
        bad(r);
        continue;
      }
      Drive& t = d[o->second];
      const std::uint32_t cmd = r.id & 0x1FU;
      const std::map<std::uint32_t, std::uint8_t> dlc = {{0x00E, 4}, {0x009, 8}, {0x001, 8},
                                                         {0x018, 1}, {0x007, 4}, {0x00B, 8}};
      const auto want = dlc.find(cmd);
      if (want == dlc.end() || want->second != r.len) {
        bad(r);
        continue;
      }
      if (cmd == 0x00E) {  // Set_Input_Torque
        float v = 0.0F;
        std::memcpy(&v, r.bytes.data(), 4);
        t.cmd_times.push_back(r.time_ns);
        t.cmd_torque.push_back(static_cast<double>(v));
        if (t.pending > 0) ++t.overlapped;
        t.pending = 1;  // answered by the next estimate
      } else if (cmd == 0x009 && t.pending > 0) {  // the estimate answering the round
        t.pending = 0;
        ++t.replies;
      }
    }
    check(foreign == 0, file + ": " + std::to_string(foreign) + " frame(s) no joint on this bus uses, first " +
                            first_foreign);

    for (std::size_t j : buses[b].joints) {
      const fw::JointConfig& jc = cfg.joints[j];
      Drive& t = d[j];
      t.unanswered = t.pending;
      const bool is_mit = jc.protocol == hal::MotorProtocol::mit;
      const std::string who = jc.name + " (" + std::string(fw::to_string(jc.protocol)) + " " +
                              std::to_string(jc.motor_id) + " on " + buses[b].interface + ")";
      check(t.cmd_times.size() == ticks, who + ": " + std::to_string(t.cmd_times.size()) + " torque commands for " +
                                             std::to_string(ticks) + " ticks");
      if (is_mit) {
        check(t.enter == 1 && t.exit == 1, who + ": " + std::to_string(t.enter) + " enter and " +
                                               std::to_string(t.exit) + " exit frames, expected one each");
        check(t.replies == ticks + 2 && t.unanswered == 0 && t.unsolicited == 0 && t.overlapped == 0,
              who + ": " + std::to_string(t.replies) + " replies for " + std::to_string(ticks) + " commands + enter + exit, " +
                  std::to_string(t.unanswered) + " unanswered, " + std::to_string(t.unsolicited) + " unsolicited, " +
                  std::to_string(t.overlapped) + " commands sent before the previous one was answered");
      } else {
        check(t.replies == ticks && t.unanswered == 0 && t.overlapped == 0,
              who + ": " + std::to_string(t.replies) + " estimates answering " + std::to_string(ticks) + " commands, " +
                  std::to_string(t.unanswered) + " unanswered, " + std::to_string(t.overlapped) +
                  " commands sent before the previous one was answered");
      }
      // The torques on the wire are the loop's, through the joint's mapping and the drive's range.
      const std::size_t col = csv.column("tau_" + jc.name);
      const double q = is_mit ? hal::mit::quantum(jc.limits.t_min, jc.limits.t_max, 12) : 1e-5;
      std::size_t wrong = 0;
      for (std::size_t k = 0; k < std::min(ticks, t.cmd_torque.size()); ++k) {
        const double motor = jc.sign * csv.rows[k][col] / jc.gear_ratio;
        const double limit = jc.torque_max / jc.gear_ratio;
        const double want = is_mit ? std::clamp(motor, std::max(jc.limits.t_min, -limit), std::min(jc.limits.t_max, limit))
                                   : std::clamp(motor, -limit, limit);
        if (std::abs(t.cmd_torque[k] - want) > q * (1.0 + 1e-9) + 1e-6 * std::abs(want) + 1e-8) ++wrong;
      }
      check(wrong == 0, who + ": " + std::to_string(wrong) + " commands whose torque is not fw.csv's tau_" + jc.name);
      if (t.cmd_times.size() > 1) {
        const double span = static_cast<double>(t.cmd_times.back() - t.cmd_times.front()) * 1e-9;
        const double r = static_cast<double>(t.cmd_times.size() - 1) / span;
        check(std::abs(r - rate) <= 0.02 * rate, who + ": " + std::to_string(r) + " commands/s");
      }
    }
  }

  // No torque clamped: the loop's own torques within the limits from the first tick.
  for (const fw::JointConfig& jc : cfg.joints) {
    const std::size_t col = csv.column("tau_" + jc.name);
    double peak = 0.0;
    for (const std::vector<double>& row : csv.rows) peak = std::max(peak, std::abs(row[col]));
    check(peak < jc.torque_max, jc.name + ": peak |tau| " + std::to_string(peak) + " N m within torque_max " +
                                    std::to_string(jc.torque_max) + " N m");
  }
  if (cfg.runtime.trajectory.approach.value_or(true) && cfg.runtime.trajectory.source != fw::TrajectorySource::hold) {
    const std::size_t a = csv.column("approach");
    std::size_t n = 0;
    while (n < ticks && csv.rows[n][a] == 1.0) ++n;
    std::size_t later = 0;
    for (std::size_t k = n; k < ticks; ++k) later += csv.rows[k][a] != 0.0 ? 1U : 0U;
    check(n > 0 && n < ticks && later == 0, "the approach is fw.csv's first " + std::to_string(n) + " rows, then " +
                                                std::to_string(ticks - n) + " rows of tracking (" +
                                                std::to_string(later) + " approach rows after them)");
    bool at_pose = true;
    for (const fw::JointConfig& jc : cfg.joints)
      at_pose = at_pose && std::abs(csv.rows[0][csv.column("q_d_" + jc.name)] - csv.rows[0][csv.column("q_" + jc.name)]) < 1e-6;
    check(at_pose, "the approach starts at the measured pose");
  }

  const double rms = stats["rms_e"].get<double>();
  const double ref = in_process_rms(cfg, static_cast<double>(ticks) / rate);
  // Within 10 %, or 2 mrad where the error is that small: the drives' readings are quantized (an
  // MIT velocity to 0.024 rad/s over +-50 rad/s), which the in-process arm's are not.
  check(std::abs(rms - ref) <= std::max(0.1 * ref, 0.002),
        "tracking RMS |e| " + std::to_string(rms) + " rad over CAN within 10 % (or 2 mrad) of " + std::to_string(ref) +
            " rad in process");
  std::printf("hil_fw_tracking_check: %zu joints on %zu bus(es), %zu ticks, RMS |e| %.5f rad over CAN, %.5f rad in "
              "process (%+.2f %%): %s\n",
              cfg.joints.size(), buses.size(), ticks, rms, ref, 100.0 * (rms - ref) / ref,
              g_failures == 0 ? "PASS" : "FAIL");
  return g_failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil_fw_tracking_check: error: %s\n", e.what());
    return 2;
  }
}
