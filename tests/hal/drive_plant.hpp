// SPDX-License-Identifier: Apache-2.0
// Test fixture: simulated drives served on the device end of a bus, by hand or from a thread.
#pragma once

#include <array>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"
#include "sslbpinn/sim_hal/odrive_axis_emulator.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace sslbpinn::testing {

// The tests' common units: a millisecond of CLOCK_MONOTONIC, the AK80-9 ranges and the MIT
// fields' resolution in them (16-bit positions, 12-bit velocities and torques).
inline constexpr std::int64_t kMs = 1'000'000;
inline const hal::MitLimits& L = hal::kAk80_9Limits;
inline const double qp = hal::mit::quantum(L.p_min, L.p_max, 16);
inline const double qv = hal::mit::quantum(L.v_min, L.v_max, 12);
inline const double qt = hal::mit::quantum(L.t_min, L.t_max, 12);

// Holds up to 4 drives, MIT motors and ODrive axes in any mix, with a rotor state each, answers the
// frames arriving on `bus` and logs what it received (fixed capacity, so serving never allocates).
// Drives are numbered in the order they are added: state(i), mute(i) and set_sticky_error(i) take
// that number; mit(k) and odrive(k) the k-th drive of that kind.
class DrivePlant {
 public:
  static constexpr std::size_t kMax = 4;

  explicit DrivePlant(hal::CanBus& bus) : bus_(bus) {
    mit_.reserve(kMax);
    odrive_.reserve(kMax);
    drives_.reserve(kMax);
    log_.reserve(20000);
  }
  ~DrivePlant() { stop(); }
  DrivePlant(const DrivePlant&) = delete;
  DrivePlant& operator=(const DrivePlant&) = delete;

  void add_mit(const sim::MitEmulatorConfig& c) {
    mit_.emplace_back(c);
    drives_.push_back({false, mit_.size() - 1});
  }
  void add_odrive(const sim::OdriveEmulatorConfig& c) {
    odrive_.emplace_back(c);
    drives_.push_back({true, odrive_.size() - 1});
  }

  sim::MitMotorEmulator& mit(std::size_t k) { return mit_[k]; }
  sim::OdriveAxisEmulator& odrive(std::size_t k) { return odrive_[k]; }
  sim::MotorState& state(std::size_t i) { return state_[i]; }
  // A fault that persists in an ODrive axis: re-raised after every frame the axis handles, so
  // Clear_Errors cannot clear it and a closed-loop request is refused.
  void set_sticky_error(std::size_t i, std::uint32_t bits) {
    const std::lock_guard lock(mutex_);
    sticky_error_[i] = bits;
  }
  void mute(std::size_t i, bool on) {
    const std::lock_guard lock(mutex_);
    muted_[i] = on;
  }

  // Serves every pending frame; ODrive axes then emit what is due at now_ns (their own time base).
  void pump(std::int64_t now_ns) {
    const std::lock_guard lock(mutex_);
    std::array<hal::ReceivedFrame, 32> rx{};
    for (;;) {
      const std::size_t n = bus_.receive(rx);
      for (std::size_t k = 0; k < n; ++k) {
        if (log_.size() < log_.capacity()) log_.push_back(rx[k].frame);
        for (std::size_t i = 0; i < drives_.size(); ++i) {
          const Drive& d = drives_[i];
          if (!d.odrive) {
            hal::CanFrame reply;
            if (mit_[d.index].on_frame(rx[k].frame, state_[i], reply) && !muted_[i]) (void)bus_.send(reply);
            continue;
          }
          std::array<hal::CanFrame, 2> out{};
          const std::size_t m = odrive_[d.index].on_frame(rx[k].frame, now_ns, state_[i], out);
          if (sticky_error_[i] != 0) odrive_[d.index].raise_error(sticky_error_[i]);
          for (std::size_t j = 0; j < m && !muted_[i]; ++j) (void)bus_.send(out[j]);
        }
      }
      if (n < rx.size()) break;
    }
    for (std::size_t i = 0; i < drives_.size(); ++i) {
      if (!drives_[i].odrive) continue;
      std::array<hal::CanFrame, 2> out{};
      const std::size_t m = odrive_[drives_[i].index].poll(now_ns, state_[i], out);
      for (std::size_t j = 0; j < m && !muted_[i]; ++j) (void)bus_.send(out[j]);
    }
  }

  // Serves continuously on real monotonic time, for calls that block waiting for the drives.
  void start() {
    running_ = true;
    thread_ = std::thread([this] {
      while (running_) {
        (void)bus_.wait_readable_until(hal::monotonic_now_ns() + 200'000);
        pump(hal::monotonic_now_ns());
      }
    });
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  std::vector<hal::CanFrame> log() {
    const std::lock_guard lock(mutex_);
    return log_;
  }
  void clear_log() {
    const std::lock_guard lock(mutex_);
    log_.clear();
  }

 private:
  struct Drive {
    bool odrive;
    std::size_t index;  // into mit_ or odrive_
  };
  hal::CanBus& bus_;
  std::mutex mutex_;
  std::vector<sim::MitMotorEmulator> mit_;
  std::vector<sim::OdriveAxisEmulator> odrive_;
  std::vector<Drive> drives_;
  std::array<bool, kMax> muted_{};
  std::array<std::uint32_t, kMax> sticky_error_{};
  std::array<sim::MotorState, kMax> state_{};
  std::vector<hal::CanFrame> log_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace sslbpinn::testing
