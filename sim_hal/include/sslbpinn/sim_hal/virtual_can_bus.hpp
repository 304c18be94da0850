// SPDX-License-Identifier: Apache-2.0
// In-process virtual CAN bus: two endpoints with fixed-capacity queues and fault injection, for tests without kernel CAN.
#pragma once

#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "sslbpinn/hal/can_bus.hpp"

namespace sslbpinn::sim {

class VirtualCanLink;

// One end of a VirtualCanLink; behaves like a SocketCanBus on a two-node bus. Thread-safe, so a
// plant thread may serve one end while the loop runs on the other. Frames are stamped with
// CLOCK_MONOTONIC when sent. Unlike vcan there is no loopback to the sender.
class VirtualCanBus final : public hal::CanBus {
 public:
  static constexpr std::size_t kMaxFilterIds = 64;

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override;
  std::size_t receive(std::span<hal::ReceivedFrame> out) noexcept override;
  hal::WaitStatus wait_readable_until(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] hal::CanCounters counters() const noexcept override;
  [[nodiscard]] hal::BusState state() const noexcept override;
  [[nodiscard]] bool fd_enabled() const noexcept override;

  // Accept only these IDs, by the CAN_RAW_FILTER rule (hal::filter_accepts). Frames that do not
  // match are dropped and counted as `unexpected` here, where the kernel would drop them silently.
  // Returns false (filter unchanged) if there are more than kMaxFilterIds.
  bool set_filter(std::span<const canid_t> ids) noexcept;
  void clear_filter() noexcept;  // accept everything (the default)
  void set_fd_enabled(bool on) noexcept;

  // Fault injection, each applying to frames sent from this end:
  // the next n frames are lost on the wire (send reports ok, the peer never sees them);
  void drop_next_sends(std::uint32_t n) noexcept;
  // the next n sends fail with `how` (queue_full or error) and are counted like a socket would.
  void fail_next_sends(std::uint32_t n, hal::SendStatus how) noexcept;
  // Delivers an error frame (hal::make_bus_off_error_frame() etc.) to this end's receive queue, as
  // its controller would; receive() applies it to state() and counters(). While bus-off, sends fail.
  void inject_error_frame(const hal::CanFrame& error_frame) noexcept;

  [[nodiscard]] std::size_t pending() const noexcept;     // frames waiting in this end's queue
  [[nodiscard]] std::uint64_t frames_lost() const noexcept;  // dropped by drop_next_sends

 private:
  friend class VirtualCanLink;
  VirtualCanBus(VirtualCanLink& link, std::size_t capacity);
  bool push_locked(const hal::ReceivedFrame& rx) noexcept;  // false if the queue is full

  VirtualCanLink* link_;
  VirtualCanBus* peer_{nullptr};
  std::vector<hal::ReceivedFrame> ring_;  // sized once at construction
  std::size_t head_{0};
  std::size_t count_{0};
  std::condition_variable readable_;
  std::array<canid_t, kMaxFilterIds> filter_{};
  std::size_t filter_count_{0};
  bool filtered_{false};
  bool fd_enabled_{false};
  std::uint32_t drop_next_{0};
  std::uint32_t fail_next_{0};
  hal::SendStatus fail_how_{hal::SendStatus::queue_full};
  std::uint64_t lost_{0};
  hal::BusState state_{hal::BusState::error_active};
  hal::CanCounters counters_{};
};

// Two endpoints sharing one lock. Not movable: the endpoints point at it.
class VirtualCanLink {
 public:
  explicit VirtualCanLink(std::size_t queue_capacity = 256);
  VirtualCanLink(const VirtualCanLink&) = delete;
  VirtualCanLink& operator=(const VirtualCanLink&) = delete;
  VirtualCanLink(VirtualCanLink&&) = delete;
  VirtualCanLink& operator=(VirtualCanLink&&) = delete;
  ~VirtualCanLink() = default;

  // By convention the controller uses host() and the simulated drives use device().
  [[nodiscard]] VirtualCanBus& host() noexcept { return a_; }
  [[nodiscard]] VirtualCanBus& device() noexcept { return b_; }

 private:
  friend class VirtualCanBus;
  mutable std::mutex mutex_;
  VirtualCanBus a_;
  VirtualCanBus b_;
};

}  // namespace sslbpinn::sim
