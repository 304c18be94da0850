// SPDX-License-Identifier: Apache-2.0
// The control loop over the sim backend: real-time runs at 1 and 10 kHz, no allocation per tick, weights saved and reloaded.

#include "sslbpinn/firmware/control_loop.hpp"
#include "counting_new.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <new>

#include "sslbpinn/firmware/telemetry_writer.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace fw = sslbpinn::firmware;

using sslbpinn::testing::g_allocations;

namespace {

fw::FwConfig sim_config(double rate, double duration) {
  fw::FwConfig c = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-sim.toml");
  c.loop.rate = rate;
  c.loop.duration = duration;
  c.telemetry.status = false;
  c.safety.overrun_budget = 1000000;  // a shared CI machine without SCHED_FIFO is late now and then
  c.safety.stall_periods = 100000;    // ... sometimes by milliseconds; stalls are tested on a virtual clock
  return c;
}

fw::WeightSet uniform_weights(const fw::WeightCounts& n, double v) {
  fw::WeightSet w;
  for (auto* a : {&w.M, &w.C, &w.F}) a->clear();
  for (std::size_t i = 0; i < n.M; ++i) w.M.push_back(v * std::sin(double(i)));
  for (std::size_t i = 0; i < n.C; ++i) w.C.push_back(v * std::cos(double(i)));
  for (std::size_t i = 0; i < n.F; ++i) w.F.push_back(v * std::sin(0.5 * double(i)));
  return w;
}

struct RunResult {
  std::uint64_t ticks, skipped;
  double rms_e;
  nlohmann::json stats;
  fw::StopReason reason;
};

RunResult run_sim(double rate, double duration) {
  const fw::FwConfig cfg = sim_config(rate, duration);
  sslbpinn::hal::MonotonicClock clock;
  const std::unique_ptr<sslbpinn::hal::JointActuators> sim = fw::make_sim_actuators(cfg, clock, cfg.weights.seed);
  sslbpinn::hal::JointActuators& backend = *sim;
  auto loop = fw::make_control_loop(cfg, backend, clock);
  loop->set_weights(uniform_weights(loop->weight_counts(), 0.5));
  fw::TelemetryWriter writer(cfg, *loop, nullptr);
  writer.start();
  fw::LoopRequests rq;
  EXPECT_TRUE(loop->enable());
  loop->run(rq);
  writer.stop();
  const fw::SupervisorStatus& s = loop->supervisor();
  return {loop->stats().ticks.load(), loop->stats().skipped_periods.load(), writer.rms_tracking_error(),
          nlohmann::json::parse(fw::stats_json(loop->stats(), fw::to_string(s.state()), fw::to_string(s.reason()))),
          s.reason()};
}

}  // namespace

TEST(ControlLoop, SimTwoSecondsAt1kHz) {
  const RunResult r = run_sim(1000.0, 2.0);
  EXPECT_EQ(r.reason, fw::StopReason::shutdown);
  // Every period is either a tick or a skipped deadline.
  EXPECT_NEAR(static_cast<double>(r.ticks + r.skipped), 2000.0, 2.0);
  EXPECT_GT(r.ticks, 1500u);
  EXPECT_LT(r.rms_e, 0.15) << "rms |e| over the run";
  for (const char* k : {"ticks", "overruns", "latency_us", "compute_us", "supervisor_state", "safe_stop_reason"})
    EXPECT_TRUE(r.stats.contains(k)) << k;
  for (const char* k : {"p50", "p99", "max"}) {
    EXPECT_TRUE(r.stats["latency_us"].contains(k)) << k;
    EXPECT_TRUE(r.stats["compute_us"].contains(k)) << k;
  }
  EXPECT_EQ(r.stats["ticks"], r.ticks);
  EXPECT_EQ(r.stats["supervisor_state"], "safe-stop");
  EXPECT_EQ(r.stats["safe_stop_reason"], "shutdown");
  EXPECT_GE(r.stats["latency_us"]["max"].get<double>(), r.stats["latency_us"]["p50"].get<double>());
}

TEST(ControlLoop, SimHalfASecondAt10kHz) {
  const RunResult r = run_sim(10000.0, 0.5);
  EXPECT_EQ(r.reason, fw::StopReason::shutdown);
  EXPECT_NEAR(static_cast<double>(r.ticks + r.skipped), 5000.0, 2.0);
  EXPECT_GT(r.ticks, 2500u);
  EXPECT_LT(r.rms_e, 0.35);
  EXPECT_LT(r.stats["compute_us"]["p50"].get<double>(), 100.0);  // the period
}

namespace {
// The ticks below are driven by hand: the plant must see the same time as their deadlines.
class HandClock final : public sslbpinn::hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now; }
  void sleep_until(std::int64_t d) noexcept override { now = std::max(now, d); }
  std::int64_t now = 1'000'000'000;
};
}  // namespace

