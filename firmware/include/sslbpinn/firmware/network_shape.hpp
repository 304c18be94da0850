// SPDX-License-Identifier: Apache-2.0
// The shape of the controller's networks, chosen in the configuration ([network]): where each
// hidden layer's bias node sits and the hidden width; three hidden layers as in the paper
// (docs/math.md, section 2). Each shape is a compiled instantiation of the controller, as each
// joint count is: the paper's shape for 1 to 8 joints, the others for two joints (the paper's arm,
// what the network study sweeps).
#pragma once

#include <array>

#include "sslbpinn/core/tanh_net.hpp"

namespace sslbpinn::firmware {

struct NetworkShape {
  core::BiasNode bias = core::BiasNode::appended;  // "appended": width tanh units + 1; "inside": width - 1 + 1
  int width = 7;
  friend bool operator==(const NetworkShape&, const NetworkShape&) = default;
};

inline constexpr int kNetworkHiddenLayers = 3;
inline constexpr std::array<int, 3> kNetworkWidths{7, 16, 32};
inline constexpr int kShapedJoints = 2;  // the joint count the shapes other than the default are compiled for

// A build with SSLBPINN_NETWORK_SHAPES=OFF (the sanitizer and emulated presets: the other shapes'
// loops are the same template) and the HIL guest's firmware have the paper's shape only.
#ifdef SSLBPINN_PAPER_SHAPE_ONLY
inline constexpr bool kOtherShapesBuilt = false;
#else
inline constexpr bool kOtherShapesBuilt = true;
#endif

[[nodiscard]] constexpr bool width_compiled(int width) noexcept {
  for (int w : kNetworkWidths)
    if (w == width) return true;
  return false;
}
[[nodiscard]] constexpr bool shape_compiled(const NetworkShape& s, int joints) noexcept {
  return s == NetworkShape{} || (kOtherShapesBuilt && joints == kShapedJoints && width_compiled(s.width));
}

// kappa of a network In -> Out of this shape (core::TanhNet<In, Out, width, 3, bias>::kParams).
[[nodiscard]] constexpr int network_params(const NetworkShape& s, int in, int out) noexcept {
  const int units = s.bias == core::BiasNode::appended ? s.width : s.width - 1;
  const int phi = units + 1;
  return (in + 1) * s.width + (kNetworkHiddenLayers - 1) * phi * s.width + phi * out;
}

}  // namespace sslbpinn::firmware
