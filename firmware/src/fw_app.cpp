// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw: command line, real-time set-up, the loop over the chosen backend, statistics and exit code.
#include "sslbpinn/firmware/fw_app.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "sslbpinn/firmware/cli_checks.hpp"
#include "sslbpinn/firmware/config_plan.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/fw_resources.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "sslbpinn/firmware/rt_setup.hpp"
#include "sslbpinn/firmware/setpoint_stream.hpp"
#include "sslbpinn/firmware/signal_guard.hpp"
#include "sslbpinn/firmware/telemetry_writer.hpp"
#include "sslbpinn/firmware/trajectory.hpp"
#include "sslbpinn/firmware/udp_endpoint.hpp"
#include "sslbpinn/firmware/udp_state_sender.hpp"
#include "sslbpinn/hal/socketcan_bus.hpp"
#include "sslbpinn/hal/stop_frames.hpp"
#include "sslbpinn/version.hpp"

namespace sslbpinn::firmware {
namespace {

// The controller's initial weights: read from weights.initial or drawn; either way inside the
// projection's ball (ConfigError otherwise).
WeightSet initial_weights(const FwConfig& cfg) {
  const WeightCounts counts = weight_counts(cfg);
  const bool drawn = cfg.weights.initial.empty();
  WeightSet w = drawn ? draw_initial_weights(cfg.weights.seed, cfg.weights.init_bound,
                                             static_cast<int>(cfg.joints.size()), cfg.runtime.controller.gravity_net,
                                             cfg.runtime.controller.network)
                      : read_weights(cfg.weights.initial, counts);
  check_within_projection(w, cfg.runtime.controller,
                          drawn ? "weights drawn U(-b, b) with weights.init_bound = b = " +
                                      format_double(cfg.weights.init_bound) + ", seed " + std::to_string(cfg.weights.seed)
                                : cfg.weights.initial);
  return w;
}

// --from q1,..,qN: one finite angle per joint (empty text: none).
std::vector<double> parse_pose(const std::string& text, std::size_t joints) {
  std::vector<double> q;
  if (text.empty()) return q;
  const std::string allowed = std::to_string(joints) + " comma-separated angles [rad], one per joint";
  std::size_t at = 0;
  for (;;) {
    const std::size_t comma = text.find(',', at);
    const std::string item = text.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !kAngleRange.contains(v))
      throw ConfigError("command line", "--from", text, allowed + " in " + kAngleRange.text());
    q.push_back(v);
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  if (q.size() != joints) throw ConfigError("command line", "--from", text + " (" + std::to_string(q.size()) + " values)", allowed);
  return q;
}

int exit_code(const SupervisorStatus& s) {
  if (s.state() == SupervisorState::fault) return kExitFault;
  const StopReason r = s.reason();
  if (r == StopReason::signal || r == StopReason::shutdown) return kExitOk;
  return kExitSafeStop;
}

}  // namespace

int run_fw(int argc, char** argv) {
  CLI::App app{"sslbpinn-fw: the SS-LbPINN controller in a real-time loop (in-process plant or CAN motors)",
               "sslbpinn-fw"};
  app.set_version_flag("--version", "sslbpinn-fw " + std::string(kVersion), "print the version and exit");
  std::string config_file, bus, csv, stats_json_file, weights_in, weights_out;
  double duration = 0.0, rate = 0.0;
  bool no_rt = false, quiet = false, limp = false;
  std::string from_text;
  const CLI::Validator path = cli::path();
  std::string check_file;
  auto* o_config =
      app.add_option("--config", config_file, "firmware TOML file (firmware/config/fw-*.toml); default: built-in defaults")
          ->check(path);
  app.add_option("--check-config", check_file,
                 "load and validate FILE as --config would (with the other flags), print the plan (joints, buses and "
                 "their load, loop, controller) and exit 0, or exit 2 with the error a start would give; opens no "
                 "device and writes nothing")
      ->check(path)
      ->excludes(o_config);
  app.add_option("--from", from_text,
                 "with --check-config: also plan the approach from this pose, q1,..,qN [rad] (one per joint)");
  app.add_flag("--limp", limp,
               "calibration: enable the drives at zero torque (MIT: kp = kd = t = 0; ODrive: idle, estimates "
               "streaming) and print each joint's position and velocity (after sign, gear ratio and zero_offset) "
               "5 times a second until stopped; no controller, no trajectory, no limits but the feedback checks");
  auto* o_bus = app.add_option("--bus", bus, "sim | can:IFACE (e.g. can:vcan0, can:can0); overrides bus.interface");
  auto* o_duration = app.add_option("--duration", duration, "stop by itself after S seconds (loop.duration)")
                        ->check(cli::number_in(kLoopDurationRange));
  auto* o_rate = app.add_option("--rate", rate, "loop rate [Hz] (loop.rate)")->check(cli::number_in(kLoopRateRange));
  app.add_option("--csv", csv, "per-tick CSV (telemetry.csv)")->check(path);
  app.add_option("--stats-json", stats_json_file, "loop statistics as JSON at exit")->check(path);
  app.add_option("--weights-in", weights_in, "initial weights (weights.initial)")->check(path);
  app.add_option("--weights-out", weights_out, "save the learned weights at shutdown (weights.save)")->check(path);
  app.add_flag("--no-rt", no_rt, "skip mlockall, SCHED_FIFO, affinity and cpu_dma_latency");
  app.add_flag("--quiet", quiet, "no status line");
  app.footer(
      "Motion: [trajectory] says what the arm follows (default: hold the pose found at enable); every enable\n"
      "and re-enable starts with an approach from the measured pose (docs/trajectories.md). Live link over UDP:\n"
      "[telemetry] udp (state out), [trajectory] source = \"stream\" (set-points in) (docs/live-link.md).\n"
      "Signals: SIGINT, SIGTERM, SIGHUP and every other terminating one stop (zero torque, then disable); a\n"
      "crash (SIGSEGV, SIGABRT, ...) sends zero torque and the disable itself before the process dies; SIGPIPE\n"
      "is ignored. SIGUSR1 re-enables after a safe stop when safety.on_safe_stop = \"hold\".\n"
      "Exit codes: 0 stopped by --duration or a signal, 1 runtime error (bus, files), 2 bad input, 3 safe stop\n"
      "for a fault, 4 fault (the drives did not confirm the stop).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitBadInput;
  }

  const bool check_only = !check_file.empty();
  if (check_only) config_file = check_file;
  FwConfig cfg;
  try {
    // Read once, the flags applied, validated once: an error names the file alone unless a flag
    // took part.
    if (!config_file.empty()) cfg = read_fw_config_file(config_file);
    const bool overridden = *o_bus || *o_duration || *o_rate || !csv.empty() || !weights_in.empty() ||
                            !weights_out.empty();
    const std::string src = config_file.empty() ? "command line"
                            : overridden        ? config_file + " with the command line"
                                                : config_file;
    if (*o_bus) {
      if (bus == "sim") {
        cfg.bus.interface = "sim";
      } else if (bus.rfind("can:", 0) == 0 && bus.size() > 4) {
        cfg.bus.interface = bus.substr(4);
      } else {
        throw ConfigError("command line", "--bus", '"' + bus + '"',
                          "sim or can:IFACE with IFACE 1 to 15 characters (can:vcan0, can:can0)");
      }
    }
    if (*o_duration) cfg.loop.duration = duration;
    if (*o_rate) cfg.loop.rate = rate;
    if (!csv.empty()) cfg.telemetry.csv = csv;
    if (!weights_in.empty()) cfg.weights.initial = weights_in;
    if (!weights_out.empty()) cfg.weights.save = weights_out;
    if (quiet) cfg.telemetry.status = false;
    if (!from_text.empty() && !check_only)
      throw ConfigError("command line", "--from", from_text, "only with --check-config");
    const std::vector<double> from = parse_pose(from_text, cfg.joints.size());
    validate(cfg, src);
    if (check_only) {
      (void)initial_weights(cfg);
      std::fputs(format_plan(cfg, src).c_str(), stdout);
      std::fputs(format_trajectory_plan(cfg, from).c_str(), stdout);
      return kExitOk;
    }
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "sslbpinn-fw: %s\n", e.what());
    return kExitBadInput;
  }
  // Every output and the CAN interface are checked and locked before anything moves.
  FwResources held;
  if (const int code = held.claim(cfg, {weights_out, csv, stats_json_file}, config_file, stderr); code != kExitOk)
    return code;