TEST(ControlLoop, TickAllocatesNothing) {
  const fw::FwConfig cfg = sim_config(1000.0, 0.0);
  HandClock clock;
  const std::unique_ptr<sslbpinn::hal::JointActuators> sim = fw::make_sim_actuators(cfg, clock, cfg.weights.seed);
  sslbpinn::hal::JointActuators& backend = *sim;
  auto loop = fw::make_control_loop(cfg, backend, clock);
  loop->set_weights(uniform_weights(loop->weight_counts(), 0.5));
  ASSERT_TRUE(loop->enable());
  const std::size_t before = g_allocations.load();
  std::int64_t deadline = clock.now_ns();
  for (int i = 0; i < 3000; ++i) {  // more than the ring holds: full-ring drops included
    clock.now = deadline + 1000;
    loop->tick(deadline, deadline + 1000, 1, 0);
    deadline += loop->period_ns();
  }
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(loop->tick_count(), 3000);
  EXPECT_EQ(loop->supervisor().state(), fw::SupervisorState::running);
  // A signal on the next tick: safe-stop, zero torque, and the stop actions.
  clock.now = deadline;
  loop->tick(deadline, deadline, 1, SIGINT);
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(loop->supervisor().reason(), fw::StopReason::signal);
  EXPECT_TRUE(loop->stop_pending());
  loop->finish_safe_stop();
  EXPECT_EQ(loop->supervisor().state(), fw::SupervisorState::safe_stop);
}

// sslbpinn-fw's two threads: the loop ticks while the telemetry thread drains the rings, writes
// the CSV and reads the statistics for its status line. Every tick reaches the CSV, the stop's
// transition arrives. Deadlines are given, nothing sleeps: the tsan preset runs it for the
// accesses across the two threads.
TEST(ControlLoop, TelemetryThreadDrainsWhileTheLoopTicks) {
  fw::FwConfig cfg = sim_config(1000.0, 0.0);
  const auto csv = std::filesystem::temp_directory_path() / "sslbpinn_fw_telemetry_thread_test.csv";
  cfg.telemetry.csv = csv.string();
  cfg.telemetry.status = true;
  HandClock clock;
  const std::unique_ptr<sslbpinn::hal::JointActuators> sim = fw::make_sim_actuators(cfg, clock, cfg.weights.seed);
  sslbpinn::hal::JointActuators& backend = *sim;
  auto loop = fw::make_control_loop(cfg, backend, clock);
  loop->set_weights(uniform_weights(loop->weight_counts(), 0.5));
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  fw::TelemetryWriter writer(cfg, *loop, log);
  ASSERT_TRUE(loop->enable());
  writer.start();
  constexpr std::uint64_t kTicks = 4000;  // fewer than the tick ring holds: none dropped, however slow the writer
  std::int64_t deadline = clock.now_ns();
  for (std::uint64_t i = 0; i < kTicks; ++i, deadline += loop->period_ns()) {
    clock.now = deadline;
    loop->tick(deadline, deadline, 1, 0);
  }
  clock.now = deadline;
  loop->tick(deadline, deadline, 1, SIGTERM);
  loop->finish_safe_stop();
  writer.stop();
  std::fclose(log);

  EXPECT_EQ(loop->ticks().dropped(), 0u);
  EXPECT_EQ(writer.rows_written(), kTicks + 1);
  std::ifstream in(csv);
  std::uint64_t lines = 0;
  std::string last;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind('#', 0) != 0) ++lines;
    last = line;
  }
  std::filesystem::remove(csv);
  EXPECT_EQ(lines, writer.rows_written() + 1);  // the header, then one row per record
  EXPECT_EQ(last, "# end: " + std::to_string(kTicks + 1) + " rows, 0 missing");
  ASSERT_FALSE(writer.transitions().empty());
  EXPECT_EQ(writer.transitions().back().to, fw::SupervisorState::safe_stop);
  EXPECT_EQ(writer.transitions().back().reason, fw::StopReason::signal);
}

TEST(ControlLoop, WeightsSavedAtShutdownReload) {
  const fw::FwConfig cfg = sim_config(1000.0, 0.0);
  HandClock clock;
  const std::unique_ptr<sslbpinn::hal::JointActuators> sim = fw::make_sim_actuators(cfg, clock, cfg.weights.seed);
  sslbpinn::hal::JointActuators& backend = *sim;
  auto loop = fw::make_control_loop(cfg, backend, clock);
  const fw::WeightSet initial = uniform_weights(loop->weight_counts(), 0.5);
  loop->set_weights(initial);
  ASSERT_TRUE(loop->enable());
  std::int64_t deadline = clock.now_ns();
  for (int i = 0; i < 500; ++i, deadline += loop->period_ns()) {
    clock.now = deadline;
    loop->tick(deadline, deadline, 1, 0);
  }
  const fw::WeightSet learned = loop->weights();
  EXPECT_NE(learned.M, initial.M);  // adaptation moved them
  const auto file = std::filesystem::temp_directory_path() / "sslbpinn_fw_weights_test.toml";
  fw::write_weights(file, learned, "test");
  const fw::WeightSet back = fw::read_weights(file, loop->weight_counts());
  std::filesystem::remove(file);
  auto again = fw::make_control_loop(cfg, backend, clock);
  again->set_weights(back);
  const fw::WeightSet reloaded = again->weights();
  EXPECT_EQ(reloaded.M, learned.M);
  EXPECT_EQ(reloaded.C, learned.C);
  EXPECT_EQ(reloaded.F, learned.F);
}
