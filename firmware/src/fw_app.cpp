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

#include "sslbpinn/firmware/can_backend.hpp"
#include "sslbpinn/firmware/cli_checks.hpp"
#include "sslbpinn/firmware/config_plan.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/fw_resources.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "sslbpinn/firmware/rt_setup.hpp"
#include "sslbpinn/firmware/signal_guard.hpp"
#include "sslbpinn/firmware/sim_backend.hpp"
#include "sslbpinn/firmware/telemetry_writer.hpp"
#include "sslbpinn/hal/socketcan_bus.hpp"
#include "sslbpinn/hal/stop_frames.hpp"

namespace sslbpinn::firmware {
namespace {

// U(-b, b) from std::mt19937_64(seed) in the order M, C, F, G: sslbpinn-sim's initial weights.
WeightSet random_weights(std::uint64_t seed, double bound, const WeightCounts& n, bool gravity_net) {
  std::mt19937_64 rng(seed);
  const auto draw = [&](std::size_t k) {
    std::vector<double> v(k);
    for (double& x : v) x = -bound + 2.0 * bound * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
    return v;
  };
  WeightSet w;
  w.M = draw(n.M);
  w.C = draw(n.C);
  w.F = draw(n.F);
  w.G = draw(n.G == 0 ? 21 : n.G);  // always drawn, as sslbpinn-sim does, so M, C, F match it
  if (!gravity_net) w.G.clear();
  return w;
}

// The controller's initial weights: read from weights.initial or drawn; either way inside the
// projection's ball (ConfigError otherwise).
WeightSet initial_weights(const FwConfig& cfg) {
  const WeightCounts counts = weight_counts(cfg);
  const bool drawn = cfg.weights.initial.empty();
  WeightSet w = drawn ? random_weights(cfg.weights.seed, cfg.weights.init_bound, counts,
                                       cfg.runtime.controller.gravity_net)
                      : read_weights(cfg.weights.initial, counts);
  check_within_projection(w, cfg.runtime.controller,
                          drawn ? "weights drawn U(-b, b) with weights.init_bound = b = " +
                                      format_double(cfg.weights.init_bound) + ", seed " + std::to_string(cfg.weights.seed)
                                : cfg.weights.initial);
  return w;
}

int exit_code(const SafetySupervisor<kFwJoints>& s) {
  if (s.state() == SupervisorState::fault) return kExitFault;
  const StopReason r = s.reason();
  if (r == StopReason::signal || r == StopReason::shutdown) return kExitOk;
  return kExitSafeStop;
}

}  // namespace

int run_fw(int argc, char** argv) {
  CLI::App app{"sslbpinn-fw: the SS-LbPINN controller in a real-time loop (in-process plant or CAN motors)"};
  std::string config_file, bus, csv, stats_json_file, weights_in, weights_out;
  double duration = 0.0, rate = 0.0;
  bool no_rt = false, quiet = false;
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
    validate(cfg, src);
    if (check_only) {
      (void)initial_weights(cfg);
      std::fputs(format_plan(cfg, src).c_str(), stdout);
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
  std::optional<hal::SocketCanBus> socket_bus;
  std::unique_ptr<Backend> backend;
  if (cfg.bus.is_sim()) {
    backend = std::make_unique<SimBackend>(cfg, clock);
  } else {
    std::array<canid_t, hal::CanArm::kMaxReplyIds> ids{};
    const std::size_t n = hal::CanArm::expected_reply_ids(can_arm_config(cfg), 0, ids);
    hal::Result<hal::SocketCanBus> opened =
        hal::SocketCanBus::open(cfg.bus.interface, std::span<const canid_t>(ids.data(), n));
    if (!opened) {
      std::fprintf(stderr, "sslbpinn-fw: %s\n", opened.error().message.c_str());
      return kExitRuntime;
    }
    socket_bus.emplace(std::move(opened).value());
    hal::Result<std::unique_ptr<CanBackend>> cb = CanBackend::create(*socket_bus, cfg);
    if (!cb) {
      std::fprintf(stderr, "sslbpinn-fw: %s\n", cb.error().message.c_str());
      return kExitBadInput;
    }
    backend = std::move(cb).value();
  }

  auto loop = std::make_unique<ControlLoop>(cfg, *backend, clock);
  try {
    loop->set_weights(initial_weights(cfg));
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "sslbpinn-fw: %s\n", e.what());
    return kExitBadInput;
  }

  std::unique_ptr<TelemetryWriter> writer;
  try {
    writer = std::make_unique<TelemetryWriter>(cfg, *loop, stderr);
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
  // short. Declared after socket_bus, so the crash stop is disarmed before the socket closes.
  LoopRequests requests;
  SignalGuard signals(requests);
  if (socket_bus) signals.add_crash_stop(socket_bus->native_handle(), hal::encode_stop_frames(can_arm_config(cfg), 0).view());
  std::fprintf(stderr, "sslbpinn-fw: %s\n", signals.summary().c_str());

  if (loop->enable()) loop->run(requests);
  loop->finish_safe_stop();
  writer->stop();

  const SafetySupervisor<kFwJoints>& sup = loop->supervisor();
  std::fputs(loop->stop_log().c_str(), stderr);
  std::fputs(stats_text(loop->stats()).c_str(), stderr);
  std::fprintf(stderr, "supervisor: %s (%s)  rms |e| %.5f rad  telemetry dropped %llu\n%s",
               to_string(sup.state()).data(), to_string(sup.reason()).data(), writer->rms_tracking_error(),
               static_cast<unsigned long long>(loop->ticks().dropped()), backend->summary().c_str());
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
    nlohmann::json& counters = extra["backend"] = {{"name", backend->name()}};
    for (const auto& [k, v] : backend->counters()) counters[k] = v;
    const std::string members = extra.dump();  // {...}: stats_json takes the members
    try {
      write_file_atomically(stats_json_file, stats_json(loop->stats(), to_string(sup.state()), to_string(sup.reason()),
                                                        members.substr(1, members.size() - 2)));
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "sslbpinn-fw: --stats-json %s\n", e.what());
      code = code == kExitOk ? kExitRuntime : code;
    }
  }
  if (!cfg.weights.save.empty()) {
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
