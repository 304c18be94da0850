// Host-side checker of the HIL tracking tests (sslbpinn-plant --lockstep + sslbpinn-hil-driver on
// vcan): decodes the candump log and compares the driver's closed loop with the in-process one.
//
// usage: hil_tracking_check --protocol mit|odrive [--stop-after-s S | --error-frame-at-s S] [--mode MODE]
//        (run in the result directory: candump.log, hil_driver.txt, ticks.csv, weights.txt,
//         plant.summary)
// Checks: every log line parses; only the documented frames (MIT: DLC-8 commands and
// enter/exit frames to motor ids 1, 2, DLC-6/8 replies to host id 0 naming the motor; ODrive:
// node << 5 | cmd with Clear_Errors 0x018, Set_Axis_State 0x007, Set_Controller_Mode 0x00B,
// Set_Input_Torque 0x00E from the host and Heartbeat 0x001, Encoder_Estimates 0x009 from the
// axes, each with its DLC); each command has exactly one reply before the next command to that
// drive; the torques on the wire are the driver's; 1000 +- 2 % commands per second per motor;
// the driver's and the plant's counters; the weights are the seeded ones; and the tracking RMS
// is within 10 % of the in-process simulation with the same weights and no noise. With
// --stop-after-s: the plant's silence from S on is seen as stale joints and missing replies. With
// --error-frame-at-s: the plant's bus-off error frame at S puts the driver's bus off, and the
// driver sends no torque command after it (no stale-command backlog).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "candump_log.hpp"
#include "hil_reference.hpp"
#include "sslbpinn/hal/mit_codec.hpp"

namespace {

using namespace sslbpinn;
using hil::CandumpRecord;

int g_failures = 0;
void check(bool ok, const std::string& what) {
  if (!ok) {
    ++g_failures;
    std::fprintf(stderr, "hil_tracking_check: FAIL: %s\n", what.c_str());
  }
}

std::map<std::string, std::string> read_kv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(f, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}
double num(const std::map<std::string, std::string>& kv, const std::string& key) {
  const auto it = kv.find(key);
  if (it == kv.end()) throw std::runtime_error("missing key '" + key + "'");
  return std::stod(it->second);
}

struct TickRow {
  core::Vec<2> q, tau;
  unsigned fresh{0};
};

std::vector<TickRow> read_ticks(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  std::string line;
  std::getline(f, line);  // header
  std::vector<TickRow> rows;
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    if (v.size() != 10) throw std::runtime_error("ticks.csv: bad row '" + line + "'");
    rows.push_back({core::Vec<2>(v[1], v[2]), core::Vec<2>(v[5], v[6]), static_cast<unsigned>(v[7])});
  }
  return rows;
}

