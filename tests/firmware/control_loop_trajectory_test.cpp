// SPDX-License-Identifier: Apache-2.0
// The loop's trajectories on the in-process arm, on a virtual clock: the start of motion from a
// pose away from the trajectory (the approach), the shipped configurations' first ten seconds
// without a kick, file and waypoint trajectories tracked by two and three joints, --limp, and a tick
// that allocates nothing whatever the source.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <thread>

#include "counting_new.hpp"
#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/setpoint_stream.hpp"
#include "sslbpinn/firmware/telemetry_writer.hpp"
#include "sslbpinn/firmware/trajectory.hpp"
#include "sslbpinn/firmware/udp_endpoint.hpp"
#include "sslbpinn/firmware/udp_state_sender.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace fw = sslbpinn::firmware;
namespace hal = sslbpinn::hal;
namespace fs = std::filesystem;

using sslbpinn::testing::g_allocations;
using sslbpinn::testing::t_allocations;

namespace {

// Every record, as the loop made it.
class Records final : public fw::TickSink {
 public:
  Records() { all.reserve(20000); }
  void record(const fw::TickRecord& r) noexcept override {
    if (all.size() < all.capacity()) all.push_back(r);
  }
  std::vector<fw::TickRecord> all;
};

struct LoopRun {
  std::unique_ptr<hal::VirtualClock> clock = std::make_unique<hal::VirtualClock>(1'000'000'000);
  std::unique_ptr<hal::JointActuators> arm;
  std::unique_ptr<fw::ControlLoop> loop;
  Records records;
};

// The configuration's run on the in-process arm, to its duration. `weights_bound` 0: the weights
// the configuration draws.
std::unique_ptr<LoopRun> run(const fw::FwConfig& c, bool limp = false) {
  auto r = std::make_unique<LoopRun>();
  r->arm = fw::make_sim_actuators(c, *r->clock, c.weights.seed);
  if (limp) {
    EXPECT_TRUE(r->arm->set_limp(true));
  }
  r->loop = fw::make_control_loop(c, *r->arm, *r->clock, fw::LoopOptions{.sink = &r->records, .limp = limp});
  r->loop->set_weights(fw::draw_initial_weights(c.weights.seed, c.weights.init_bound,
                                                static_cast<int>(c.joints.size()), c.runtime.controller.gravity_net));
  fw::LoopRequests rq;
  if (r->loop->enable()) r->loop->run(rq);
  r->loop->finish_safe_stop();
  return r;
}

fw::FwConfig shipped(const std::string& name, double duration) {
  fw::FwConfig c = fw::read_fw_config_file(std::string(SSLBPINN_FW_CONFIG_DIR) + "/" + name);
  c.bus.interface = "sim";
  c.loop.duration = duration;
  c.telemetry.status = false;
  c.telemetry.csv.clear();
  c.weights.save.clear();
  fw::validate(c, name);
  return c;
}

double true_rms(const std::vector<fw::TickRecord>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t k = from; k < to; ++k) s += v[k].truth[0] * v[k].truth[0];
  return std::sqrt(s / static_cast<double>(to - from));
}

// The approach's ticks: a prefix of the run, then none.
std::size_t approach_ticks(const std::vector<fw::TickRecord>& v) {
  std::size_t n = 0;
  while (n < v.size() && v[n].approach) ++n;
  for (std::size_t k = n; k < v.size(); ++k) EXPECT_FALSE(v[k].approach) << "tick " << k << " after the approach";
  return n;
}

fs::path temp_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("sslbpinn-traj-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(p) << text;
  return p;
}

class ShippedConfig : public ::testing::TestWithParam<const char*> {};

// The simulated arm starts at q0 = (0.4, -0.3), 0.5 rad from the trajectory's start (the paper's,
// fw-vcan-mit.toml; waypoints from (0, 0), fw-can-odrive.toml): without the approach the first tick
// asks for more than torque_max and stops; with it, ten seconds run with every torque within every
// joint's limit, the approach first and then tracking.
TEST_P(ShippedConfig, TenSecondsFromAPoseAwayFromTheStartWithoutAKick) {
  fw::FwConfig c = shipped(GetParam(), 10.0);
  fw::Setpoint to;
  fw::make_trajectory(c.runtime.trajectory, fw::joint_limits(c), "test")->sample(0.0, to);
  ASSERT_NEAR(std::hypot(to.q[0] - 0.4, to.q[1] + 0.3), 0.5, 1e-12);
  {
    fw::FwConfig jump = c;
    jump.runtime.trajectory.approach = false;
    jump.loop.duration = 1.0;
    const auto r = run(jump);
    EXPECT_EQ(r->loop->supervisor().reason(), fw::StopReason::torque_limit) << "the start the approach replaces";
  }
  const auto r = run(c);
  const std::vector<fw::TickRecord>& v = r->records.all;
  EXPECT_EQ(r->loop->supervisor().reason(), fw::StopReason::shutdown);
  ASSERT_EQ(v.size(), 10000u);
  double peak[2] = {0.0, 0.0};
  for (const fw::TickRecord& t : v)
    for (std::size_t j = 0; j < 2; ++j) peak[j] = std::max(peak[j], std::abs(t.tau[j]));
  for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(peak[j], c.joints[j].torque_max) << c.joints[j].name;

  // The approach: from the measured pose at rest to q_d(0) = 0 within 0.5 rad/s and 1 rad/s^2.
  fw::Setpoint from;
  from.q[0] = v[0].q[0];
  from.q[1] = v[0].q[1];
  fw::JointValues vmax{}, amax{};
  fw::approach_limits(c.runtime.trajectory, 2, vmax, amax);
  const double T = fw::quintic_duration(2, from, to, vmax, amax);
  const std::size_t n = approach_ticks(v);
  EXPECT_NEAR(static_cast<double>(n), std::ceil(T * 1000.0), 1.0);
  EXPECT_GT(T, 0.8);  // 0.4 rad at 1 rad/s^2: sqrt(10 * 0.4 / (sqrt(3) * 1)) = 1.52 s
  EXPECT_EQ(v[0].q_d[0], v[0].q[0]);
  EXPECT_EQ(v[0].qd_d[0], 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_LE(std::abs(v[k].qd_d[j]), vmax[j] + 1e-9);
      EXPECT_LE(std::abs(v[k].qdd_d[j]), amax[j] + 1e-9);
    }
  // Tracking starts where the approach ends: the trajectory at its own t = 0.
  EXPECT_NEAR(v[n].q_d[0], to.q[0], 1e-12);
  EXPECT_NEAR(v[n].q_d[1], to.q[1], 1e-12);
  // And then tracks.
  EXPECT_LT(true_rms(v, 9000, 10000), 0.05) << GetParam();
  std::printf("%s: approach %.3f s (%zu ticks), peak |tau| %.2f / %.2f N m, rms |e| last 1 s %.4f rad\n",
              GetParam(), T, n, peak[0], peak[1], true_rms(v, 9000, 10000));
}

INSTANTIATE_TEST_SUITE_P(Loop, ShippedConfig, ::testing::Values("fw-can-odrive.toml", "fw-vcan-mit.toml"));

// Two and three joints: the paper's arm and firmware/config/three-link.toml's planar arm.
fw::FwConfig arm(int joints) {
  fw::FwConfig c = shipped("fw-sim.toml", 10.0);
  if (joints == 3) {
    const fw::RuntimeConfig three = fw::read_config_file(std::string(SSLBPINN_FW_CONFIG_DIR) + "/three-link.toml");
    c.runtime.plant = three.plant;
    c.runtime.controller.xi = three.controller.xi;
    c.runtime.simulation.q0 = {0.5, -0.4, 0.3};
    c.runtime.simulation.qd0 = {0.0, 0.0, 0.0};
    c.joints.push_back(c.joints[1]);
    c.joints[2].name = "wrist";
    c.joints[2].motor_id = 3;
  } else {
    c.runtime.simulation.q0 = {0.5, -0.4};
  }
  c.runtime.simulation.noise = false;
  for (fw::JointConfig& j : c.joints) j.torque_max = 1e3;
  return c;
}

class Joints : public ::testing::TestWithParam<int> {};

TEST_P(Joints, TracksAWaypointTrajectory) {
  const int n = GetParam();
  fw::FwConfig c = arm(n);
  fw::TrajectoryConfig& t = c.runtime.trajectory;
  t.source = fw::TrajectorySource::waypoints;
  const std::vector<double> a(static_cast<std::size_t>(n), 0.0), b(static_cast<std::size_t>(n), 0.6),
      m(static_cast<std::size_t>(n), -0.3);
  t.waypoints = {{0.0, a, {}}, {2.0, b, {}}, {4.0, m, {}}, {6.0, a, {}}};
  fw::validate(c, "test");
  const auto r = run(c);
  const std::vector<fw::TickRecord>& v = r->records.all;
  ASSERT_EQ(r->loop->supervisor().reason(), fw::StopReason::shutdown);
  const std::size_t k0 = approach_ticks(v);
  ASSERT_GT(k0, 500u);
  // At rest at every waypoint, which it passes at its time.
  for (double tw : {2.0, 4.0}) {
    const fw::TickRecord& at = v[k0 + static_cast<std::size_t>(tw * 1000)];
    for (int j = 0; j < n; ++j) {
      EXPECT_NEAR(at.q_d[static_cast<std::size_t>(j)], tw == 2.0 ? 0.6 : -0.3, 1e-12);
      EXPECT_NEAR(at.qd_d[static_cast<std::size_t>(j)], 0.0, 1e-12);
    }
  }
  const double late = true_rms(v, v.size() - 2000, v.size());
  EXPECT_LT(late, 0.03) << n << " joints";
  // Back at the last waypoint, and held there.
  for (int j = 0; j < n; ++j) EXPECT_NEAR(v.back().q[static_cast<std::size_t>(j)], 0.0, 0.01) << "joint " << j;
  std::printf("%d joints, waypoints: approach %zu ticks, rms |e| last 2 s %.4f rad\n", n, k0, late);
}

TEST_P(Joints, TracksACsvTrajectory) {
  const int n = GetParam();
  fw::FwConfig c = arm(n);
  std::string text = "t";
  for (const fw::JointConfig& j : c.joints) text += "," + j.name;
  text += "\n";
  // 0.4 sin(0.8 t) on every joint (phase-shifted), sampled every 50 ms for 8 s.
  for (int k = 0; k <= 160; ++k) {
    const double tk = 0.05 * k;
    char row[256];
    int w = std::snprintf(row, sizeof row, "%.3f", tk);
    for (int j = 0; j < n; ++j) w += std::snprintf(row + w, sizeof row - static_cast<std::size_t>(w), ",%.9f",
                                                   0.4 * std::sin(0.8 * tk + 0.5 * j));
    text += std::string(row) + "\n";
  }
  const fs::path file = temp_file("track-" + std::to_string(n) + ".csv", text);
  fw::TrajectoryConfig& t = c.runtime.trajectory;
  t.source = fw::TrajectorySource::csv;
  t.file = file.string();
  fw::validate(c, "test");
  const auto r = run(c);
  fs::remove(file);
  const std::vector<fw::TickRecord>& v = r->records.all;
  ASSERT_EQ(r->loop->supervisor().reason(), fw::StopReason::shutdown);
  const std::size_t k0 = approach_ticks(v);
  ASSERT_GT(k0, 300u);
  // The file's rows are on the set-point at their times.
  for (int k : {20, 80, 140}) {
    const fw::TickRecord& at = v[k0 + static_cast<std::size_t>(50 * k)];
    for (int j = 0; j < n; ++j)
      EXPECT_NEAR(at.q_d[static_cast<std::size_t>(j)], 0.4 * std::sin(0.8 * 0.05 * k + 0.5 * j), 1e-8);
  }
  // Tracked from the second second of the file to its end (after it, the last row is held).
  const std::size_t end = std::min(v.size(), k0 + 8000);
  const double late = true_rms(v, k0 + 3000, end);
  EXPECT_LT(late, 0.03) << n << " joints";
  std::printf("%d joints, csv: approach %zu ticks, rms |e| from 3 s to the file's end %.4f rad\n", n, k0, late);
}

INSTANTIATE_TEST_SUITE_P(Loop, Joints, ::testing::Values(2, 3));

// The paper's set-up in the simulation has no approach: its first set-point is q_d(0) = 0 whatever
// the pose, as before the approach existed.
TEST(LoopTrajectory, ApproachOffStartsTheTrajectoryAtOnce) {
  fw::FwConfig c = arm(2);
  c.runtime.trajectory.source = fw::TrajectorySource::paper;
  c.runtime.trajectory.approach = false;
  c.loop.duration = 0.5;
  for (fw::JointConfig& j : c.joints) j.torque_max = 1e4;
  const auto r = run(c);
  const std::vector<fw::TickRecord>& v = r->records.all;
  ASSERT_EQ(v.size(), 500u);
  EXPECT_EQ(approach_ticks(v), 0u);
  EXPECT_EQ(v[0].q_d[0], 0.0);
  EXPECT_DOUBLE_EQ(v[0].e[0], 0.5);
}

// Hold: the set-point is the pose measured at enable, whatever it is, and no approach is needed.
TEST(LoopTrajectory, HoldKeepsThePoseMeasuredAtEnable) {
  fw::FwConfig c = arm(2);
  c.runtime.trajectory.source = fw::TrajectorySource::hold;
  c.loop.duration = 2.0;
  const auto r = run(c);
  const std::vector<fw::TickRecord>& v = r->records.all;
  ASSERT_EQ(v.size(), 2000u);
  EXPECT_EQ(approach_ticks(v), 0u);
  for (const fw::TickRecord& t : v) {
    EXPECT_EQ(t.q_d[0], 0.5);
    EXPECT_EQ(t.q_d[1], -0.4);
  }
  EXPECT_LT(true_rms(v, 1000, 2000), 0.02);
}

// --limp: zero torque on every tick, the controller never runs, and readings beyond the joints'
// limits (an arm not calibrated yet) do not stop it; the arm coasts from its initial velocity.
TEST(LoopTrajectory, LimpSendsZeroTorqueAndKeepsReportingBeyondTheLimits) {
  fw::FwConfig c = arm(2);
  c.runtime.trajectory.source = fw::TrajectorySource::hold;
  c.runtime.simulation.q0 = {3.0, -0.4};
  c.runtime.simulation.qd0 = {1.0, 0.0};
  c.joints[0].position_max = 2.0;
  c.joints[0].velocity_max = 0.5;
  c.loop.duration = 1.0;
  fw::validate(c, "test");
  const auto r = run(c, true);
  const std::vector<fw::TickRecord>& v = r->records.all;
  EXPECT_EQ(r->loop->supervisor().reason(), fw::StopReason::shutdown);
  ASSERT_EQ(v.size(), 1000u);
  for (const fw::TickRecord& t : v) {
    EXPECT_FALSE(t.stepped);
    EXPECT_EQ(t.tau[0], 0.0);
    EXPECT_EQ(t.tau[1], 0.0);
  }
  // Nothing holds it: it moves on from 3 rad, beyond position_max, and friction slows it.
  EXPECT_GT(v.back().q[0], v.front().q[0] + 0.1);
  EXPECT_LT(v.back().qd[0], v.front().qd[0]);
}

// One tick allocates nothing with any source, the approach's first tick included.
TEST(LoopTrajectory, TickAllocatesNothingWithEachSource) {
  for (fw::TrajectorySource s : {fw::TrajectorySource::paper, fw::TrajectorySource::hold,
                                 fw::TrajectorySource::waypoints, fw::TrajectorySource::multisine}) {
    fw::FwConfig c = arm(2);
    c.runtime.trajectory.source = s;
    c.runtime.trajectory.waypoints = {{0.0, {0.1, 0.1}, {}}, {1.0, {0.3, -0.2}, {}}};
    c.runtime.trajectory.amplitudes = {{0.1, 0.05}, {0.2}};
    c.runtime.trajectory.frequencies = {{0.5, 1.5}, {0.25}};
    c.loop.duration = 0.0;
    fw::validate(c, "test");
    LoopRun r;
    r.arm = fw::make_sim_actuators(c, *r.clock, 0);
    r.loop = fw::make_control_loop(c, *r.arm, *r.clock, fw::LoopOptions{.sink = &r.records});
    r.loop->set_weights(fw::draw_initial_weights(0, 0.1, 2, false));
    ASSERT_TRUE(r.loop->enable());
    std::int64_t deadline = r.clock->now_ns() + r.loop->period_ns();
    const std::size_t before = g_allocations.load();
    for (int i = 0; i < 3000; ++i) {
      r.clock->advance_to(deadline);
      r.loop->tick(deadline, deadline, 1, 0);
      deadline += r.loop->period_ns();
    }
    EXPECT_EQ(g_allocations.load() - before, 0u) << fw::to_string(s);
    EXPECT_EQ(r.loop->supervisor().state(), fw::SupervisorState::running) << fw::to_string(s);
    EXPECT_EQ(r.records.all.size(), 3000u);
  }
}

// Both live links on: set-points streamed in on loopback by another thread (the receiver's thread
// parses them), the state sent out by the telemetry thread; the loop's own thread still allocates
// nothing, on the real clock, over the whole run.
TEST(LoopTrajectory, TheLoopAllocatesNothingWithBothLiveLinksOn) {
  fw::FwConfig c = arm(2);
  c.runtime.trajectory.source = fw::TrajectorySource::stream;
  c.loop.duration = 1.5;
  c.safety.overrun_budget = 10000;  // the real clock on a shared machine: timing is not the point
  c.safety.stall_periods = 100000;
  const int state_rx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(state_rx, 0);
  sockaddr_in any{};  // loopback, a port the kernel picks
  any.sin_family = AF_INET;
  any.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(state_rx, reinterpret_cast<const sockaddr*>(&any), sizeof any), 0);
  socklen_t len = sizeof any;
  ASSERT_EQ(::getsockname(state_rx, reinterpret_cast<sockaddr*>(&any), &len), 0);
  c.telemetry.udp = "127.0.0.1:" + std::to_string(ntohs(any.sin_port));
  c.telemetry.udp_decimation = 5;
  fw::validate(c, "test");

