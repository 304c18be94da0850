// SPDX-License-Identifier: Apache-2.0
// The dispatch on the number of joints (see control_loop.hpp); each N lives in its own
// translation unit (control_loop_n.cpp.in, control_loop_impl.hpp).
#include "sslbpinn/firmware/control_loop.hpp"

#include <stdexcept>

#include "sslbpinn/firmware/joint_count.hpp"
#include "sslbpinn/firmware/network_shape.hpp"

namespace sslbpinn::firmware {

// Defined by the generated translation units: the paper's shape for N = 1..8, the other shapes for
// kShapedJoints (network_shape.hpp; firmware/CMakeLists.txt lists them).
template <int N, core::BiasNode Bias, int Width>
std::unique_ptr<ControlLoop> make_control_loop_n(const FwConfig&, hal::JointActuators&, hal::Clock&,
                                                 const LoopOptions&);
template <int N>
std::unique_ptr<hal::JointActuators> make_sim_actuators_n(const FwConfig&, const hal::Clock&, std::uint64_t);


std::unique_ptr<ControlLoop> make_control_loop(const FwConfig& config, hal::JointActuators& actuators,
                                               hal::Clock& clock, const LoopOptions& options) {
  if (actuators.joint_count() != config.joints.size())
    throw std::invalid_argument("actuators of " + std::to_string(actuators.joint_count()) + " joints for a loop of " +
                                std::to_string(config.joints.size()));
  const NetworkShape& shape = config.runtime.controller.network;
  if (shape == NetworkShape{})
    return with_joint_count(config.joints.size(), [&](auto n) {
      return make_control_loop_n<decltype(n)::value, core::BiasNode::appended, 7>(config, actuators, clock, options);
    });
#ifndef SSLBPINN_PAPER_SHAPE_ONLY  // a build of the paper's shape alone (the HIL guest's firmware)
  if (config.joints.size() == static_cast<std::size_t>(kShapedJoints)) {
    using core::BiasNode;
    const bool inside = shape.bias == BiasNode::inside;
    switch (shape.width) {
      case 7:
        if (inside) return make_control_loop_n<kShapedJoints, BiasNode::inside, 7>(config, actuators, clock, options);
        break;
      case 16:
        return inside ? make_control_loop_n<kShapedJoints, BiasNode::inside, 16>(config, actuators, clock, options)
                      : make_control_loop_n<kShapedJoints, BiasNode::appended, 16>(config, actuators, clock, options);
      case 32:
        return inside ? make_control_loop_n<kShapedJoints, BiasNode::inside, 32>(config, actuators, clock, options)
                      : make_control_loop_n<kShapedJoints, BiasNode::appended, 32>(config, actuators, clock, options);
      default:
        break;
    }
  }
#endif
  throw std::invalid_argument("no loop compiled for " + std::to_string(config.joints.size()) +
                              " joints with network width " + std::to_string(shape.width) + ", bias " +
                              std::string(to_string(shape.bias)));
}

std::unique_ptr<hal::JointActuators> make_sim_actuators(const FwConfig& config, const hal::Clock& clock,
                                                        std::uint64_t noise_seed_of) {
  return with_joint_count(config.joints.size(),
                    [&](auto n) { return make_sim_actuators_n<decltype(n)::value>(config, clock, noise_seed_of); });
}

std::uint64_t noise_seed(std::uint64_t seed) noexcept {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace sslbpinn::firmware
