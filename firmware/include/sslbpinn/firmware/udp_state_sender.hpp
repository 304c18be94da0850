// SPDX-License-Identifier: Apache-2.0
// The arm's state out over UDP, one JSON object per datagram, for plots (PlotJuggler's UDP
// server with its JSON parser) and for the program that streams the set-points
// (docs/live-link.md). Called from the telemetry thread with each tick record; never blocks.
#pragma once

#include <netinet/in.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/udp_endpoint.hpp"

namespace sslbpinn::firmware {

// One record as a JSON object:
//   {"timestamp": t, "t": t, "tick": n, "state": "running", "approach": false, "stepped": true,
//    "e": |e|, "tau": |tau|, "joints": {"<name>": {"q": .., "qd": .., "q_d": .., "qd_d": .., "e": ..,
//    "r": .., "tau": ..}, ...}}
// Numbers with %.9g, non-finite ones as null; names and state escaped as JSON strings. Writes at
// most size - 1 bytes and a terminating NUL into buf and, like snprintf, returns the length the
// whole text has: the text is complete when that is < size. Allocates nothing.
std::size_t format_state_datagram(const TickRecord& r, std::span<const std::string> names, std::string_view state_text,
                                  char* buf, std::size_t size) noexcept;

class UdpStateSender {
 public:
  static constexpr std::size_t kMaxDatagram = 8192;  // 8 joints with long names fit

  // Sends the records whose tick is a multiple of `decimation` (>= 1; the CSV's rule for
  // csv_every), so the datagrams line up with the CSV's rows. Throws std::runtime_error when no
  // socket can be had, std::invalid_argument for a decimation < 1.
  UdpStateSender(const sockaddr_in& endpoint, std::vector<std::string> joint_names, int decimation);

  // Formats and sends (non-blocking). A failed send (nobody's buffer, no route) is counted, never
  // thrown or waited for.
  void offer(const TickRecord& r, std::string_view state_text) noexcept;

  [[nodiscard]] std::uint64_t sent() const noexcept { return sent_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t send_errors() const noexcept { return errors_.load(std::memory_order_relaxed); }
  [[nodiscard]] int last_errno() const noexcept { return last_errno_.load(std::memory_order_relaxed); }

 private:
  UdpSocket socket_;
  sockaddr_in endpoint_;
  std::vector<std::string> names_;
  std::int64_t decimation_;
  char buf_[kMaxDatagram];
  std::atomic<std::uint64_t> sent_{0}, errors_{0};
  std::atomic<int> last_errno_{0};
};

}  // namespace sslbpinn::firmware
