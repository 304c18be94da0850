// SPDX-License-Identifier: Apache-2.0
// CAN frame value type with the kernel's canfd_frame layout, shared by drivers, codecs and simulators.
#pragma once

#include <linux/can.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>

namespace sslbpinn::hal {

// The kernel struct is the storage so a frame goes to and from a socket without conversion and
// what the codecs build is exactly what candump shows. Classic frames use len <= 8 and fd = false;
// the kernel's can_frame is layout-compatible with the first CAN_MTU bytes (can_dlc == len).
struct CanFrame {
  canfd_frame raw{};
  bool fd{false};  // written with CANFD_MTU; only meaningful on an FD-enabled bus

  // Standard (11-bit) unless `id` carries CAN_EFF_FLAG; payload beyond 8 bytes is cut.
  [[nodiscard]] static CanFrame classic(canid_t id, std::span<const std::uint8_t> payload) noexcept {
    CanFrame f;
    f.raw.can_id = id;
    const std::size_t n = std::min<std::size_t>(payload.size(), CAN_MAX_DLEN);
    std::copy_n(payload.begin(), n, f.raw.data);
    f.raw.len = static_cast<std::uint8_t>(n);
    return f;
  }
  [[nodiscard]] static CanFrame classic(canid_t id, std::initializer_list<std::uint8_t> payload) noexcept {
    return classic(id, std::span<const std::uint8_t>(payload.begin(), payload.size()));
  }
  // Payload beyond 64 bytes is cut; the kernel rounds odd FD lengths, so callers use 0..8,12,16,...
  [[nodiscard]] static CanFrame fd_frame(canid_t id, std::span<const std::uint8_t> payload,
                                         std::uint8_t flags = 0) noexcept {
    CanFrame f;
    f.fd = true;
    f.raw.can_id = id;
    f.raw.flags = flags;
    const std::size_t n = std::min<std::size_t>(payload.size(), CANFD_MAX_DLEN);
    std::copy_n(payload.begin(), n, f.raw.data);
    f.raw.len = static_cast<std::uint8_t>(n);
    return f;
  }

  [[nodiscard]] bool extended() const noexcept { return (raw.can_id & CAN_EFF_FLAG) != 0; }
  [[nodiscard]] bool remote() const noexcept { return (raw.can_id & CAN_RTR_FLAG) != 0; }
  [[nodiscard]] bool error() const noexcept { return (raw.can_id & CAN_ERR_FLAG) != 0; }
  // The identifier without the flag bits.
  [[nodiscard]] canid_t id() const noexcept {
    return raw.can_id & (extended() ? CAN_EFF_MASK : CAN_SFF_MASK);
  }
  [[nodiscard]] std::size_t size() const noexcept {
    return std::min<std::size_t>(raw.len, fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN);
  }
  [[nodiscard]] std::span<const std::uint8_t> payload() const noexcept { return {raw.data, size()}; }
  // A standard-ID data frame that is not FD: the only shape the motor protocols use.
  [[nodiscard]] bool is_classic_data() const noexcept {
    return !fd && !extended() && !remote() && !error();
  }
};

// Frames compare by what goes on the wire: id with flags, length, FD flags and the payload bytes
// (bytes past len are padding and ignored).
[[nodiscard]] inline bool operator==(const CanFrame& a, const CanFrame& b) noexcept {
  if (a.raw.can_id != b.raw.can_id || a.fd != b.fd || a.size() != b.size()) return false;
  if (a.fd && a.raw.flags != b.raw.flags) return false;
  return std::equal(a.raw.data, a.raw.data + a.size(), b.raw.data);
}

// A frame plus when it arrived. rx_time_ns is CLOCK_MONOTONIC, comparable with the loop's
// deadlines; kernel_stamp_realtime_ns is the kernel's SO_TIMESTAMP (CLOCK_REALTIME) when the
// driver has one, else 0.
struct ReceivedFrame {
  CanFrame frame;
  std::int64_t rx_time_ns{0};
  std::int64_t kernel_stamp_realtime_ns{0};
};

}  // namespace sslbpinn::hal
