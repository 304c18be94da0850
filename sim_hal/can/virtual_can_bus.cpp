// SPDX-License-Identifier: Apache-2.0
// VirtualCanLink/VirtualCanBus: ring queues under one mutex, monotonic stamps, injected faults.
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

#include <algorithm>
#include <chrono>

#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::sim {

using hal::BusState;
using hal::CanFrame;
using hal::ReceivedFrame;
using hal::SendStatus;
using hal::WaitStatus;

VirtualCanLink::VirtualCanLink(std::size_t queue_capacity) : a_(*this, queue_capacity), b_(*this, queue_capacity) {
  a_.peer_ = &b_;
  b_.peer_ = &a_;
}

VirtualCanBus::VirtualCanBus(VirtualCanLink& link, std::size_t capacity)
    : link_(&link), ring_(std::max<std::size_t>(capacity, 1)) {}

bool VirtualCanBus::push_locked(const ReceivedFrame& rx) noexcept {
  if (count_ == ring_.size()) return false;
  ring_[(head_ + count_) % ring_.size()] = rx;
  ++count_;
  readable_.notify_all();
  return true;
}

SendStatus VirtualCanBus::send(const CanFrame& frame) noexcept {
  const std::lock_guard lock(link_->mutex_);
  if (fail_next_ > 0) {
    --fail_next_;
    if (fail_how_ == SendStatus::queue_full) {
      ++counters_.tx_dropped;
      return SendStatus::queue_full;
    }
    ++counters_.tx_errors;
    return SendStatus::error;
  }
  if (state_ == BusState::bus_off || (frame.fd && !fd_enabled_)) {
    ++counters_.tx_errors;
    return SendStatus::error;
  }
  ++counters_.sent;
  if (drop_next_ > 0) {
    --drop_next_;
    ++lost_;
    return SendStatus::ok;
  }
  VirtualCanBus& peer = *peer_;
  if (peer.filtered_ && !hal::filter_accepts(std::span(peer.filter_.data(), peer.filter_count_), frame)) {
    ++peer.counters_.unexpected;
    return SendStatus::ok;
  }
  ReceivedFrame rx;
  rx.frame = frame;
  rx.rx_time_ns = hal::monotonic_now_ns();
  // A full receive queue loses the frame on the receiving side, as the kernel does (SO_RXQ_OVFL).
  if (!peer.push_locked(rx)) ++peer.counters_.rx_overflow;
  return SendStatus::ok;
}

std::size_t VirtualCanBus::receive(std::span<ReceivedFrame> out) noexcept {
  const std::lock_guard lock(link_->mutex_);
  std::size_t got = 0;
  while (got < out.size() && count_ > 0) {
    const ReceivedFrame& rx = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --count_;
    if (rx.frame.error()) {
      hal::apply_error_frame(rx.frame, state_, counters_);
      continue;
    }
    out[got++] = rx;
    ++counters_.received;
  }
  return got;
}

WaitStatus VirtualCanBus::wait_readable_until(std::int64_t deadline_ns) noexcept {
  std::unique_lock lock(link_->mutex_);
  // libstdc++'s steady_clock is CLOCK_MONOTONIC, the clock of deadline_ns.
  const std::chrono::steady_clock::time_point deadline{std::chrono::nanoseconds(deadline_ns)};
  return readable_.wait_until(lock, deadline, [this] { return count_ > 0; }) ? WaitStatus::readable
                                                                             : WaitStatus::timeout;
}

hal::CanCounters VirtualCanBus::counters() const noexcept {
  const std::lock_guard lock(link_->mutex_);
  return counters_;
}

BusState VirtualCanBus::state() const noexcept {
  const std::lock_guard lock(link_->mutex_);
  return state_;
}

bool VirtualCanBus::fd_enabled() const noexcept {
  const std::lock_guard lock(link_->mutex_);
  return fd_enabled_;
}

bool VirtualCanBus::set_filter(std::span<const canid_t> ids) noexcept {
  if (ids.size() > kMaxFilterIds) return false;
  const std::lock_guard lock(link_->mutex_);
  std::copy(ids.begin(), ids.end(), filter_.begin());
  filter_count_ = ids.size();
  filtered_ = true;
  return true;
}

void VirtualCanBus::clear_filter() noexcept {
  const std::lock_guard lock(link_->mutex_);
  filtered_ = false;
  filter_count_ = 0;
}

void VirtualCanBus::set_fd_enabled(bool on) noexcept {
  const std::lock_guard lock(link_->mutex_);
  fd_enabled_ = on;
}

void VirtualCanBus::drop_next_sends(std::uint32_t n) noexcept {
  const std::lock_guard lock(link_->mutex_);
  drop_next_ = n;
}

void VirtualCanBus::fail_next_sends(std::uint32_t n, SendStatus how) noexcept {
  const std::lock_guard lock(link_->mutex_);
  fail_next_ = n;
  fail_how_ = how;
}

void VirtualCanBus::inject_error_frame(const CanFrame& error_frame) noexcept {
  const std::lock_guard lock(link_->mutex_);
  ReceivedFrame rx;
  rx.frame = error_frame;
  rx.frame.raw.can_id |= CAN_ERR_FLAG;
  rx.rx_time_ns = hal::monotonic_now_ns();
  if (!push_locked(rx)) ++counters_.rx_overflow;
}

std::size_t VirtualCanBus::pending() const noexcept {
  const std::lock_guard lock(link_->mutex_);
  return count_;
}

std::uint64_t VirtualCanBus::frames_lost() const noexcept {
  const std::lock_guard lock(link_->mutex_);
  return lost_;
}

}  // namespace sslbpinn::sim
