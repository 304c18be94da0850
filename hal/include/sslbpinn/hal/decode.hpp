// SPDX-License-Identifier: Apache-2.0
// Decode outcome shared by the motor protocol codecs: a value or a reason, never an exception.
#pragma once

#include <cstdint>
#include <string_view>

namespace sslbpinn::hal {

// Why a frame was not accepted by a codec. Callers count these; none of them throws.
enum class DecodeError : std::uint8_t {
  none,
  wrong_format,  // remote, error, extended or FD frame where a classic data frame is expected
  wrong_id,      // the CAN identifier is not the one this decoder handles
  wrong_dlc,     // the payload length is not one the protocol defines
  other_motor,   // well-formed, but from (or for) a different motor/axis
  not_finite,    // a float field is NaN or infinite
};

[[nodiscard]] std::string_view to_string(DecodeError e) noexcept;

template <class T>
struct Decoded {
  T value{};
  DecodeError error{DecodeError::none};
  [[nodiscard]] bool ok() const noexcept { return error == DecodeError::none; }
};

}  // namespace sslbpinn::hal
