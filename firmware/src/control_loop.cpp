// The dispatch on the number of joints (see control_loop.hpp); each N lives in its own
// translation unit (control_loop_n.cpp.in, control_loop_impl.hpp).
#include "sslbpinn/firmware/control_loop.hpp"

#include <stdexcept>

#include "sslbpinn/firmware/joint_count.hpp"

namespace sslbpinn::firmware {

// Defined for N = 1..8 by the generated translation units.
template <int N>
std::unique_ptr<ControlLoop> make_control_loop_n(const FwConfig&, hal::JointActuators&, hal::Clock&,
                                                 const LoopOptions&);
template <int N>
std::unique_ptr<hal::JointActuators> make_sim_actuators_n(const FwConfig&, const hal::Clock&, std::uint64_t);


std::unique_ptr<ControlLoop> make_control_loop(const FwConfig& config, hal::JointActuators& actuators,
                                               hal::Clock& clock, const LoopOptions& options) {
  if (actuators.joint_count() != config.joints.size())
    throw std::invalid_argument("actuators of " + std::to_string(actuators.joint_count()) + " joints for a loop of " +
                                std::to_string(config.joints.size()));
  return with_joint_count(config.joints.size(), [&](auto n) {
    return make_control_loop_n<decltype(n)::value>(config, actuators, clock, options);
  });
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
