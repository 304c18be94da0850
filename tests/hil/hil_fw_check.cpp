// SPDX-License-Identifier: Apache-2.0
// Host-side checker of the hil.fw_* tests: sslbpinn-fw against sslbpinn-plant on vcan with one
// fault (see hil_fw_faults.sh). It reads what the firmware says of itself (stats.json, fw.log,
// fw.csv, its exit status) and checks it against what was on the bus (candump.log).
//
// usage: hil_fw_check --scenario kill_restart|delay|delay_short|bus_off|bus_off_unit|bus_off_unit_nocap|crash
//                     --protocol mit|odrive --seconds S
//        (run in the result directory)
//
// The bus is read as rounds: one torque command per joint per tick while running, so round i of
// a run segment (enable .. disable) is the firmware's tick i after that enable. This ties the
// ticks in the stats JSON to the frames:
//   * the plant killed, or its replies delayed past the deadline: the last round answered in time
//     is a; the tick that read its answer, a + 1, is the last with fresh feedback. The stop tick
//     must be the segment's last round (its torque is zero), and the reaction time in ticks is
//     stop - (a + 1): stale_ticks + 1 = 4 here, within the 5 the firmware promises.
//   * replies delayed 2.5 ms (delay_short), within the stale budget: the two reads after the onset
//     find nothing, then each read gets a reply 3 periods old; every round the bus shows
//     unanswered is a stale tick (2 missing replies), at most 10 in all; no stop, the run ends
//     with its duration.
//   * bus-off: the error frame follows round c - 1; tick c reads it and stops (reaction 1) and no
//     torque command goes out after the error frame; the TX-queue flush took the link down, then up
//     (link.log). Under the unit's restrictions (bus_off_unit) the same, and the sandbox's report
//     shows them applied; without CAP_NET_ADMIN (bus_off_unit_nocap) the flush fails saying what is
//     missing and the link stays up.
//   * crash: the test build dies of SIGSEGV writing joint 1's command of round 1000; on the bus,
//     after joint 0's command of that round, come zero torque for both joints and both disables,
//     then nothing more from the host, and no statistics exist.
//   * plant restarted (kill_restart): no frame to the drives between the stop's disable and the
//     re-enable (SIGUSR1, a marker frame on the bus), though the new plant was up for 0.3 s; after
//     the re-enable the firmware tracks again.
// Marker frames (ID 0x7F0, one byte) are the guest script's events: 1 plant killed, 2 new plant
// started, 3 re-enable requested.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "candump_log.hpp"
#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"

