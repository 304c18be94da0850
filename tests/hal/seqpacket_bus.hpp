// SPDX-License-Identifier: Apache-2.0
// Test fixture: a CanBus over one end of an AF_UNIX SOCK_SEQPACKET pair, one frame per message: a
// bus with a file descriptor (native_handle) that poll(2) waits on, where the kernel has no CAN.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <optional>
#include <span>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::testing {

// Classic frames only; frames are stamped with CLOCK_MONOTONIC when read. Each end is used by one
// thread at a time.
class SeqpacketBus final : public hal::CanBus {
 public:
  explicit SeqpacketBus(int fd) noexcept : fd_(fd) {}
  SeqpacketBus(const SeqpacketBus&) = delete;
  SeqpacketBus& operator=(const SeqpacketBus&) = delete;
  ~SeqpacketBus() override {
    if (fd_ >= 0) ::close(fd_);
  }

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override {
    if (::send(fd_, &frame.raw, CAN_MTU, MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(CAN_MTU)) {
      ++counters_.sent;
      return hal::SendStatus::ok;
    }
    if (errno == EAGAIN) {
      ++counters_.tx_dropped;
      return hal::SendStatus::queue_full;
    }
    ++counters_.tx_errors;
    return hal::SendStatus::error;
  }
  std::size_t receive(std::span<hal::ReceivedFrame> out) noexcept override {
    std::size_t n = 0;
    while (n < out.size()) {
      hal::ReceivedFrame& rx = out[n];
      rx = hal::ReceivedFrame{};
      if (::recv(fd_, &rx.frame.raw, CAN_MTU, MSG_DONTWAIT) != static_cast<ssize_t>(CAN_MTU)) break;
      rx.rx_time_ns = hal::monotonic_now_ns();
      ++counters_.received;
      ++n;
    }
    return n;
  }
  hal::WaitStatus wait_readable_until(std::int64_t deadline_ns) noexcept override {
    for (;;) {
      const std::int64_t left = deadline_ns - hal::monotonic_now_ns();
      const timespec ts = hal::to_timespec(left > 0 ? left : 0);
      pollfd p{fd_, POLLIN, 0};
      const int r = ::ppoll(&p, 1, &ts, nullptr);
      if (r > 0) return (p.revents & POLLIN) != 0 ? hal::WaitStatus::readable : hal::WaitStatus::error;
      if (r == 0) return hal::WaitStatus::timeout;
      if (errno != EINTR) return hal::WaitStatus::error;
    }
  }
  [[nodiscard]] hal::CanCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] hal::BusState state() const noexcept override { return hal::BusState::error_active; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] int native_handle() const noexcept override { return fd_; }

 private:
  int fd_;
  hal::CanCounters counters_{};
};

// The two ends: host() for the arm, device() for the drives.
class SeqpacketLink {
 public:
  SeqpacketLink() {
    int sv[2] = {-1, -1};
    (void)::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv);
    host_.emplace(sv[0]);
    device_.emplace(sv[1]);
  }
  [[nodiscard]] SeqpacketBus& host() noexcept { return *host_; }
  [[nodiscard]] SeqpacketBus& device() noexcept { return *device_; }

 private:
  std::optional<SeqpacketBus> host_;
  std::optional<SeqpacketBus> device_;
};

}  // namespace sslbpinn::testing