  hal::MonotonicClock clock;
  // One socket per bus the joints are on, each receiving only its drives' identifiers.
  const hal::CanArmConfig arm_config = can_arm_config(cfg);
  std::vector<hal::SocketCanBus> sockets;
  std::unique_ptr<hal::JointActuators> backend;
  if (cfg.bus.is_sim()) {
    backend = make_sim_actuators(cfg, clock, cfg.weights.seed);
  } else {
    const std::vector<ArmBus> buses = arm_buses(cfg);
    sockets.reserve(buses.size());
    for (std::size_t i = 0; i < buses.size(); ++i) {
      std::array<canid_t, hal::CanArm::kMaxReplyIds> ids{};
      const std::size_t n = hal::CanArm::expected_reply_ids(arm_config, i, ids);
      hal::Result<hal::SocketCanBus> opened =
          hal::SocketCanBus::open(buses[i].interface, std::span<const canid_t>(ids.data(), n));
      if (!opened) {
        std::fprintf(stderr, "sslbpinn-fw: %s\n", opened.error().message.c_str());
        return kExitRuntime;
      }
      sockets.push_back(std::move(opened).value());
    }
    std::vector<hal::CanBus*> bus_ptrs;
    for (hal::SocketCanBus& s : sockets) bus_ptrs.push_back(&s);
    hal::Result<std::unique_ptr<hal::CanArm>> arm = make_can_arm(bus_ptrs, cfg);
    if (!arm) {
      std::fprintf(stderr, "sslbpinn-fw: %s\n", arm.error().message.c_str());
      return kExitBadInput;
    }
    backend = std::move(arm).value();
  }