namespace {

using namespace sslbpinn;
namespace od = hal::odrive;
using nlohmann::json;

int g_failures = 0;
void check(bool ok, const std::string& what) {
  std::fprintf(stderr, "hil_fw_check: %s: %s\n", ok ? "ok" : "FAIL", what.c_str());
  if (!ok) ++g_failures;
}
std::string str(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

constexpr std::uint32_t kMarkerId = 0x7F0;
enum Marker : std::uint8_t { kPlantKilled = 1, kPlantStarted = 2, kReenable = 3 };

// The torque range of tests/hil/config/fw-hil-mit.toml.
constexpr hal::MitLimits kHilLimits{-12.5, 12.5, -50.0, 50.0, -80.0, 80.0, 0.0, 500.0, 0.0, 5.0};
constexpr std::uint32_t kMotorIds[2] = {1, 2};

enum class Kind { torque, enable, disable, host_other, feedback, heartbeat, error, marker, unknown };

struct Event {
  std::int64_t t_ns = 0;
  Kind kind = Kind::unknown;
  int joint = -1;
  double torque = 0.0;
  std::uint8_t marker = 0;
};

int joint_of(std::uint32_t id) {
  for (int j = 0; j < 2; ++j)
    if (kMotorIds[j] == id) return j;
  return -1;
}

Event classify(const hil::CandumpRecord& r, bool mit) {
  Event e;
  e.t_ns = r.time_ns;
  if (r.error) {
    e.kind = Kind::error;
    return e;
  }
  const hal::CanFrame f = hal::CanFrame::classic(r.id, r.data());
  if (r.id == kMarkerId && r.len == 1) {
    e.kind = Kind::marker;
    e.marker = r.bytes[0];
    return e;
  }
  if (mit) {
    if (r.id == 0 && (r.len == 6 || r.len == 8)) {
      e.kind = Kind::feedback;
      e.joint = joint_of(r.bytes[0]);
      return e;
    }
    e.joint = joint_of(r.id);
    if (e.joint < 0 || r.len != 8) return e;
    switch (hal::mit::special_of(f)) {
      case hal::mit::Special::enter_motor_mode: e.kind = Kind::enable; return e;
      case hal::mit::Special::exit_motor_mode: e.kind = Kind::disable; return e;
      case hal::mit::Special::set_zero: e.kind = Kind::host_other; return e;
      case hal::mit::Special::none: break;
    }
    const auto d = hal::mit::decode_command(f, kMotorIds[e.joint], kHilLimits);
    if (d.ok()) {
      e.kind = Kind::torque;
      e.torque = d.value.t;
    }
    return e;
  }
  e.joint = joint_of(od::node_of(r.id));
  if (e.joint < 0) return e;
  const std::uint32_t node = kMotorIds[e.joint];
  switch (od::cmd_of(r.id)) {
    case od::kGetEncoderEstimates: e.kind = Kind::feedback; break;
    case od::kHeartbeat: e.kind = Kind::heartbeat; break;
    case od::kSetInputTorque:
      if (const auto d = od::decode_set_input_torque(f, node); d.ok()) {
        e.kind = Kind::torque;
        e.torque = d.value;
      }
      break;
    case od::kSetAxisState:
      if (const auto d = od::decode_set_axis_state(f, node); d.ok())
        e.kind = d.value == od::kAxisStateIdle ? Kind::disable : Kind::enable;
      break;
    case od::kClearErrors:
    case od::kSetControllerMode: e.kind = Kind::host_other; break;
    default: break;
  }
  return e;
}

// One run segment: the torque rounds between an enable and the following disable.
struct Segment {
  std::size_t enable = 0;   // index of the first enable frame
  std::size_t disable = 0;  // index of the first disable frame after it (events.size() if none)
  std::vector<std::size_t> rounds;  // joint-0 torque frames in between
};

std::vector<Segment> segments(const std::vector<Event>& ev) {
  std::vector<Segment> out;
  std::size_t i = 0;
  while (i < ev.size()) {
    while (i < ev.size() && ev[i].kind != Kind::enable) ++i;
    if (i == ev.size()) break;
    Segment s;
    s.enable = i;
    while (i < ev.size() && ev[i].kind != Kind::disable) {
      if (ev[i].kind == Kind::torque && ev[i].joint == 0) s.rounds.push_back(i);
      ++i;
    }
    s.disable = i;
    out.push_back(s);
    while (i < ev.size() && ev[i].kind == Kind::disable) ++i;  // both joints' disable frames
  }
  return out;
}

// Round k is answered in time when joint 0's feedback arrives before round k + 1 is sent.
bool answered(const std::vector<Event>& ev, const Segment& s, std::size_t k) {
  const std::size_t end = k + 1 < s.rounds.size() ? s.rounds[k + 1] : s.disable;
  for (std::size_t i = s.rounds[k] + 1; i < end; ++i)
    if (ev[i].kind == Kind::feedback && ev[i].joint == 0) return true;
  return false;
}

std::optional<std::size_t> marker(const std::vector<Event>& ev, std::uint8_t m) {
  for (std::size_t i = 0; i < ev.size(); ++i)
    if (ev[i].kind == Kind::marker && ev[i].marker == m) return i;
  return std::nullopt;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// RMS of the CSV column `e` (|e| [rad]) over rows with t in [t0, t1].
double rms_e(const std::string& csv_path, double t0, double t1) {
  std::ifstream f(csv_path);
  if (!f) throw std::runtime_error("cannot open '" + csv_path + "'");
  std::string line;
  std::getline(f, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  const auto col = [&](const char* name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    if (it == cols.end()) throw std::runtime_error(csv_path + ": no column '" + name + "'");
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t ct = col("t"), ce = col("e");
  double sum = 0.0;
  std::size_t n = 0;
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(std::strtod(c.c_str(), nullptr));
    if (v.size() != cols.size() || v[ct] < t0 || v[ct] > t1) continue;
    sum += v[ce] * v[ce];
    ++n;
  }
  return n == 0 ? std::nan("") : std::sqrt(sum / static_cast<double>(n));
}

const json& transition(const json& stats, std::size_t i) {
  static const json none = json::object();
  const json& t = stats["transitions"];
  return i < t.size() ? t[i] : none;
}
bool is(const json& t, const char* from, const char* to, const char* reason) {
  return t.value("from", "") == from && t.value("to", "") == to && t.value("reason", "") == reason;
}
std::string describe(const json& t) { return t.is_null() || t.empty() ? "(none)" : t.dump(); }

// The stale-feedback stop of segment s: checks the ticks against the rounds, returns the reaction.
int check_stale_stop(const std::vector<Event>& ev, const Segment& s, std::int64_t stop_tick, const char* what) {
  std::int64_t last_answered = -1;
  for (std::size_t k = 0; k < s.rounds.size(); ++k)
    if (answered(ev, s, k)) last_answered = static_cast<std::int64_t>(k);
  const auto n = static_cast<std::int64_t>(s.rounds.size());
  check(n > 500, std::string(what) + ": " + std::to_string(n) + " rounds before the stop (> 500: it ran first)");
  check(last_answered >= 0 && last_answered < n - 1,
        std::string(what) + ": rounds answered in time up to round " + std::to_string(last_answered));
  for (std::int64_t k = last_answered + 1; k < n; ++k)
    if (answered(ev, s, static_cast<std::size_t>(k))) {
      check(false, std::string(what) + ": round " + std::to_string(k) + " answered after the fault began");
      break;
    }
  check(stop_tick == n - 1, std::string(what) + ": the stop tick " + std::to_string(stop_tick) +
                                " is the last round before the disable (" + std::to_string(n - 1) + ")");
  const Event& last = ev[s.rounds.back()];
  bool zero = std::abs(last.torque) < 0.05;
  for (std::size_t i = s.rounds.back(); i < s.disable; ++i)
    if (ev[i].kind == Kind::torque) zero = zero && std::abs(ev[i].torque) < 0.05;
  check(zero, std::string(what) + ": the stop tick sent zero torque before the disable (joint 0: " +
                  str(last.torque) + " N m)");
  const std::int64_t reaction = stop_tick - (last_answered + 1);
  check(reaction <= 5, std::string(what) + ": reaction " + std::to_string(reaction) +
                           " ticks after the last fresh feedback (at most 5)");
  check(reaction == 4, std::string(what) + ": reaction = stale_ticks + 1 = 4 ticks, measured " +
                           std::to_string(reaction));
  return static_cast<int>(reaction);
}

// The round whose joint-1 command crashes the test build (see hil_fw_faults.sh).
constexpr std::size_t kCrashRound = 1000;

void check_crash(bool mit, const std::vector<Event>& ev, const std::string& log, int status) {
  check(status == 128 + 11, "exit status " + std::to_string(status) + " (139: the process died of SIGSEGV)");
  check(!std::ifstream("stats.json"), "no stats.json: the process died in the loop");
  check(log.find("crash stop on ") != std::string::npos && log.find("(4 frames to 1 CAN socket)") != std::string::npos,
        "the crash stop was armed with 4 frames for the CAN socket (fw.log)");
  std::vector<std::size_t> host;  // frames to the drives, in bus order
  for (std::size_t i = 0; i < ev.size(); ++i)
    if (ev[i].kind == Kind::torque || ev[i].kind == Kind::enable || ev[i].kind == Kind::disable ||
        ev[i].kind == Kind::host_other)
      host.push_back(i);
  std::size_t first_torque = host.size();
  for (std::size_t h = 0; h < host.size() && first_torque == host.size(); ++h)
    if (ev[host[h]].kind == Kind::torque) first_torque = h;
  // From the first command on: rounds 0..999 of the loop (joint 0, joint 1), joint 0 of round 1000,
  // then the crash handler's four frames.
  const std::size_t loop_frames = 2 * kCrashRound + 1;
  const std::size_t after = host.size() - std::min(host.size(), first_torque);
  check(after == loop_frames + 4, std::to_string(after) + " frames to the drives from the first command (" +
                                      std::to_string(loop_frames) + " from the loop + 4 from the crash handler)");
  if (after != loop_frames + 4) return;
  const auto at = [&](std::size_t k) -> const Event& { return ev[host[first_torque + k]]; };
  std::size_t misordered = 0;
  for (std::size_t k = 0; k < loop_frames; ++k)
    misordered += at(k).kind == Kind::torque && at(k).joint == static_cast<int>(k % 2) ? 0U : 1U;
  check(misordered == 0, std::to_string(misordered) + " of the loop's frames are not the joints' commands in turn");
  const Event& last = at(loop_frames - 1);
  check(last.joint == 0 && std::abs(last.torque) > 0.05,
        "the last command before the crash (joint 0, round 1000) drives the arm: " + str(last.torque) + " N m");
  for (std::size_t j = 0; j < 2; ++j) {
    const Event& zero = at(loop_frames + j);
    const Event& off = at(loop_frames + 2 + j);
    check(zero.kind == Kind::torque && zero.joint == static_cast<int>(j) && std::abs(zero.torque) < 0.05,
          "crash frame " + std::to_string(j) + ": zero torque for joint " + std::to_string(j) + " (" +
              str(zero.torque) + " N m)");
    check(off.kind == Kind::disable && off.joint == static_cast<int>(j),
          "crash frame " + std::to_string(2 + j) + ": the disable of joint " + std::to_string(j) +
              (mit ? " (exit motor mode)" : " (Set_Axis_State idle)"));
  }
  if (mit) {
    // Each MIT drive answers every frame: the replies after the disables show both took them.
    bool replied[2] = {false, false};
    for (std::size_t i = host[first_torque + loop_frames + 3] + 1; i < ev.size(); ++i)
      if (ev[i].kind == Kind::feedback && ev[i].joint >= 0) replied[ev[i].joint] = true;
    check(replied[0] && replied[1], "both drives answered after the disables");
  }
  const char* mode = std::getenv("HIL_MODE");
  if (mode != nullptr && std::string_view(mode) == "vm-icount") {
    const double gap_ms = static_cast<double>(at(loop_frames).t_ns - last.t_ns) * 1e-6;
    check(gap_ms < 1.0, "the crash frames follow the last command within a period: " + str(gap_ms) + " ms");
  }
  std::fprintf(stderr, "hil_fw_check: crash at round %zu -> zero torque and disable from the crash handler\n",
               kCrashRound);
}

// link.log of link-monitor: the "down" / "up" changes of the interface, in order.
std::vector<std::string> link_changes() {
  std::ifstream f("link.log");
  std::vector<std::string> out;
  for (std::string line; std::getline(f, line);) {
    const auto sp = line.rfind(' ');
    if (line != "ready" && sp != std::string::npos) out.push_back(line.substr(sp + 1));
  }
  return out;
}

int run(int argc, char** argv) {
  std::string scenario, protocol;
  double seconds = 0.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view a = argv[i];
    if (a == "--scenario") scenario = argv[i + 1];
    else if (a == "--protocol") protocol = argv[i + 1];
    else if (a == "--seconds") seconds = std::strtod(argv[i + 1], nullptr);
    else throw std::runtime_error("unknown argument " + std::string(a));
  }
  const std::vector<std::string> known = {"kill_restart", "delay", "delay_short", "bus_off",
                                          "bus_off_unit", "bus_off_unit_nocap", "crash"};
  if (std::find(known.begin(), known.end(), scenario) == known.end() || (protocol != "mit" && protocol != "odrive") ||
      !(seconds > 0.0))
    throw std::runtime_error(
        "usage: hil_fw_check --scenario kill_restart|delay|delay_short|bus_off|bus_off_unit|bus_off_unit_nocap|crash "
        "--protocol mit|odrive --seconds S");
  const bool mit = protocol == "mit";

  const std::string log = read_text("fw.log");
  const int status = std::stoi(read_text("fw.status"));
  const hil::CandumpLog dump = hil::read_candump_log("candump.log");
  check(dump.errors.empty(), "candump.log: " + std::to_string(dump.errors.size()) + " malformed lines");
  std::vector<Event> ev;
  std::size_t unknown = 0;
  for (const hil::CandumpRecord& r : dump.records) {
    ev.push_back(classify(r, mit));
    if (ev.back().kind == Kind::unknown) ++unknown;
  }
  check(unknown == 0, std::to_string(unknown) + " frames on the bus that are neither the protocol's nor markers");
  if (scenario == "crash") {
    check_crash(mit, ev, log, status);
    return g_failures == 0 ? 0 : 1;
  }
  const json stats = json::parse(read_text("stats.json"));

  // What every scenario shares.
  const double rate = stats.value("rate_hz", 0.0);
  const auto ticks = stats.value("ticks", std::int64_t{0});
  const auto skipped = stats.value("skipped_periods", std::int64_t{0});
  const double periods = static_cast<double>(ticks + skipped);
  check(rate == 1000.0 && std::abs(periods - seconds * rate) <= 2.0,
        "ticks " + std::to_string(ticks) + " + skipped periods " + std::to_string(skipped) + " = " +
            str(seconds) + " s at " + str(rate) + " Hz");
  for (const char* k : {"latency_us", "compute_us"})
    check(stats.contains(k) && stats[k].contains("p50") && stats[k].contains("p99") && stats[k].contains("max"),
          std::string("stats.json has ") + k + " {p50, p99, max}");
  const json& be = stats["backend"];
  for (const char* k : {"wrong_id", "unknown_motor", "malformed", "out_of_range", "drive_faults"})
    check(be.value(k, std::int64_t{-1}) == 0, std::string("backend.") + k + " = " + std::to_string(be.value(k, std::int64_t{-1})));
  // A reply that misses its tick's deadline (the plant's timing in the VM) is read with the next
  // one: every duplicate is a reply the firmware counted missing. Delayed replies pile up after
  // the stop of the delay scenario, several between two reads.
  if (!scenario.starts_with("delay")) {
    const auto dup = be.value("duplicate_replies", std::int64_t{-1}), miss = be.value("missing_replies", std::int64_t{-1});
    check(dup >= 0 && dup <= miss, "backend.duplicate_replies = " + std::to_string(dup) + ", each a late reply (" +
                                       std::to_string(miss) + " missing)");
  }
  check(is(transition(stats, 0), "init", "enabling", "none") && is(transition(stats, 1), "enabling", "running", "none"),
        "starts init -> enabling -> running: " + describe(transition(stats, 1)));
  const std::vector<Segment> seg = segments(ev);
  const auto tick_of = [&](std::size_t i) { return transition(stats, i).value("tick", std::int64_t{-1}); };

  if (scenario == "kill_restart") {
    const json& stop = transition(stats, 2);
    check(is(stop, "running", "safe-stop", "stale feedback") &&
              stop.value("detail", "").find("no fresh feedback for 4 ticks (limit 3)") != std::string::npos,
          "the kill: running -> safe-stop (stale feedback, 4 ticks): " + describe(stop));
    check(is(transition(stats, 3), "safe-stop", "safe-stop", "stale feedback") &&
              transition(stats, 3).value("detail", "").find("disable not confirmed") != std::string::npos,
          "the dead drives cannot confirm the disable; it stays in safe-stop: " + describe(transition(stats, 3)));
    check(is(transition(stats, 4), "safe-stop", "enabling", "none") &&
              transition(stats, 4).value("detail", "") == "re-enable requested after stale feedback",
          "re-enable only on request: " + describe(transition(stats, 4)));
    check(is(transition(stats, 5), "enabling", "running", "none"), "enabled again: " + describe(transition(stats, 5)));
    check(is(transition(stats, 6), "running", "safe-stop", "shutdown") && stats["transitions"].size() == 7,
          "then runs to the end of the duration: " + describe(transition(stats, 6)));
    check(status == 0 && stats.value("supervisor_state", "") == "safe-stop" && stats.value("safe_stop_reason", "") == "shutdown",
          "exit status " + std::to_string(status) + ", final state " + stats.value("supervisor_state", "") + " (" +
              stats.value("safe_stop_reason", "") + ")");
    check(seg.size() == 2, std::to_string(seg.size()) + " enable..disable segments on the bus (2)");
    if (seg.size() != 2) return 1;
    const int reaction = check_stale_stop(ev, seg[0], tick_of(2), "the kill");
    const auto killed = marker(ev, kPlantKilled), started = marker(ev, kPlantStarted), reenable = marker(ev, kReenable);
    check(killed && started && reenable, "the three markers are on the bus");
    if (!killed || !started || !reenable) return 1;
    check(*killed > seg[0].rounds.back() || !answered(ev, seg[0], seg[0].rounds.size() - 1),
          "the stop follows the kill");
    // No motion until the re-enable: nothing at all goes to the drives from the stop's disable frames
    // until the SIGUSR1, though the new plant was there for at least 0.25 s.
    std::size_t after_disable = seg[0].disable;
    while (after_disable < ev.size() && ev[after_disable].kind == Kind::disable) ++after_disable;
    std::size_t host_frames = 0;
    for (std::size_t i = after_disable; i < *reenable; ++i)
      if (ev[i].kind == Kind::torque || ev[i].kind == Kind::enable || ev[i].kind == Kind::host_other) ++host_frames;
    const double up_s = static_cast<double>(ev[*reenable].t_ns - ev[*started].t_ns) * 1e-9;
    check(*started > after_disable && up_s >= 0.25,
          "the new plant was up " + str(up_s) + " s before the re-enable (>= 0.25 s), after the stop");
    check(host_frames == 0, std::to_string(host_frames) + " frames to the drives between the stop and the re-enable (0)");
    check(seg[1].enable > *reenable, "the enable sequence comes after the re-enable request");
    // After the re-enable: every round answered in time, as many rounds as ticks, and tracking.
    std::size_t late = 0;
    for (std::size_t k = 0; k < seg[1].rounds.size(); ++k) late += answered(ev, seg[1], k) ? 0U : 1U;
    const std::int64_t expect = tick_of(6) - tick_of(5) + 1;
    check(std::llabs(static_cast<std::int64_t>(seg[1].rounds.size()) - expect) <= 1,
          std::to_string(seg[1].rounds.size()) + " rounds after the re-enable for ticks " + std::to_string(tick_of(5)) +
              ".." + std::to_string(tick_of(6)));
    // The last round is the shutdown's zero torque, answered by the drives' exit replies.
    check(late <= 1, std::to_string(late) + " rounds after the re-enable not answered before the next");
    check(stats.value("stale_ticks", std::int64_t{-1}) == reaction,
          "stale_ticks " + std::to_string(stats.value("stale_ticks", std::int64_t{-1})) + " = the stop's stale run " +
              std::to_string(reaction));
    check(be.value("missing_replies", std::int64_t{-1}) == 2 * reaction,
          "missing replies " + std::to_string(be.value("missing_replies", std::int64_t{-1})) + " = 2 joints x " +
              std::to_string(reaction));
    const double e_end = rms_e("fw.csv", seconds - 0.5, seconds);
    check(e_end < 0.05, "tracking again after the re-enable: RMS |e| over the last 0.5 s " + str(e_end) + " rad (< 0.05)");
    std::fprintf(stderr, "hil_fw_check: kill -> safe-stop in %d ticks; %.3f s of new plant without a command; "
                         "re-enable at tick %lld; RMS |e| last 0.5 s %.4f rad\n",
                 reaction, up_s, static_cast<long long>(tick_of(5)), e_end);
  } else if (scenario == "delay") {
    const json& stop = transition(stats, 2);
    check(is(stop, "running", "safe-stop", "stale feedback") &&
              stop.value("detail", "").find("no fresh feedback for 4 ticks (limit 3)") != std::string::npos,
          "replies delayed 5 ms: running -> safe-stop (stale feedback, 4 ticks): " + describe(stop));
    check(stats["transitions"].size() == 3, "no other transition (the delayed replies confirm the disable)");
    check(status == 3 && stats.value("supervisor_state", "") == "safe-stop" &&
              stats.value("safe_stop_reason", "") == "stale feedback",
          "exit status " + std::to_string(status) + " (3: safe stop for a fault), final state " +
              stats.value("supervisor_state", "") + " (" + stats.value("safe_stop_reason", "") + ")");
    check(!seg.empty(), "an enable..disable segment on the bus");
    if (seg.empty()) return 1;
    const int reaction = check_stale_stop(ev, seg[0], tick_of(2), "the delay");
    // The onset is the plant's: from plant time 1.0 s (round 1000 of its lock step).
    const auto n = static_cast<std::int64_t>(seg[0].rounds.size());
    check(std::llabs(n - 1 - reaction - 1000) <= 2, "the delay begins at round " + std::to_string(n - 1 - reaction) +
                                                       " (plant time 1.0 s = round 1000)");
    // The held replies arrive after the stop: none are lost, they are only late.
    std::size_t late_feedback = 0;
    for (std::size_t i = seg[0].disable; i < ev.size(); ++i) late_feedback += ev[i].kind == Kind::feedback ? 1U : 0U;
    check(late_feedback >= 2 * static_cast<std::size_t>(reaction),
          std::to_string(late_feedback) + " late replies arrive after the disable");
    check(stats.value("stale_ticks", std::int64_t{-1}) == reaction, "stale_ticks = " + std::to_string(reaction));
    std::fprintf(stderr, "hil_fw_check: replies delayed past the deadline -> safe-stop in %d ticks\n", reaction);
  } else if (scenario == "delay_short") {
    check(is(transition(stats, 2), "running", "safe-stop", "shutdown") && stats["transitions"].size() == 3,
          "replies delayed 2.5 ms: no stop until the end of the run: " + describe(transition(stats, 2)));
    check(status == 0, "exit status " + std::to_string(status) + " (0)");
    check(seg.size() == 1, "one enable..disable segment");
    if (seg.empty()) return 1;
    // The ticks without fresh feedback are the rounds the bus shows unanswered before the next
    // round: the two at the onset (the first delayed replies are 2.5 ms away), and any the plant's
    // own timing adds later (a reply that misses the next round is read a tick late).
    std::vector<std::size_t> unanswered;
    for (std::size_t k = 0; k + 1 < seg[0].rounds.size(); ++k)
      if (!answered(ev, seg[0], k)) unanswered.push_back(k);
    const std::size_t first_late = unanswered.empty() ? seg[0].rounds.size() : unanswered[0];
    const auto stale = stats.value("stale_ticks", std::int64_t{-1});
    const auto missing = be.value("missing_replies", std::int64_t{-1});
    check(unanswered.size() >= 2 && unanswered[1] == first_late + 1,
          "the two rounds after the onset are unanswered (" + std::to_string(unanswered.size()) + " in all)");
    // A reply can also land after the read's deadline but before the next command goes out: the
    // bus shows the round answered, the firmware a stale tick. So every unanswered round is a stale
    // tick (both joints missing), and each stale tick at least one missing reply.
    check(stale >= static_cast<std::int64_t>(unanswered.size()) &&
              missing >= 2 * static_cast<std::int64_t>(unanswered.size()) && missing >= stale && missing <= 2 * stale,
          "stale_ticks " + std::to_string(stale) + ", missing replies " + std::to_string(missing) +
              ": every round the bus shows unanswered (" + std::to_string(unanswered.size()) +
              ") is a stale tick of both joints");
    check(stale <= 10, "the 2.5 ms delay costs a few stale ticks, not a run of them (" + std::to_string(stale) + ")");
    check(first_late + 2 < seg[0].rounds.size() && std::llabs(static_cast<std::int64_t>(first_late) - 1000) <= 2,
          "the delay begins at round " + std::to_string(first_late) + " (plant time 1.0 s = round 1000)");
    const double e_end = rms_e("fw.csv", seconds - 0.5, seconds);
    check(e_end < 0.05, "tracking on 2.5 ms old feedback: RMS |e| over the last 0.5 s " + str(e_end) + " rad (< 0.05)");
    std::fprintf(stderr, "hil_fw_check: replies delayed 2.5 ms: %lld stale ticks, no stop, RMS |e| last 0.5 s %.4f rad\n",
                 static_cast<long long>(stale), e_end);
  } else {
    const json& stop = transition(stats, 2);
    check(is(stop, "running", "safe-stop", "bus-off"), "the error frame: running -> safe-stop (bus-off): " + describe(stop));
    const bool unit = scenario != "bus_off", cap = scenario != "bus_off_unit_nocap";
    const std::vector<std::string> link = link_changes();
    std::string changes;
    for (const std::string& c : link) changes += " " + c;
    if (cap) {
      check(log.find("flushed the TX queue of") != std::string::npos, "the stop flushed the interface's TX queue (fw.log)");
      check(link == std::vector<std::string>{"down", "up"}, "the flush took the link down, then up (link.log:" + changes + ")");
    } else {
      check(log.find("could not flush the TX queue of") != std::string::npos &&
                log.find("link down: Operation not permitted; it needs CAP_NET_ADMIN") != std::string::npos,
            "without CAP_NET_ADMIN the flush says what is missing (fw.log)");
      check(link.empty(), "without CAP_NET_ADMIN the link stays up (link.log:" + changes + ")");
    }
    if (unit) {
      // The restrictions were in force: the sandbox's report of itself, and real time still works.
      for (const std::string& line :
           {std::string("unit-sandbox: uid 65534 gid 65534, no_new_privs 1"),
            std::string("unit-sandbox: ambient: ") + (cap ? "CAP_NET_ADMIN " : "") + "CAP_IPC_LOCK CAP_SYS_NICE",
            std::string("unit-sandbox: bounding: ") + (cap ? "CAP_NET_ADMIN " : "") + "CAP_IPC_LOCK CAP_SYS_NICE",
            std::string("unit-sandbox: socket(AF_INET): refused (EAFNOSUPPORT)"),
            std::string("unit-sandbox: socket(AF_NETLINK): allowed"), std::string("unit-sandbox: socket(AF_CAN): allowed"),
            std::string("rt: mlockall: ok"), std::string("rt: sched_fifo: ok, priority 80")})
        check(log.find(line) != std::string::npos, "fw.log: " + line);
    }
    std::optional<std::size_t> err;
    for (std::size_t i = 0; i < ev.size() && !err; ++i)
      if (ev[i].kind == Kind::error) err = i;
    check(err.has_value(), "the bus-off error frame is on the bus");
    if (!err || seg.empty()) return 1;
    std::size_t before = 0, after = 0;
    for (std::size_t k : seg[0].rounds) before += k < *err ? 1U : 0U;
    for (std::size_t i = *err; i < ev.size(); ++i) after += ev[i].kind == Kind::torque ? 1U : 0U;
    check(after == 0, std::to_string(after) + " torque commands after the error frame (0: nothing stale queued)");
    const std::int64_t reaction = tick_of(2) - (static_cast<std::int64_t>(before) - 1);
    check(reaction == 1, "stopped on the tick that read the error frame: reaction " + std::to_string(reaction) + " tick");
    check(std::llabs(static_cast<std::int64_t>(before) - 1000) <= 2,
          "the error frame came after round " + std::to_string(before - 1) + " (plant time 1.0 s)");
    // vcan has no real bus-off: the exit frames still reach the drives, which confirm the disable.
    check(status == 3 && stats.value("supervisor_state", "") == "safe-stop" &&
              stats.value("safe_stop_reason", "") == "bus-off" && stats["transitions"].size() == 3,
          "exit status " + std::to_string(status) + " (3: safe stop for a fault), final state " +
              stats.value("supervisor_state", "") + " (" + stats.value("safe_stop_reason", "") + "), no other transition");
    std::fprintf(stderr, "hil_fw_check: bus-off error frame -> safe-stop in %lld tick(s); final state %s (%s)\n",
                 static_cast<long long>(reaction), stats.value("supervisor_state", "").c_str(),
                 stats.value("safe_stop_reason", "").c_str());
  }
  return g_failures == 0 ? 0U : 1U;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const int rc = run(argc, argv);
    std::fprintf(stderr, "hil_fw_check: %s (%d failed)\n", rc == 0 && g_failures == 0 ? "PASS" : "FAIL", g_failures);
    return rc == 0 && g_failures == 0 ? 0U : 1U;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil_fw_check: error: %s\n", e.what());
    return 2;
  }
}
