// SPDX-License-Identifier: Apache-2.0
// SocketCanBus: CanBus over a Linux raw CAN socket (classic, and FD when the interface is FD);
// why it uses the socket as it does: docs/can.md, section 4.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include <linux/can/error.h>

#include "sslbpinn/hal/can_bus.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

struct SocketCanOptions {
  // Turn on CAN_RAW_FD_FRAMES when the interface MTU is CANFD_MTU. Off: classic only.
  bool allow_fd{true};
};

// The error classes the socket subscribes to (CAN_RAW_ERR_FILTER): every class that reports a
// fault on the wire or in the controller, each counted in CanCounters by apply_error_frame.
// Left out: CAN_ERR_CNT, which only flags the error counters in data[6..7] of another class.
inline constexpr can_err_mask_t kSocketCanErrorMask = CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL |
                                                      CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                                      CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;

// The step of open() that failed, so the error text can say what to do about it.
enum class SocketCanStep : std::uint8_t { socket, find_interface, interface_flags, bind, setsockopt, mtu };

// The message open() returns for `err` (an errno) at `step` on interface `ifname`. Public so
// every branch is testable on a machine whose kernel has no CAN.
[[nodiscard]] std::string socketcan_error_message(SocketCanStep step, std::string_view ifname, int err);

// One raw CAN socket, non-blocking, bound to one interface, receiving only the expected IDs
// plus error frames. Move-only; closes the socket on destruction.
class SocketCanBus final : public CanBus {
 public:
  // expected_ids: identifiers to receive (standard unless CAN_EFF_FLAG is set); an empty list
  // receives every data frame, as candump does without a filter.
  [[nodiscard]] static Result<SocketCanBus> open(std::string_view ifname,
                                                 std::span<const canid_t> expected_ids,
                                                 SocketCanOptions options = {});

  SocketCanBus(SocketCanBus&& other) noexcept;
  SocketCanBus& operator=(SocketCanBus&& other) noexcept;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;
  ~SocketCanBus() override;

  SendStatus send(const CanFrame& frame) noexcept override;
  std::size_t receive(std::span<ReceivedFrame> out) noexcept override;
  WaitStatus wait_readable_until(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] CanCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] BusState state() const noexcept override { return state_; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return fd_enabled_; }
  // Link down and up over rtnetlink (can_link.hpp), which frees the interface's queue. Needs
  // CAP_NET_ADMIN; without it the text says so and how to do it by hand.
  [[nodiscard]] std::string flush_tx_queue() override;

  // The socket: for the crash handler's stop frames (signal_guard.hpp), which cannot call send(),
  // and for waiting on several buses at once.
  [[nodiscard]] int native_handle() const noexcept override { return fd_; }

 private:
  SocketCanBus(int fd, std::string_view ifname, bool fd_enabled) noexcept;

  int fd_{-1};
  std::array<char, 16> ifname_{};  // IFNAMSIZ
  bool fd_enabled_{false};
  BusState state_{BusState::error_active};
  CanCounters counters_{};
};

}  // namespace sslbpinn::hal
