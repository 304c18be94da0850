// SPDX-License-Identifier: Apache-2.0
// A simulation run: the firmware's loop on a virtual clock, its records into the run metrics.
#include "experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "sslbpinn/firmware/trajectory.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::simapp {
namespace {

// The run metrics from the loop's records: RMS of the norms at the true state, the largest
// weight norms, and the plot blocks.
class MetricsSink final : public firmware::TickSink {
 public:
  MetricsSink(const RunRequest& rq, RunResult& out, long ticks, double dt) : rq_(rq), out_(out), ticks_(ticks), dt_(dt) {
    if (rq.trace) out.trace.reserve(static_cast<std::size_t>(ticks));
  }

  void record(const firmware::TickRecord& r) noexcept override {
    if (!r.stepped) return;
    // The metrics are those of tracking the trajectory: the approach to its start is left out.
    if (r.approach) {
      ++out_.metrics.approach_ticks;
      return;
    }
    Metrics& m = out_.metrics;
    for (std::size_t i = 0; i < 4; ++i) m.max_theta_norm_net[i] = std::max(m.max_theta_norm_net[i], r.theta[i]);
    acc_.add(r.truth);
    if (rq_.trace) out_.trace.push_back(r);
    if (rq_.plot_block_ticks > 0) {
      for (std::size_t i = 0; i < firmware::kRmsCount; ++i) block_sum_[i] += r.truth[i];
      for (std::size_t i = 0; i < 4; ++i) block_theta_[i] += r.theta[i];
      if (++block_n_ == rq_.plot_block_ticks || r.tick + 1 == ticks_) {
        PlotRow row{r.t + dt_, {}, {}};
        for (std::size_t i = 0; i < firmware::kRmsCount; ++i) row.norms[i] = block_sum_[i] / static_cast<double>(block_n_);
        for (std::size_t i = 0; i < 4; ++i) row.theta[i] = block_theta_[i] / static_cast<double>(block_n_);
        out_.plot.push_back(row);
        block_sum_ = {};
        block_theta_ = {};
        block_n_ = 0;
      }
    }
  }
  [[nodiscard]] const firmware::RmsAccumulator& accumulator() const noexcept { return acc_; }

 private:
  const RunRequest& rq_;
  RunResult& out_;
  long ticks_;
  double dt_;
  firmware::RmsAccumulator acc_;
  RmsValues block_sum_{};
  std::array<double, 4> block_theta_{};
  long block_n_ = 0;
};

}  // namespace

firmware::FwConfig loop_config(const firmware::RuntimeConfig& config) {
  firmware::FwConfig c;
  c.runtime = config;
  c.loop.rate = config.simulation.rate;
  c.loop.duration = config.simulation.duration;
  c.bus.interface = "sim";
  const int n = config.plant.joints();
  c.joints.assign(static_cast<std::size_t>(n), firmware::JointConfig{});
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    firmware::JointConfig& jc = c.joints[static_cast<std::size_t>(j)];
    jc.name = "joint" + std::to_string(j + 1);
    jc.torque_max = jc.velocity_max = jc.position_max = kInf;
    jc.position_min = -kInf;
  }
  c.safety.frozen_ticks = 0;
  // The paper's set-up starts the plant where the paper does, with no approach; every other
  // trajectory starts from the plant's pose through one.
  if (!c.runtime.trajectory.approach.has_value())
    c.runtime.trajectory.approach = config.trajectory.source != firmware::TrajectorySource::paper;
  c.weights.init_bound = config.simulation.weight_init_bound;
  return c;
}

void check_trajectory(const firmware::RuntimeConfig& config, const std::string& source) {
  if (config.trajectory.source == firmware::TrajectorySource::stream)
    throw firmware::ConfigError(source, "trajectory.source", "\"stream\"",
                                "\"paper\", \"hold\", \"waypoints\", \"csv\" or \"multisine\" (set-points streamed at "
                                "run time need sslbpinn-fw's real clock)");
  std::vector<firmware::JointLimitsView> limits;
  for (const firmware::JointConfig& j : loop_config(config).joints)
    limits.push_back({j.name, j.position_min, j.position_max, j.velocity_max});
  (void)firmware::make_trajectory(config.trajectory, limits, source);
}

RunResult run_experiment(const firmware::RuntimeConfig& config, const RunRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  firmware::FwConfig fc = loop_config(config);
  fc.runtime.controller.method = request.method;
  fc.weights.seed = request.seed;
  const int joints = config.plant.joints();
  const bool gravity_net = config.controller.gravity_net;

  hal::VirtualClock clock;
  const std::unique_ptr<hal::JointActuators> arm = firmware::make_sim_actuators(fc, clock, request.seed);
  RunResult res;
  res.method = request.method;
  res.seed = request.seed;
  res.metrics.joints = joints;
  const long ticks = std::lround(config.simulation.duration * config.simulation.rate);
  MetricsSink sink(request, res, ticks, 1.0 / config.simulation.rate);
  const std::unique_ptr<firmware::ControlLoop> loop =
      firmware::make_control_loop(fc, *arm, clock, firmware::LoopOptions{.sink = &sink});
  loop->set_weights(request.initial ? *request.initial
                                    : firmware::draw_initial_weights(request.seed, config.simulation.weight_init_bound,
                                                                     joints, gravity_net, config.controller.network));
  firmware::LoopRequests requests;
  if (loop->enable()) loop->run(requests);
  loop->finish_safe_stop();

  Metrics& m = res.metrics;
  const firmware::WeightSet wf = loop->weights();
  const std::array<double, 4> theta_end = loop->theta_norms();
  for (std::size_t i = 0; i < 4; ++i) {
    m.max_theta_norm_net[i] = std::max(m.max_theta_norm_net[i], theta_end[i]);
    m.max_theta_norm = std::max(m.max_theta_norm, m.max_theta_norm_net[i]);
  }
  m.rms = sink.accumulator().rms();
  m.ticks = sink.accumulator().count();
  const firmware::ControllerCounts c = loop->controller_counts();
  m.projection_hits = c.projection_hits;
  m.projection_clips = c.projection_clips;
  m.loop_not_contracting = c.loop_not_contracting;
  res.final_weights = wf;
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace sslbpinn::simapp