  const auto ring = std::make_unique<fw::SetpointRing>();
  fw::StreamCounters counters;
  sockaddr_in pick{};
  pick.sin_family = AF_INET;
  pick.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  fw::SetpointReceiver receiver(pick, 2, fw::joint_limits(c), *ring, counters);
  fw::JointValues vmax{}, amax{};
  fw::approach_limits(c.runtime.trajectory, 2, vmax, amax);
  const std::unique_ptr<fw::Trajectory> stream = fw::make_stream_trajectory(2, *ring, counters, vmax, amax, 0.1, 0.02);
  hal::MonotonicClock clock;
  const std::unique_ptr<hal::JointActuators> sim = fw::make_sim_actuators(c, clock, 0);
  const std::unique_ptr<fw::ControlLoop> loop =
      fw::make_control_loop(c, *sim, clock, fw::LoopOptions{.trajectory = stream.get()});
  loop->set_weights(fw::draw_initial_weights(0, 0.1, 2, false));
  fw::UdpStateSender state(fw::parse_udp_endpoint(c.telemetry.udp, "test", "telemetry.udp"), {"shoulder", "elbow"},
                           c.telemetry.udp_decimation);
  fw::TelemetryOptions topt;
  topt.state_udp = &state;
  fw::TelemetryWriter writer(c, *loop, nullptr, topt);
  // The state datagrams, read as they come (a socket buffer would not hold the run's).
  std::atomic<bool> stop_reading{false};
  std::size_t received = 0;
  std::thread reader([&] {
    const timeval tv{0, 50'000};
    (void)::setsockopt(state_rx, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[8192];
    while (!stop_reading.load())
      if (::recv(state_rx, buf, sizeof buf, 0) > 0) ++received;
  });
  writer.start();
  receiver.start();
  std::atomic<bool> done{false};
  std::thread sender([&] {
    const int s = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in to = fw::parse_udp_endpoint("127.0.0.1:" + std::to_string(receiver.port()), "test", "udp");
    const auto t0 = std::chrono::steady_clock::now();
    for (int seq = 0; !done.load(); ++seq) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      char text[160];
      const int n = std::snprintf(text, sizeof text, R"({"t": %.6f, "seq": %d, "q": [%.6f, %.6f]})", t, seq,
                                  0.1 * std::sin(t), -0.1 * std::sin(t));
      (void)::sendto(s, text, static_cast<std::size_t>(n), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::close(s);
  });

  ASSERT_TRUE(loop->enable());
  const std::size_t before = t_allocations;
  fw::LoopRequests rq;
  loop->run(rq);
  const std::size_t during = t_allocations - before;
  done = true;
  sender.join();
  receiver.stop();
  writer.stop();
  EXPECT_EQ(during, 0u);
  EXPECT_EQ(loop->supervisor().reason(), fw::StopReason::shutdown);
  EXPECT_GT(counters.accepted.load(), 100u);
  EXPECT_GT(state.sent(), 100u);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last ones in flight on loopback
  stop_reading = true;
  reader.join();
  ::close(state_rx);
  EXPECT_EQ(received, state.sent());
}

}  // namespace

