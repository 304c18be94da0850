// The real-time loop over a Backend: absolute deadlines, read -> controller step -> safety -> write.
//
// A tick that ends after the next deadline is an overrun: it is counted, and the next deadline is
// the next period boundary after now (no burst of catch-up ticks). One tick allocates nothing,
// throws nothing and blocks only in the backend's read, up to its deadline.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "sslbpinn/firmware/backend.hpp"
#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/firmware/loop_stats.hpp"
#include "sslbpinn/firmware/safety_supervisor.hpp"
#include "sslbpinn/firmware/telemetry_ring.hpp"
#include "sslbpinn/firmware/weights_file.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::firmware {

// One tick as the telemetry thread sees it (what a CSV row needs).
struct TickRecord {
  std::int64_t tick = 0;
  double t = 0.0, dt = 0.0;
  std::array<double, 2> q{}, qd{}, q_d{}, qd_d{}, qdd_d{}, e{}, r{}, tau{};
  std::array<double, 4> theta{};  // |theta_M|, |theta_C|, |theta_F|, |theta_G| used at the tick
  std::array<double, 4> phi_M{}, phi_C{};
  std::array<double, 2> phi_F{}, phi_G{};
  double etilde = 0.0, skew = 0.0;
  SupervisorState state = SupervisorState::init;
  std::uint32_t stale_mask = 0;  // joints without fresh feedback
  bool stepped = false;  // the controller ran on this tick
};

using TickRing = TelemetryRing<TickRecord, 8192>;
using EventRing = TelemetryRing<Transition, 64>;

// Requests from signal handlers and other threads (lock-free flags).
struct LoopRequests {
  std::atomic<bool> stop{false};      // a terminating signal (SIGINT, SIGTERM, SIGHUP, ...)
  std::atomic<int> signal{0};         // which one, for the log
  std::atomic<bool> reenable{false};  // SIGUSR1 in on_safe_stop = "hold"; counts only in safe-stop
};

class ControlLoop {
 public:
  ControlLoop(const FwConfig& config, Backend& backend, hal::Clock& clock);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // Weights in the weights-file layout (M, C, F and, with gravity_net, G).
  void set_weights(const WeightSet& w);
  [[nodiscard]] WeightSet weights() const;
  [[nodiscard]] WeightCounts weight_counts() const;

  // Enables the drives (init -> enabling -> running or safe-stop). True when running.
  bool enable();
  // Runs until the duration ends, a signal arrives or (on_safe_stop = "exit") a safe stop.
  void run(LoopRequests& requests);

  // One tick for a loop woken at wake_ns for the deadline deadline_ns; `periods` is how many
  // periods passed since the previous tick's deadline (1 unless it overran). The controller
  // integrates at most safety.max_dt_periods periods; a tick that missed more than
  // safety.stall_periods periods (counting its own late wake-up) is a stall: it steps nothing and
  // stops. `stop_signal` is the terminating signal's number (0: none). Public for tests.
  void tick(std::int64_t deadline_ns, std::int64_t wake_ns, std::int64_t periods, int stop_signal) noexcept;
  // The stop actions after a tick moved to safe-stop: disable the drives, flush on bus reasons.
  void finish_safe_stop();

  [[nodiscard]] const SafetySupervisor<kFwJoints>& supervisor() const noexcept;
  [[nodiscard]] LoopStats& stats() noexcept;
  [[nodiscard]] TickRing& ticks() noexcept;
  [[nodiscard]] EventRing& events() noexcept;
  [[nodiscard]] std::int64_t period_ns() const noexcept;
  [[nodiscard]] std::int64_t tick_count() const noexcept;
  // Messages of the stop actions (flush result), for the log.
  [[nodiscard]] const std::string& stop_log() const noexcept;
  [[nodiscard]] bool stop_pending() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sslbpinn::firmware
