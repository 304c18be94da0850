// SPDX-License-Identifier: Apache-2.0
// The one loop for other joint counts than the paper's two: 1, 3 and 7 joints of a planar arm on
// the in-process plant, on a virtual clock. The closed loop tracks, a tick allocates nothing, and
// the supervisor's per-joint limits stop on the joint that crossed them, by its name.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"
#include "counting_new.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace fw = sslbpinn::firmware;
namespace hal = sslbpinn::hal;
namespace sim = sslbpinn::sim;

using sslbpinn::testing::g_allocations;

namespace {

// Links of decreasing size, the proximal one of the paper's scale, with Coulomb friction.
fw::FwConfig planar_config(int n, double duration) {
  fw::FwConfig c;
  c.runtime.plant.kind = sim::ArmModelKind::planar;
  c.runtime.plant.links.clear();
  for (int i = 0; i < n; ++i) {
    const double f = 1.0 - 0.6 * i / std::max(1, n - 1);
    c.runtime.plant.links.push_back({6.0 * f, 0.6 * f, 0.3 * f, 0.25 * f * f, 5.0 * f, 1.0 * f});
  }
  c.runtime.simulation.q0.assign(static_cast<std::size_t>(n), 0.3);
  // The paper's trajectory from 0.3 rad away, with no approach: the first error is 0.3 per joint.
  c.runtime.trajectory.source = fw::TrajectorySource::paper;
  c.runtime.trajectory.approach = false;
  c.runtime.simulation.noise = false;
  c.joints.assign(static_cast<std::size_t>(n), fw::JointConfig{});
  for (int i = 0; i < n; ++i) {
    fw::JointConfig& j = c.joints[static_cast<std::size_t>(i)];
    j.name = "link" + std::to_string(i);
    j.motor_id = static_cast<std::uint32_t>(i + 1);
    j.torque_max = 1e4;
    j.velocity_max = 1e3;
    j.position_min = -100.0;
    j.position_max = 100.0;
  }
  c.loop.duration = duration;
  c.telemetry.status = false;
  fw::validate(c, "test");
  return c;
}

// True tracking error |e| at each tick.
class TruthSink final : public fw::TickSink {
 public:
  void record(const fw::TickRecord& r) noexcept override {
    if (r.has_truth && errors.size() < errors.capacity()) errors.push_back(r.truth[0]);
    last = r;
  }
  std::vector<double> errors;
  fw::TickRecord last{};
};

double rms(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t k = from; k < to; ++k) s += v[k] * v[k];
  return std::sqrt(s / static_cast<double>(to - from));
}