  if (limp && !backend->set_limp(true)) {
    std::fprintf(stderr, "sslbpinn-fw: --limp: the %.*s actuators cannot go limp\n",
                 static_cast<int>(backend->name().size()), backend->name().data());
    return kExitRuntime;
  }
  // The set-point stream: its socket bound before anything moves, its thread started with the loop.
  const auto stream_ring = std::make_unique<SetpointRing>();  // 1024 set-points: not on the stack
  StreamCounters stream_counters;
  std::unique_ptr<SetpointReceiver> receiver;
  std::unique_ptr<Trajectory> stream;
  const TrajectoryConfig& tc = cfg.runtime.trajectory;
  const int joints = static_cast<int>(cfg.joints.size());
  if (tc.source == TrajectorySource::stream && !limp) {
    try {
      const std::vector<JointLimitsView> lim = joint_limits(cfg);
      receiver = std::make_unique<SetpointReceiver>(parse_udp_endpoint(tc.udp, config_file, "trajectory.udp"), joints,
                                                    lim, *stream_ring, stream_counters);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sslbpinn-fw: trajectory.udp: %s\n", e.what());
      return kExitRuntime;
    }
    JointValues vmax{}, amax{};
    approach_limits(tc, joints, vmax, amax);
    stream = make_stream_trajectory(joints, *stream_ring, stream_counters, vmax, amax, tc.stream_timeout, tc.stream_delay);
  }
  std::unique_ptr<UdpStateSender> state_udp;
  if (!cfg.telemetry.udp.empty()) {
    try {
      std::vector<std::string> names;
      for (const JointConfig& j : cfg.joints) names.push_back(j.name);
      state_udp = std::make_unique<UdpStateSender>(parse_udp_endpoint(cfg.telemetry.udp, config_file, "telemetry.udp"),
                                                   std::move(names), cfg.telemetry.udp_decimation);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sslbpinn-fw: telemetry.udp: %s\n", e.what());
      return kExitRuntime;
    }
  }
  std::unique_ptr<ControlLoop> loop =
      make_control_loop(cfg, *backend, clock, LoopOptions{.trajectory = stream.get(), .limp = limp});
  try {
    loop->set_weights(initial_weights(cfg));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "sslbpinn-fw: %s\n", e.what());
    return kExitBadInput;
  }

  std::unique_ptr<TelemetryWriter> writer;
  try {
    TelemetryOptions topt;
    if (limp) topt.pose_lines = stdout;
    topt.state_udp = state_udp.get();
    writer = std::make_unique<TelemetryWriter>(cfg, *loop, stderr, topt);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "sslbpinn-fw: %s\n", e.what());
    return kExitRuntime;
  }
  // Started before the real-time set-up, so it keeps the default scheduling policy.
  writer->start();

  std::fprintf(stderr, "sslbpinn-fw: bus %s, %.0f Hz, duration %s\n", cfg.bus.interface.c_str(), cfg.loop.rate,
               cfg.loop.duration > 0.0 ? (std::to_string(cfg.loop.duration) + " s").c_str() : "until SIGINT/SIGTERM");
  if (!cfg.bus.is_sim())
    for (const BusLoad& l : bus_loads(cfg))
      std::fprintf(stderr, "sslbpinn-fw: %s\n", load_line(l, cfg).c_str());
  RtSetup rt;
  if (!no_rt) std::fputs(format_steps(rt.apply(cfg.loop)).c_str(), stderr);

  // Every terminating signal now stops the arm through the loop, and a crash sends the stop frames
  // itself (signal_guard.hpp), until run_fw returns: a second signal does not cut the stop sequence
  // short. Declared after the sockets, so the crash stop is disarmed before the socket closes.
  LoopRequests requests;
  SignalGuard signals(requests);
  for (std::size_t i = 0; i < sockets.size(); ++i)
    signals.add_crash_stop(sockets[i].native_handle(), hal::encode_stop_frames(arm_config, i).view());
  std::fprintf(stderr, "sslbpinn-fw: %s\n", signals.summary().c_str());

  if (receiver) receiver->start();
  if (loop->enable()) loop->run(requests);
  loop->finish_safe_stop();
  if (receiver) receiver->stop();
  writer->stop();

  const SupervisorStatus& sup = loop->supervisor();
  std::string counter_lines;
  for (const auto& [k, v] : backend->counter_list())
    counter_lines += std::string(backend->name()) + "." + k + "=" + std::to_string(v) + "\n";
  if (stream) {
    std::string line = "stream:";
    for (const auto& [k, v] : list_counters(stream_counters)) line += " " + std::string(k) + "=" + std::to_string(v);
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  if (state_udp)
    std::fprintf(stderr, "telemetry: udp %s: %llu datagrams, %llu send errors\n", cfg.telemetry.udp.c_str(),
                 static_cast<unsigned long long>(state_udp->sent()), static_cast<unsigned long long>(state_udp->send_errors()));
  std::fputs(loop->stop_log().c_str(), stderr);
  std::fputs(stats_text(loop->stats()).c_str(), stderr);
  std::fprintf(stderr, "supervisor: %s (%s)  rms |e| %.5f rad  telemetry dropped %llu\n%s",
               to_string(sup.state()).data(), to_string(sup.reason()).data(), writer->rms_tracking_error(),
               static_cast<unsigned long long>(loop->ticks().dropped()), counter_lines.c_str());
  if (!cfg.telemetry.csv.empty())
    std::fprintf(stderr, "telemetry: %s: %llu rows, %llu missing%s\n", cfg.telemetry.csv.c_str(),
                 static_cast<unsigned long long>(writer->rows_written()),
                 static_cast<unsigned long long>(writer->rows_dropped()),
                 writer->csv_error().empty() ? "" : " (stopped by a write error)");
  int code = exit_code(sup);
  if (!writer->csv_error().empty()) code = code == kExitOk ? kExitRuntime : code;
  if (!stats_json_file.empty()) {
    nlohmann::json extra;
    extra["bus"] = cfg.bus.interface;
    extra["rate_hz"] = cfg.loop.rate;
    extra["rms_e"] = std::isfinite(writer->rms_tracking_error()) ? writer->rms_tracking_error() : -1.0;
    extra["telemetry_dropped"] = loop->ticks().dropped();
    nlohmann::json& transitions = extra["transitions"] = nlohmann::json::array();
    for (const Transition& t : writer->transitions())
      transitions.push_back({{"tick", t.tick},
                             {"from", to_string(t.from)},
                             {"to", to_string(t.to)},
                             {"reason", to_string(t.reason)},
                             {"joint", t.joint},
                             {"detail", t.text()}});
    extra["transitions_dropped"] = loop->events().dropped();
    extra["csv"] = cfg.telemetry.csv.empty()
                       ? nlohmann::json(nullptr)
                       : nlohmann::json{{"file", cfg.telemetry.csv},
                                        {"rows", writer->rows_written()},
                                        {"rows_missing", writer->rows_dropped()},
                                        {"error", writer->csv_error().empty() ? nlohmann::json(nullptr)
                                                                              : nlohmann::json(writer->csv_error())}};
    if (stream) {
      nlohmann::json& sc = extra["stream"] = nlohmann::json::object();
      for (const auto& [k, v] : list_counters(stream_counters)) sc[std::string(k)] = v;
    }
    extra["telemetry_udp"] = state_udp ? nlohmann::json{{"address", cfg.telemetry.udp},
                                                         {"datagrams", state_udp->sent()},
                                                         {"send_errors", state_udp->send_errors()}}
                                       : nlohmann::json(nullptr);
    nlohmann::json& counters = extra["backend"] = {{"name", backend->name()}};
    for (const auto& [k, v] : backend->counter_list()) counters[k] = v;
    const std::string members = extra.dump();  // {...}: stats_json takes the members
    try {
      write_file_atomically(stats_json_file, stats_json(loop->stats(), to_string(sup.state()), to_string(sup.reason()),
                                                        members.substr(1, members.size() - 2)));
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "sslbpinn-fw: --stats-json %s\n", e.what());
      code = code == kExitOk ? kExitRuntime : code;
    }
  }
  if (!cfg.weights.save.empty() && !limp) {
    try {
      write_weights(cfg.weights.save, loop->weights(),
                    "learned by sslbpinn-fw over " + std::to_string(loop->tick_count()) + " ticks");
      std::fprintf(stderr, "sslbpinn-fw: weights saved to %s\n", cfg.weights.save.c_str());
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "sslbpinn-fw: %s\n", e.what());
      code = code == kExitOk ? kExitRuntime : code;
    }
  }
  return code;
}

}  // namespace sslbpinn::firmware
