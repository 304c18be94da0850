// SPDX-License-Identifier: Apache-2.0
// The number of joints an arm may have, and the one place a run-time count becomes the
// compile-time N of the fixed-size code.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace sslbpinn::firmware {

// The most joints a configuration may have (hal::kMaxJoints; fw_config.hpp checks they agree).
inline constexpr int kMaxConfigJoints = 8;

// Calls f(std::integral_constant<int, N>{}) for N = joints, 1..8, and returns its result;
// std::invalid_argument for any other count (a validated configuration never has one).
template <typename F>
decltype(auto) with_joint_count(std::size_t joints, F&& f) {
  switch (joints) {
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    case 7: return f(std::integral_constant<int, 7>{});
    case 8: return f(std::integral_constant<int, 8>{});
    default: throw std::invalid_argument("1 to 8 joints, not " + std::to_string(joints));
  }
}

}  // namespace sslbpinn::firmware
