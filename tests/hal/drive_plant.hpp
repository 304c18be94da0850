// Test fixture: simulated drives served on the device end of a VirtualCanLink, by hand or from a thread.
#pragma once

#include <array>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/sim_hal/mit_motor_emulator.hpp"
#include "sslbpinn/sim_hal/odrive_axis_emulator.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace sslbpinn::testing {

// Holds up to 4 MIT motors or ODrive axes with a rotor state each, answers the frames arriving on
// `bus` and logs what it received (fixed capacity, so serving never allocates).
class DrivePlant {
 public:
  static constexpr std::size_t kMax = 4;

  explicit DrivePlant(sim::VirtualCanBus& bus) : bus_(bus) {
    mit_.reserve(kMax);
    odrive_.reserve(kMax);
    log_.reserve(20000);
  }
  ~DrivePlant() { stop(); }
  DrivePlant(const DrivePlant&) = delete;
  DrivePlant& operator=(const DrivePlant&) = delete;

  void add_mit(const sim::MitEmulatorConfig& c) { mit_.emplace_back(c); muted_.push_back(false); }
  void add_odrive(const sim::OdriveEmulatorConfig& c) {
    odrive_.emplace_back(c);
    muted_.push_back(false);
    sticky_error_.push_back(0);
  }

  sim::MitMotorEmulator& mit(std::size_t i) { return mit_[i]; }
  sim::OdriveAxisEmulator& odrive(std::size_t i) { return odrive_[i]; }
  sim::MotorState& state(std::size_t i) { return state_[i]; }
  // A fault that persists in the drive: re-raised after every frame the axis handles, so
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
        for (std::size_t i = 0; i < mit_.size(); ++i) {
          hal::CanFrame reply;
          if (mit_[i].on_frame(rx[k].frame, state_[i], reply) && !muted_[i]) (void)bus_.send(reply);
        }
        for (std::size_t i = 0; i < odrive_.size(); ++i) {
          std::array<hal::CanFrame, 2> out{};
          const std::size_t m = odrive_[i].on_frame(rx[k].frame, now_ns, state_[i], out);
          if (sticky_error_[i] != 0) odrive_[i].raise_error(sticky_error_[i]);
          for (std::size_t j = 0; j < m && !muted_[i]; ++j) (void)bus_.send(out[j]);
        }
      }
      if (n < rx.size()) break;
    }
    for (std::size_t i = 0; i < odrive_.size(); ++i) {
      std::array<hal::CanFrame, 2> out{};
      const std::size_t m = odrive_[i].poll(now_ns, state_[i], out);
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
  sim::VirtualCanBus& bus_;
  std::mutex mutex_;
  std::vector<sim::MitMotorEmulator> mit_;
  std::vector<sim::OdriveAxisEmulator> odrive_;
  std::vector<bool> muted_;
  std::vector<std::uint32_t> sticky_error_;
  std::array<sim::MotorState, kMax> state_{};
  std::vector<hal::CanFrame> log_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace sslbpinn::testing
