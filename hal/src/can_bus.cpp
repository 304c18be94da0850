// SPDX-License-Identifier: Apache-2.0
// CAN bus helpers shared by every CanBus: filter rule, error-frame decoding, names of enums.
#include "sslbpinn/hal/can_bus.hpp"

#include <linux/can/error.h>

#include <algorithm>

namespace sslbpinn::hal {

std::string_view to_string(SendStatus s) noexcept {
  switch (s) {
    case SendStatus::ok: return "ok";
    case SendStatus::queue_full: return "queue_full";
    case SendStatus::error: return "error";
  }
  return "?";
}

std::string_view to_string(WaitStatus s) noexcept {
  switch (s) {
    case WaitStatus::readable: return "readable";
    case WaitStatus::timeout: return "timeout";
    case WaitStatus::error: return "error";
  }
  return "?";
}

std::string_view to_string(BusState s) noexcept {
  switch (s) {
    case BusState::error_active: return "error-active";
    case BusState::error_warning: return "error-warning";
    case BusState::error_passive: return "error-passive";
    case BusState::bus_off: return "bus-off";
  }
  return "?";
}

bool filter_accepts(std::span<const canid_t> expected, const CanFrame& frame) noexcept {
  if (frame.error()) return false;
  if (expected.empty()) return true;
  if (frame.remote()) return false;
  for (const canid_t want : expected) {
    const bool want_ext = (want & CAN_EFF_FLAG) != 0 || (want & CAN_EFF_MASK) > CAN_SFF_MASK;
    if (want_ext != frame.extended()) continue;
    const canid_t mask = want_ext ? CAN_EFF_MASK : CAN_SFF_MASK;
    if ((want & mask) == frame.id()) return true;
  }
  return false;
}

void apply_error_frame(const CanFrame& frame, BusState& state, CanCounters& counters) noexcept {
  const canid_t cls = frame.raw.can_id & CAN_ERR_MASK;
  ++counters.error_frames;
  if ((cls & CAN_ERR_TX_TIMEOUT) != 0) ++counters.tx_timeouts;
  if ((cls & CAN_ERR_LOSTARB) != 0) ++counters.lost_arbitration;
  if ((cls & CAN_ERR_PROT) != 0) ++counters.protocol_errors;
  if ((cls & CAN_ERR_BUSERROR) != 0) ++counters.bus_errors;
  if ((cls & CAN_ERR_TRX) != 0) ++counters.transceiver_errors;
  if ((cls & CAN_ERR_ACK) != 0) ++counters.ack_errors;
  if ((cls & CAN_ERR_CRTL) != 0 && frame.raw.len > 1) {
    const std::uint8_t c = frame.raw.data[1];
    if ((c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0) ++counters.controller_overflow;
    // Passive wins over warning when both bits come in one frame: it is the worse state.
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      ++counters.error_passive;
      if (state != BusState::bus_off) state = BusState::error_passive;
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      ++counters.error_warning;
      if (state != BusState::bus_off) state = BusState::error_warning;
    } else if ((c & CAN_ERR_CRTL_ACTIVE) != 0) {
      if (state != BusState::bus_off) state = BusState::error_active;
    }
  }
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    ++counters.bus_off;
    state = BusState::bus_off;
  }
  // A restart (restart-ms or manual) leaves the controller error-active again.
  if ((cls & CAN_ERR_RESTARTED) != 0) {
    ++counters.restarted;
    state = BusState::error_active;
  }
}

namespace {
CanFrame error_frame(canid_t cls) noexcept {
  CanFrame f;
  f.raw.can_id = CAN_ERR_FLAG | cls;
  f.raw.len = CAN_ERR_DLC;
  return f;
}
}  // namespace

CanFrame make_bus_off_error_frame() noexcept { return error_frame(CAN_ERR_BUSOFF); }
CanFrame make_restarted_error_frame() noexcept { return error_frame(CAN_ERR_RESTARTED); }
CanFrame make_tx_timeout_error_frame() noexcept { return error_frame(CAN_ERR_TX_TIMEOUT); }
CanFrame make_error_frame(canid_t classes, std::span<const std::uint8_t> data) noexcept {
  CanFrame f = error_frame(classes & CAN_ERR_MASK);
  std::copy_n(data.begin(), std::min<std::size_t>(data.size(), CAN_ERR_DLC), f.raw.data);
  return f;
}
CanFrame make_controller_error_frame(std::uint8_t crtl_flags) noexcept {
  CanFrame f = error_frame(CAN_ERR_CRTL);
  f.raw.data[1] = crtl_flags;
  return f;
}

}  // namespace sslbpinn::hal
