// SPDX-License-Identifier: Apache-2.0
// SimActuators: the simulated arm behind hal::JointActuators, in-process. The arm moves on the
// caller's clock under the torque last written (zero-order hold), however late the loop is.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <span>

#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/joint_actuators.hpp"
#include "sslbpinn/sim_hal/arm_model.hpp"
#include "sslbpinn/sim_hal/measurement_noise.hpp"
#include "sslbpinn/sim_hal/rigid_body_sim.hpp"

namespace sslbpinn::sim {

template <int N>
class SimActuators final : public hal::JointActuators {
 public:
  using Vec = core::Vec<N>;
  using Plant = RigidBodySim<ArmModel<N>>;

  struct Options {
    ArmModelConfig model{};
    Vec q0 = Vec::Zero(), qd0 = Vec::Zero();
    double rate = 1000.0;     // [Hz]: the plant integrates in steps of one period (1 / rate)
    int substeps = 1;         // RK4 steps per period
    bool noise = false;       // white Gaussian noise on the measured q and qd ...
    double snr_db = 60.0;     // ... at this signal-to-noise ratio
    std::uint64_t noise_seed = 0;
  };

  // `clock` must outlive the actuators. The plant's time starts at the first read.
  SimActuators(const Options& o, const hal::Clock& clock)
      : clock_(&clock),
        plant_(ArmModel<N>(o.model), o.q0, o.qd0),
        period_s_(1.0 / o.rate),
        period_ns_(std::llround(1e9 / o.rate)),
        substeps_(o.substeps),
        true_q_(o.q0),
        true_qd_(o.qd0) {
    if (o.noise) noise_.emplace(o.snr_db, o.noise_seed);
  }

  [[nodiscard]] std::string_view name() const noexcept override { return "sim"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return N; }

  hal::ActuatorStatus enable(std::int64_t) noexcept override {
    advance_to(clock_->now_ns());
    tau_.setZero();  // never resume with a torque from before the enable
    enabled_ = true;
    return hal::ActuatorStatus::success();
  }
  hal::ActuatorStatus disable(std::int64_t) noexcept override {
    advance_to(clock_->now_ns());
    enabled_ = false;
    return hal::ActuatorStatus::success();
  }
  [[nodiscard]] bool enabled() const noexcept override { return enabled_; }

  bool set_limp(bool limp) noexcept override {
    limp_ = limp;
    return true;
  }
  hal::ActuatorStatus command_torque(std::span<const double> tau) noexcept override {
    if (tau.size() != static_cast<std::size_t>(N))
      return hal::ActuatorStatus::failure(hal::ActuatorError::bad_command, -1, "%zu torques for %d joints",
                                          tau.size(), N);
    for (int j = 0; j < N; ++j) {
      const double t = tau[static_cast<std::size_t>(j)];
      if (!std::isfinite(t)) ++counters_.command_not_finite;
      next_tau_(j) = std::isfinite(t) && !limp_ ? t : 0.0;
    }
    return hal::ActuatorStatus::success();
  }
  // The arm moves up to now under the previous torque, then holds the new one. A disabled drive
  // produces no torque; the arm still moves (friction brings it to rest).
  hal::ActuatorStatus write() noexcept override {
    ++counters_.writes;
    advance_to(clock_->now_ns());
    tau_ = next_tau_;
    ++counters_.commands_sent;
    return hal::ActuatorStatus::success();
  }
  hal::ActuatorStatus read_until(std::int64_t) noexcept override {
    ++counters_.reads;
    const std::int64_t now = clock_->now_ns();
    if (plant_ns_ < 0) plant_ns_ = now;
    advance_to(now);
    true_q_ = plant_.q();
    true_qd_ = plant_.qd();
    Vec q = true_q_, qd = true_qd_;
    if (noise_) {
      q = noise_->apply(true_q_, 0);
      qd = noise_->apply(true_qd_, 1);
    }
    for (int j = 0; j < N; ++j) {
      hal::JointFeedback& f = feedback_[static_cast<std::size_t>(j)];
      f.position = q(j);
      f.velocity = qd(j);
      f.torque = enabled_ ? tau_(j) : 0.0;
      f.rx_time_ns = now;
      f.fresh = true;
    }
    ++counters_.replies;
    return hal::ActuatorStatus::success();
  }
  [[nodiscard]] const hal::JointFeedback& feedback(std::size_t joint) const noexcept override {
    return feedback_[joint];
  }
  [[nodiscard]] const hal::ActuatorCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] hal::CounterList counter_list() const override {
    return {{"plant_steps", steps_}, {"command_not_finite", counters_.command_not_finite}};
  }

  // The plant's true state at the last read (what the measurement was taken from), and the plant.
  [[nodiscard]] const Vec& true_q() const noexcept { return true_q_; }
  [[nodiscard]] const Vec& true_qd() const noexcept { return true_qd_; }
  [[nodiscard]] const Plant& plant() const noexcept { return plant_; }

 private:
  // Whole periods first, so a loop on time integrates exactly as an offline simulation does.
  void advance_to(std::int64_t now) noexcept {
    if (plant_ns_ < 0) return;
    const Vec t = enabled_ ? tau_ : Vec::Zero();
    while (now - plant_ns_ >= period_ns_) {
      plant_.step(t, period_s_, substeps_);
      plant_ns_ += period_ns_;
      ++steps_;
    }
    if (now > plant_ns_) {
      plant_.step(t, static_cast<double>(now - plant_ns_) * 1e-9, substeps_);
      plant_ns_ = now;
      ++steps_;
    }
  }

  const hal::Clock* clock_;
  Plant plant_;
  std::optional<MeasurementNoise<N>> noise_;
  double period_s_;
  std::int64_t period_ns_;
  int substeps_;
  bool enabled_ = false;
  Vec tau_ = Vec::Zero(), next_tau_ = Vec::Zero();
  bool limp_ = false;  // set_limp: every torque is zero
  Vec true_q_, true_qd_;
  std::int64_t plant_ns_ = -1;  // the clock time the plant state belongs to (-1: not started)
  std::uint64_t steps_ = 0;
  std::array<hal::JointFeedback, hal::kMaxJoints> feedback_{};
  hal::ActuatorCounters counters_{};
};

}  // namespace sslbpinn::sim
