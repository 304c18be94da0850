// SPDX-License-Identifier: Apache-2.0
// The control loop, the motor driver and the simulated drives in one thread on one virtual clock.
//
// RigBus is the host's CAN bus: whenever the driver sends, receives or waits, the lock-step CAN
// plant is serviced at the virtual time, and what the drives sent is delivered through a tap that
// may drop, delay, duplicate or alter it. Waiting advances the virtual clock to the next event (a
// delivery, the plant's next deadline or the caller's deadline), so a run is deterministic to
// the tick and takes no wall time. Frames are stamped with the virtual time they arrive.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace rig {

namespace hal = sslbpinn::hal;
namespace sim = sslbpinn::sim;

// Time passes only when the loop sleeps or a bus wait advances it. `before_sleep` may add a jump
// (a process stopped by SIGSTOP) on the sleep before a given deadline.
class VirtualClock final : public hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void sleep_until(std::int64_t deadline_ns) noexcept override {
    ++sleeps_;
    now_ = std::max(now_, deadline_ns);
    if (stall_at_sleep_ == sleeps_) now_ += stall_ns_;
  }
  void advance_to(std::int64_t t) noexcept { now_ = std::max(now_, t); }
  // The process is stopped for `ns` during its n-th sleep (1-based).
  void stall_on_sleep(std::int64_t n, std::int64_t ns) noexcept {
    stall_at_sleep_ = n;
    stall_ns_ = ns;
  }
  [[nodiscard]] std::int64_t sleeps() const noexcept { return sleeps_; }

 private:
  std::int64_t now_ = 1'000'000'000;
  std::int64_t sleeps_ = 0, stall_at_sleep_ = -1, stall_ns_ = 0;
};

// What happens to one frame from the drives on its way to the host: return how many copies
// arrive (0 = lost, 2 = duplicated), change the frame, or move its arrival later.
using Tap = std::function<int(hal::CanFrame& frame, std::int64_t now_ns, std::int64_t& arrive_ns)>;

class RigBus final : public hal::CanBus {
 public:
  // A reply reaches the host this long after the drive sent it (a frame at 1 Mbit/s and the
  // drive's turnaround).
  static constexpr std::int64_t kLatencyNs = 150'000;

  RigBus(sim::VirtualCanLink& link, VirtualClock& clock) : link_(&link), clock_(&clock) {}

  // nullptr: the drives are gone (the plant process was killed).
  void attach(sim::CanPlant* plant) noexcept { plant_ = plant; }
  Tap tap;
  // Extra frames the bus delivers to the host before each receive (a babbling node).
  std::function<void(std::int64_t now_ns, std::vector<hal::CanFrame>& out)> babble;

  struct Sent {
    std::int64_t t_ns;
    hal::CanFrame frame;
  };
  std::vector<Sent> sent;  // every frame the host sent, with its virtual time

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override {
    const hal::SendStatus s = link_->host().send(frame);
    sent.push_back({clock_->now_ns(), frame});
    pump();
    return s;
  }

  std::size_t receive(std::span<hal::ReceivedFrame> out) noexcept override {
    pump();
    if (babble) {
      std::vector<hal::CanFrame> extra;
      babble(clock_->now_ns(), extra);
      for (const hal::CanFrame& f : extra) arrive(f, clock_->now_ns());
    }
    std::size_t n = 0;
    while (n < out.size() && !arrivals_.empty() && arrivals_.front().rx_time_ns <= clock_->now_ns()) {
      out[n++] = arrivals_.front();
      arrivals_.pop_front();
    }
    return n;
  }

  hal::WaitStatus wait_readable_until(std::int64_t deadline_ns) noexcept override {
    for (;;) {
      pump();
      const std::int64_t now = clock_->now_ns();
      if (!arrivals_.empty() && arrivals_.front().rx_time_ns <= now) return hal::WaitStatus::readable;
      if (now >= deadline_ns) return hal::WaitStatus::timeout;
      std::int64_t next = deadline_ns;
      if (!arrivals_.empty()) next = std::min(next, arrivals_.front().rx_time_ns);
      if (plant_ != nullptr) next = std::min(next, std::max(now + 1, plant_->next_deadline_ns(now)));
      clock_->advance_to(next);
    }
  }

  [[nodiscard]] hal::CanCounters counters() const noexcept override { return link_->host().counters(); }
  [[nodiscard]] hal::BusState state() const noexcept override { return link_->host().state(); }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return clock_->now_ns(); }

 private:
  // Services the plant and moves what it sent into the arrivals, through the tap.
  void pump() noexcept {
    const std::int64_t now = clock_->now_ns();
    if (plant_ != nullptr) plant_->service(now);
    std::array<hal::ReceivedFrame, 64> buf{};
    for (std::size_t n; (n = link_->host().receive(buf)) > 0;)
      for (std::size_t i = 0; i < n; ++i) arrive(buf[i].frame, now);
  }
  void arrive(hal::CanFrame f, std::int64_t now) {
    std::int64_t at = now + kLatencyNs;
    const int copies = tap ? tap(f, now, at) : 1;
    for (int c = 0; c < copies; ++c) {
      hal::ReceivedFrame rx{};
      rx.frame = f;
      rx.rx_time_ns = at;
      // In arrival order (a delayed frame lets later ones pass).
      auto pos = std::upper_bound(arrivals_.begin(), arrivals_.end(), at,
                                  [](std::int64_t t, const hal::ReceivedFrame& r) { return t < r.rx_time_ns; });
      arrivals_.insert(pos, rx);
    }
  }

  sim::VirtualCanLink* link_;
  VirtualClock* clock_;
  sim::CanPlant* plant_ = nullptr;
  std::deque<hal::ReceivedFrame> arrivals_;
};

}  // namespace rig