struct LoopRun {
  std::unique_ptr<hal::VirtualClock> clock = std::make_unique<hal::VirtualClock>(1'000'000'000);
  std::unique_ptr<hal::JointActuators> arm;
  std::unique_ptr<fw::ControlLoop> loop;
  TruthSink sink;
};

LoopRun make_run(const fw::FwConfig& c) {
  LoopRun r;
  r.sink.errors.reserve(100000);
  r.arm = fw::make_sim_actuators(c, *r.clock, 0);
  r.loop = fw::make_control_loop(c, *r.arm, *r.clock, fw::LoopOptions{.sink = &r.sink});
  r.loop->set_weights(fw::draw_initial_weights(0, 0.1, static_cast<int>(c.joints.size()), false));
  return r;
}

class Joints : public ::testing::TestWithParam<int> {};

TEST_P(Joints, ClosedLoopTracksThePlanarArm) {
  const int n = GetParam();
  const int seconds = 4;
  const auto ticks = static_cast<std::size_t>(seconds * 1000);
  LoopRun r = make_run(planar_config(n, seconds));
  EXPECT_EQ(r.loop->joints(), n);
  ASSERT_TRUE(r.loop->enable());
  fw::LoopRequests rq;
  r.loop->run(rq);
  EXPECT_EQ(r.loop->supervisor().reason(), fw::StopReason::shutdown);
  ASSERT_EQ(r.sink.errors.size(), ticks);
  // From |e| = 0.3 sqrt(n) at t = 0 to the trajectory tracked within a few hundredths of a radian.
  EXPECT_DOUBLE_EQ(r.sink.errors[0], 0.3 * std::sqrt(static_cast<double>(n)));
  const double late = rms(r.sink.errors, ticks - 1000, ticks);
  // The paper's gains are tuned for two links: seven settle far slower (and are not held to the
  // same bound), but the error still falls.
  EXPECT_LT(late, n < 7 ? 0.05 : 0.35) << n << " joints";
  EXPECT_LT(late, (n < 7 ? 0.2 : 0.5) * rms(r.sink.errors, 0, 200)) << n << " joints";
  std::printf("%d joints: rms |e| first 0.2 s %.4f rad, last 1 s %.4f rad\n", n, rms(r.sink.errors, 0, 200), late);
}

TEST_P(Joints, TickAllocatesNothing) {
  const int n = GetParam();
  LoopRun r = make_run(planar_config(n, 0.0));
  ASSERT_TRUE(r.loop->enable());
  std::int64_t deadline = r.clock->now_ns() + r.loop->period_ns();
  const std::size_t before = g_allocations.load();
  for (int i = 0; i < 2000; ++i) {
    r.clock->advance_to(deadline);
    r.loop->tick(deadline, deadline, 1, 0);
    deadline += r.loop->period_ns();
  }
  EXPECT_EQ(g_allocations.load() - before, 0u) << n << " joints";
  EXPECT_EQ(r.loop->supervisor().state(), fw::SupervisorState::running);
  EXPECT_EQ(r.sink.last.joints, n);
}

// The last joint gets a torque limit the controller exceeds at once: the stop names that joint.
TEST_P(Joints, TorqueLimitStopsOnTheJointThatCrossedItByName) {
  const int n = GetParam();
  fw::FwConfig c = planar_config(n, 1.0);
  c.joints.back().torque_max = 1e-3;
  LoopRun r = make_run(c);
  ASSERT_TRUE(r.loop->enable());
  fw::LoopRequests rq;
  r.loop->run(rq);
  EXPECT_EQ(r.loop->supervisor().reason(), fw::StopReason::torque_limit);
  const fw::Transition& t = r.loop->supervisor().last_transition();
  fw::Transition stop{};
  fw::Transition e;
  while (r.loop->events().pop(e))
    if (e.to == fw::SupervisorState::safe_stop) stop = e;
  EXPECT_EQ(stop.joint, n - 1);
  EXPECT_EQ(std::string(stop.text()).rfind("link" + std::to_string(n - 1) + ":", 0), 0u) << stop.text();
  EXPECT_LE(stop.tick, 1);
  (void)t;
}

INSTANTIATE_TEST_SUITE_P(OneThreeSeven, Joints, ::testing::Values(1, 3, 7));

TEST(JointsConfig, PlanarPlantMustMatchTheJointCount) {
  fw::FwConfig c = planar_config(3, 1.0);
  // A q0 of three for two joints: named by its key.
  c.joints.pop_back();
  try {
    fw::validate(c, "arm.toml");
    FAIL() << "three q0 for two joints were accepted";
  } catch (const fw::ConfigError& e) {
    EXPECT_EQ(e.key(), "simulation.q0");
  }
  c = planar_config(3, 1.0);
  c.runtime.simulation.q0.clear();
  c.joints.pop_back();
  try {
    fw::validate(c, "arm.toml");
    FAIL() << "a 3-link plant for 2 joints was accepted";
  } catch (const fw::ConfigError& e) {
    EXPECT_EQ(e.key(), "plant");
    EXPECT_NE(std::string(e.allowed()).find("plant.links = 2"), std::string::npos) << e.what();
  }
  c = planar_config(3, 1.0);
  c.runtime.controller.xi = {0.4, 0.4};
  try {
    fw::validate(c, "arm.toml");
    FAIL() << "two xi for three joints were accepted";
  } catch (const fw::ConfigError& e) {
    EXPECT_EQ(e.key(), "gains.xi");
    EXPECT_EQ(e.value(), "[0.4, 0.4] (2 values)");
    EXPECT_EQ(e.allowed(), "an array of 3 numbers, one per joint");
  }
}

}  // namespace