std::int64_t pct(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

struct MotorTraffic {
  std::vector<std::int64_t> cmd_times;  // torque commands, in order
  std::vector<double> cmd_torque;
  std::size_t replies{0}, unanswered{0}, extra_replies{0}, in_window_unsolicited{0};
  std::vector<std::int64_t> heartbeat_times;
  std::size_t enter{0}, exit{0};
  bool outstanding{false};
  std::int64_t outstanding_tx{0};
  std::vector<std::int64_t> rtt_ns;
  std::int64_t last_reply_ns{0};
};

int run(int argc, char** argv) {
  std::string protocol;
  double stop_after = -1.0, error_at = -1.0;
  const char* env_mode = std::getenv("HIL_MODE");
  std::string mode = env_mode != nullptr ? env_mode : "native";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view a = argv[i];
    if (a == "--protocol") {
      protocol = argv[i + 1];
    } else if (a == "--stop-after-s") {
      stop_after = std::stod(argv[i + 1]);
    } else if (a == "--error-frame-at-s") {
      error_at = std::stod(argv[i + 1]);
    } else if (a == "--mode") {
      mode = argv[i + 1];
    } else {
      throw std::invalid_argument("unknown argument " + std::string(a));
    }
  }
  if (protocol != "mit" && protocol != "odrive") throw std::invalid_argument("--protocol mit|odrive is required");
  const bool mit = protocol == "mit";
  const bool fault = stop_after >= 0.0;
  const bool bus_off_fault = error_at >= 0.0;

  const auto drv = read_kv("hil_driver.txt");
  const auto plant = read_kv("plant.summary");
  const std::vector<TickRow> ticks = read_ticks("ticks.csv");
  const auto n_ticks = static_cast<std::size_t>(num(drv, "ticks"));
  const double rate = num(drv, "rate_hz");
  const double dt = 1.0 / rate;
  const double t_max = num(drv, "t_max");
  check(ticks.size() == n_ticks, "ticks.csv has " + std::to_string(ticks.size()) + " rows, driver reports " +
                                     std::to_string(n_ticks));
  check(static_cast<double>(n_ticks) * dt >= (fault || bus_off_fault ? 0.5 : 10.0) - 1e-9, "run shorter than required");
  // Commands on the wire: one per tick, up to the bus-off in that fault test.
  const std::size_t n_cmds = bus_off_fault ? static_cast<std::size_t>(std::llround(error_at * rate)) : n_ticks;

  // Weights: exactly the seeded draw.
  {
    const hil::Controller2::Weights w = hil::seeded_weights(0);
    std::ifstream f("weights.txt");
    std::vector<double> got;
    for (double x; f >> x;) got.push_back(x);
    const std::vector<double> want = hil::flatten(w);
    check(got == want, "weights.txt is not mt19937_64(0) U(-1,1) drawn M, C, F (" + std::to_string(got.size()) +
                           " values, expected " + std::to_string(want.size()) + ")");
  }

  // ---------------------------------------------------------------- candump log
  const hil::CandumpLog log = hil::read_candump_log("candump.log");
  for (const auto& e : log.errors)
    check(false, "candump.log line " + std::to_string(e.line) + " '" + e.text + "': " + e.message);
  hal::MitLimits lim = hal::kAk80_9Limits;
  lim.t_min = -t_max;
  lim.t_max = t_max;
  std::map<std::uint32_t, MotorTraffic> m;  // by motor id / node id 1, 2
  m[1];
  m[2];
  std::size_t unexpected = 0, layout_errors = 0;
  std::string first_unexpected;
  auto bad = [&](const CandumpRecord& r, std::size_t& counter) {
    if (first_unexpected.empty()) first_unexpected = hil::format_candump_frame(r);
    ++counter;
  };
  std::int64_t first_cmd = -1, last_cmd = -1;
  for (const CandumpRecord& r : log.records) {
    if (r.error || r.extended || r.fd || r.rtr) {
      bad(r, unexpected);
      continue;
    }
    if (mit) {
      if (r.id == 1 || r.id == 2) {
        MotorTraffic& t = m[r.id];
        if (r.len != 8) {
          bad(r, layout_errors);
          continue;
        }
        const hal::CanFrame f = hal::CanFrame::classic(r.id, r.data());
        const hal::mit::Special s = hal::mit::special_of(f);
        if (s == hal::mit::Special::enter_motor_mode) {
          ++t.enter;
        } else if (s == hal::mit::Special::exit_motor_mode) {
          ++t.exit;
        } else if (s == hal::mit::Special::none) {
          const auto d = hal::mit::decode_command(f, r.id, lim);
          if (!d.ok() || d.value.kp != 0.0 || d.value.kd != 0.0) {
            bad(r, layout_errors);
            continue;
          }
          t.cmd_times.push_back(r.time_ns);
          t.cmd_torque.push_back(d.value.t);
          if (first_cmd < 0) first_cmd = r.time_ns;
          last_cmd = r.time_ns;
        } else {
          bad(r, unexpected);  // set-zero is never sent by the driver
          continue;
        }
        if (t.outstanding) ++t.unanswered;
        t.outstanding = true;
        t.outstanding_tx = r.time_ns;
      } else if (r.id == 0) {
        if ((r.len != 6 && r.len != 8) || (r.bytes[0] != 1 && r.bytes[0] != 2)) {
          bad(r, layout_errors);
          continue;
        }
        MotorTraffic& t = m[r.bytes[0]];
        if (!t.outstanding) {
          ++t.extra_replies;
          continue;
        }
        t.outstanding = false;
        ++t.replies;
        t.rtt_ns.push_back(r.time_ns - t.outstanding_tx);
        t.last_reply_ns = r.time_ns;
      } else {
        bad(r, unexpected);
      }
      continue;
    }
    // ODrive CAN Simple 0.6.
    const std::uint32_t node = r.id >> 5U, cmd = r.id & 0x1FU;
    if (node != 1 && node != 2) {
      bad(r, unexpected);
      continue;
    }
    MotorTraffic& t = m[node];
    auto need_len = [&](std::uint8_t len) {
      if (r.len == len) return true;
      bad(r, layout_errors);
      return false;
    };
    switch (cmd) {
      case 0x00E: {  // Set_Input_Torque
        if (!need_len(4)) break;
        float v = 0.0F;
        std::memcpy(&v, r.bytes.data(), 4);
        t.cmd_times.push_back(r.time_ns);
        t.cmd_torque.push_back(static_cast<double>(v));
        if (first_cmd < 0) first_cmd = r.time_ns;
        last_cmd = r.time_ns;
        if (t.outstanding) ++t.unanswered;
        t.outstanding = true;
        t.outstanding_tx = r.time_ns;
        break;
      }
      case 0x009:  // Get_Encoder_Estimates
        if (!need_len(8)) break;
        if (t.outstanding) {
          t.outstanding = false;
          ++t.replies;
          t.rtt_ns.push_back(r.time_ns - t.outstanding_tx);
          t.last_reply_ns = r.time_ns;
        } else if (first_cmd >= 0 && r.time_ns <= last_cmd) {
          ++t.in_window_unsolicited;
        } else {
          ++t.extra_replies;  // idle stream before the first / after the last torque command
        }
        break;
      case 0x001:  // Heartbeat
        if (!need_len(8)) break;
        t.heartbeat_times.push_back(r.time_ns);
        break;
      case 0x018: (void)need_len(1); ++t.enter; break;  // Clear_Errors
      case 0x007: (void)need_len(4); break;             // Set_Axis_State
      case 0x00B: (void)need_len(8); break;             // Set_Controller_Mode
      default: bad(r, unexpected); break;
    }
  }
  for (auto& [id, t] : m) {
    if (t.outstanding) ++t.unanswered;
  }
  check(unexpected == 0, std::to_string(unexpected) + " unexpected frame(s), first " + first_unexpected);
  check(layout_errors == 0, std::to_string(layout_errors) + " frame(s) with a wrong layout, first " + first_unexpected);

  std::vector<std::int64_t> all_rtt;
  const std::size_t answered_ticks =
      fault ? static_cast<std::size_t>(std::llround(stop_after * rate)) - 1 : n_ticks;
  for (auto& [id, t] : m) {
    const std::string who = (mit ? "motor " : "axis ") + std::to_string(id);
    check(t.cmd_times.size() == n_cmds, who + ": " + std::to_string(t.cmd_times.size()) +
                                            " torque commands in the log, expected " + std::to_string(n_cmds));
    if (mit) {
      check(t.enter == 1 && t.exit == 1, who + ": " + std::to_string(t.enter) + " enter / " + std::to_string(t.exit) +
                                             " exit frames, expected 1 / 1");
      // enter + commands + exit, each answered once (in the fault test the silence starts inside).
      const std::size_t want_replies = fault ? 1 + answered_ticks : n_cmds + 2;
      check(t.replies == want_replies, who + ": " + std::to_string(t.replies) + " replies, expected " +
                                           std::to_string(want_replies));
      check(fault || t.unanswered == 0, who + ": " + std::to_string(t.unanswered) + " frame(s) without a reply");
    } else {
      check(t.enter >= 1, who + ": no Clear_Errors in the enable sequence");
      check(t.replies == (bus_off_fault ? n_cmds : answered_ticks), who + ": " + std::to_string(t.replies) + " estimates answering a round, "
                                             "expected " + std::to_string(answered_ticks));
      check(t.in_window_unsolicited == 0, who + ": " + std::to_string(t.in_window_unsolicited) +
                                              " estimate(s) not answering a torque command during control");
      if (!fault && !bus_off_fault) {
        // During control (first to last torque command) heartbeats come every 100 ms.
        const auto hb = static_cast<std::size_t>(std::count_if(
            t.heartbeat_times.begin(), t.heartbeat_times.end(),
            [&](std::int64_t x) { return x >= first_cmd && x <= last_cmd; }));
        const std::size_t want_hb = n_ticks / 100;
        check(hb + 1 >= want_hb && hb <= want_hb + 1, who + ": " + std::to_string(hb) +
                                                          " heartbeats during control, expected about " +
                                                          std::to_string(want_hb) + " (every 100 ms)");
      }
    }
    check(t.extra_replies <= (mit ? 0U : 1000U), who + ": " + std::to_string(t.extra_replies) + " unsolicited replies");
    // The torques on the wire are the driver's, to the protocol's resolution.
    const double q = mit ? hal::mit::quantum(lim.t_min, lim.t_max, 12) : 1e-5;
    std::size_t wrong = 0;
    for (std::size_t k = 0; k < std::min(t.cmd_torque.size(), ticks.size()); ++k) {
      const double want = std::clamp(ticks[k].tau(static_cast<Eigen::Index>(id - 1)), -t_max, t_max);
      if (std::abs(t.cmd_torque[k] - want) > q * (1.0 + 1e-9) + 1e-6 * std::abs(want)) ++wrong;
    }
    check(wrong == 0, who + ": " + std::to_string(wrong) + " commands whose torque is not the driver's tau");
    // Command rate over the whole run and per full second.
    if (t.cmd_times.size() > 1) {
      const double span = static_cast<double>(t.cmd_times.back() - t.cmd_times.front()) * 1e-9;
      const double r = static_cast<double>(t.cmd_times.size() - 1) / span;
      check(std::abs(r - rate) <= 0.02 * rate, who + ": " + std::to_string(r) + " commands/s");
      std::size_t lo = SIZE_MAX, hi = 0;
      for (std::int64_t s0 = t.cmd_times.front(); s0 + 1'000'000'000 <= t.cmd_times.back(); s0 += 1'000'000'000) {
        const auto b = static_cast<std::size_t>(
            std::lower_bound(t.cmd_times.begin(), t.cmd_times.end(), s0 + 1'000'000'000) -
            std::lower_bound(t.cmd_times.begin(), t.cmd_times.end(), s0));
        lo = std::min(lo, b);
        hi = std::max(hi, b);
      }
      if (hi > 0) {
        check(static_cast<double>(lo) >= 0.98 * rate && static_cast<double>(hi) <= 1.02 * rate,
              who + ": commands per second between " + std::to_string(lo) + " and " + std::to_string(hi));
      }
      std::printf("%s: %zu commands, %.2f/s (per second %zu..%zu), %zu replies, rtt (log) p50 %.1f us p99 %.1f us "
                  "max %.1f us\n",
                  who.c_str(), t.cmd_times.size(), r, lo == SIZE_MAX ? 0 : lo, hi, t.replies,
                  static_cast<double>(pct(t.rtt_ns, 0.5)) / 1e3, static_cast<double>(pct(t.rtt_ns, 0.99)) / 1e3,
                  static_cast<double>(pct(t.rtt_ns, 1.0)) / 1e3);
    }
    all_rtt.insert(all_rtt.end(), t.rtt_ns.begin(), t.rtt_ns.end());
  }
  if (fault) {
    // Nothing from the plant after the silence began: the last reply precedes command #answered+1.
    for (auto& [id, t] : m) {
      if (t.cmd_times.size() > answered_ticks)
        check(t.last_reply_ns < t.cmd_times[answered_ticks], "frames from drive " + std::to_string(id) +
                                                                 " after --stop-after-s");
    }
  }

  // ---------------------------------------------------------------- counters
  auto zero = [&](const char* key) { check(num(drv, key) == 0.0, std::string("driver ") + key + " = " + drv.at(key)); };
  for (const char* k : {"duplicate_replies", "wrong_id", "unknown_motor", "malformed", "out_of_range", "tx_queue_full",
                        "tx_errors", "bus_unexpected", "bus_rx_overflow"})
    zero(k);
  for (const char* k : {"bus_error_frames", "bus_off"}) {
    const double want = bus_off_fault ? 1.0 : 0.0;
    check(num(drv, k) == want, std::string("driver ") + k + " = " + drv.at(k) + ", expected " + std::to_string(want));
  }
  const double want_missing = fault ? 2.0 * static_cast<double>(n_ticks - answered_ticks) : 0.0;
  check(num(drv, "missing_replies") == want_missing,
        "driver missing_replies = " + drv.at("missing_replies") + ", expected " + std::to_string(want_missing));
  check(num(plant, "rounds") == static_cast<double>(n_cmds), "plant rounds = " + plant.at("rounds"));
  if (bus_off_fault) check(num(plant, "fault_error_frames") == 1.0, "plant error frames = " + plant.at("fault_error_frames"));
  check(num(plant, "round_overruns") == 0.0, "plant round_overruns = " + plant.at("round_overruns"));
  check(num(plant, "frames_ignored") == 0.0, "plant frames_ignored = " + plant.at("frames_ignored"));
  check(num(plant, "send_failures") == 0.0, "plant send_failures = " + plant.at("send_failures"));

  // ---------------------------------------------------------------- tracking
  std::vector<core::Vec<2>> qs;
  for (const TickRow& t : ticks) qs.push_back(t.q);
  const double rms = hil::tracking_rms(qs, dt);
  const hil::ReferenceRun ref = hil::in_process_reference(hil::seeded_weights(0), n_ticks, dt, {0.4, -0.3});
  double max_dq = 0.0;
  const std::size_t compare = std::min(fault ? answered_ticks : n_cmds, ticks.size());
  for (std::size_t k = 0; k < compare; ++k) max_dq = std::max(max_dq, (qs[k] - ref.q[k]).cwiseAbs().maxCoeff());
  if (fault) {
    std::size_t stale = 0;
    for (std::size_t k = answered_ticks + 1; k < ticks.size(); ++k) {
      if (ticks[k].fresh == 0 && ticks[k].q == ticks[answered_ticks].q) ++stale;
    }
    check(stale + answered_ticks + 1 == ticks.size(), "after the silence " + std::to_string(stale) +
                                                          " ticks saw stale joints, expected every one");
  } else if (!bus_off_fault) {
    check(std::abs(rms - ref.rms) <= 0.1 * ref.rms, "tracking RMS " + std::to_string(rms) +
                                                        " rad is not within 10 % of the in-process " +
                                                        std::to_string(ref.rms) + " rad");
    check(ref.max_abs_tau <= t_max, "the in-process torques reach " + std::to_string(ref.max_abs_tau) +
                                        " N m, beyond the +-" + std::to_string(t_max) + " N m range");
  }
  std::printf("tracking: RMS %.6f rad over CAN vs %.6f rad in process (%+.2f %%), max |q - q_ref| %.3g rad in the "
              "first %zu ticks, max |tau| %.2f N m (range +-%.0f)\n",
              rms, ref.rms, 100.0 * (rms - ref.rms) / ref.rms, max_dq, compare, ref.max_abs_tau, t_max);
  std::printf("round trip (candump stamps) p50 %.1f us p99 %.1f us max %.1f us; driver (SO_TIMESTAMP rx - send) "
              "p50 %s us p99 %s us max %s us; mode %s\n",
              static_cast<double>(pct(all_rtt, 0.5)) / 1e3, static_cast<double>(pct(all_rtt, 0.99)) / 1e3,
              static_cast<double>(pct(all_rtt, 1.0)) / 1e3, drv.at("rtt_us_p50").c_str(), drv.at("rtt_us_p99").c_str(),
              drv.at("rtt_us_max").c_str(), mode.c_str());
  std::printf("hil_tracking_check %s%s: %zu frames: %s\n", protocol.c_str(),
              fault ? " (stop-after fault)" : (bus_off_fault ? " (bus-off fault)" : ""),
              log.records.size(), g_failures == 0 ? "PASS" : "FAIL");
  return g_failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil_tracking_check: error: %s\n", e.what());
    return 2;
  }
}
