// SPDX-License-Identifier: Apache-2.0
// Names of the codec decode errors, for logs and test messages.
#include "sslbpinn/hal/decode.hpp"

namespace sslbpinn::hal {

std::string_view to_string(DecodeError e) noexcept {
  switch (e) {
    case DecodeError::none: return "none";
    case DecodeError::wrong_format: return "wrong_format";
    case DecodeError::wrong_id: return "wrong_id";
    case DecodeError::wrong_dlc: return "wrong_dlc";
    case DecodeError::other_motor: return "other_motor";
    case DecodeError::not_finite: return "not_finite";
  }
  return "?";
}

}  // namespace sslbpinn::hal
