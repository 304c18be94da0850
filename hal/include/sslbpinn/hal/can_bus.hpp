// SPDX-License-Identifier: Apache-2.0
// CanBus interface: non-blocking send/receive with deadline-bounded waiting, bus state and counters.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "sslbpinn/hal/can_frame.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::hal {

enum class SendStatus : std::uint8_t {
  ok,
  queue_full,  // ENOBUFS/EAGAIN: the frame was dropped and counted; callers never retry it
  error,       // anything else (interface down, FD frame on a classic bus, ...): counted
};

enum class WaitStatus : std::uint8_t { readable, timeout, error };

// ISO 11898 fault confinement as reported by the controller's error frames.
enum class BusState : std::uint8_t { error_active, error_warning, error_passive, bus_off };

[[nodiscard]] std::string_view to_string(SendStatus s) noexcept;
[[nodiscard]] std::string_view to_string(WaitStatus s) noexcept;
[[nodiscard]] std::string_view to_string(BusState s) noexcept;

// Every anomaly a bus can see, counted since open. Counters only grow.
struct CanCounters {
  std::uint64_t sent{0};
  std::uint64_t received{0};      // data frames handed to the caller
  std::uint64_t tx_dropped{0};    // queue full on send
  std::uint64_t tx_errors{0};     // other send failures
  std::uint64_t rx_overflow{0};   // frames the kernel dropped for this socket (SO_RXQ_OVFL)
  std::uint64_t error_frames{0};  // every error frame seen
  std::uint64_t bus_off{0};
  std::uint64_t error_passive{0};
  std::uint64_t error_warning{0};
  std::uint64_t restarted{0};
  std::uint64_t tx_timeouts{0};          // CAN_ERR_TX_TIMEOUT
  std::uint64_t controller_overflow{0};  // CAN_ERR_CRTL_RX/TX_OVERFLOW in the controller itself
  std::uint64_t lost_arbitration{0};     // CAN_ERR_LOSTARB: a frame of ours lost arbitration (resent)
  std::uint64_t protocol_errors{0};      // CAN_ERR_PROT: bit, form, stuff, CRC violations on the wire
  std::uint64_t bus_errors{0};           // CAN_ERR_BUSERROR (drivers with berr-reporting on)
  std::uint64_t transceiver_errors{0};   // CAN_ERR_TRX: CAN_H/CAN_L wiring faults the transceiver saw
  std::uint64_t ack_errors{0};           // CAN_ERR_ACK: nobody acknowledged a frame (drives unpowered)
  std::uint64_t unexpected{0};           // IDs nobody asked for, or reads that are not a frame
};

// A CAN interface as the per-tick path sees it. All calls are non-throwing and allocation-free;
// only wait_readable_until blocks, and never past its absolute deadline.
class CanBus {
 public:
  virtual ~CanBus() = default;

  virtual SendStatus send(const CanFrame& frame) noexcept = 0;
  // Copies up to out.size() pending data frames into `out` without blocking; returns how many.
  // Error frames are consumed here (they update state() and counters()) and never returned.
  virtual std::size_t receive(std::span<ReceivedFrame> out) noexcept = 0;
  // Blocks until a frame may be read or the absolute CLOCK_MONOTONIC deadline passes.
  // A deadline in the past polls once.
  virtual WaitStatus wait_readable_until(std::int64_t deadline_ns) noexcept = 0;

  [[nodiscard]] virtual CanCounters counters() const noexcept = 0;
  [[nodiscard]] virtual BusState state() const noexcept = 0;
  // True when FD frames may be sent (the interface MTU is CANFD_MTU).
  [[nodiscard]] virtual bool fd_enabled() const noexcept = 0;
  // The time on the clock received frames are stamped with and deadlines are given on
  // (CLOCK_MONOTONIC; a simulated bus may run on a virtual clock).
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept { return monotonic_now_ns(); }
  // Not for the tick (it may allocate and take up to a second): drops every frame still waiting to
  // be sent. A queue kept while the drives did not acknowledge goes out the moment the bus
  // returns, stale commands included. Returns what was done, for the log.
  [[nodiscard]] virtual std::string flush_tx_queue() { return "in-process bus: no interface queue to flush"; }
  // The file descriptor that poll(2) reports readable when a frame may be read, or -1 for a bus
  // without one (in-process buses): CanArm waits on several buses in one poll when all have one.
  [[nodiscard]] virtual int native_handle() const noexcept { return -1; }

 protected:
  CanBus() = default;
  CanBus(const CanBus&) = default;
  CanBus& operator=(const CanBus&) = default;
  CanBus(CanBus&&) = default;
  CanBus& operator=(CanBus&&) = default;
};

// True when `frame` is a data frame whose identifier is in `expected` with the same width
// (standard/extended) and is not a remote request: the rule CAN_RAW_FILTER applies with the
// mask CAN_SFF_MASK|CAN_EFF_FLAG|CAN_RTR_FLAG. An empty list accepts every data frame.
[[nodiscard]] bool filter_accepts(std::span<const canid_t> expected, const CanFrame& frame) noexcept;

// Applies one error frame (CAN_ERR_FLAG set) to the state and counters, as both the SocketCAN
// driver and the virtual bus must read error frames the same way. Every class bit of the frame is
// counted in its own counter (one frame often carries several, e.g. PROT with BUSERROR).
void apply_error_frame(const CanFrame& frame, BusState& state, CanCounters& counters) noexcept;

// Error frames as the kernel's CAN drivers produce them, for tests and simulators.
[[nodiscard]] CanFrame make_bus_off_error_frame() noexcept;
[[nodiscard]] CanFrame make_restarted_error_frame() noexcept;
[[nodiscard]] CanFrame make_controller_error_frame(std::uint8_t crtl_flags) noexcept;  // CAN_ERR_CRTL_*
[[nodiscard]] CanFrame make_tx_timeout_error_frame() noexcept;
// Any classes (CAN_ERR_*) with the error frame's eight data bytes (data[0] LOSTARB bit,
// data[1] CRTL, data[2..3] PROT type and location, data[4] TRX).
[[nodiscard]] CanFrame make_error_frame(canid_t classes, std::span<const std::uint8_t> data = {}) noexcept;

}  // namespace sslbpinn::hal
