// hal::CanArm over a CanBus behind the Backend interface (see can_backend.hpp).
#include "sslbpinn/firmware/can_backend.hpp"

namespace sslbpinn::firmware {

hal::Result<std::unique_ptr<CanBackend>> CanBackend::create(hal::CanBus& bus, const FwConfig& config) {
  hal::CanBus* const buses[] = {&bus};
  hal::Result<hal::CanArm> a = hal::CanArm::create(buses, can_arm_config(config));
  if (!a) return a.error();
  return std::unique_ptr<CanBackend>(new CanBackend(std::move(a).value()));
}

void CanBackend::read(std::int64_t deadline_ns, BackendFeedback& out) noexcept {
  const hal::ActuatorStatus st = arm_.read_until(deadline_ns);
  for (std::size_t j = 0; j < 2; ++j) {
    const hal::JointFeedback& f = arm_.feedback(j);
    out.q[j] = f.position;
    out.qd[j] = f.velocity;
    out.rx_time_ns[j] = f.rx_time_ns;
  }
  out.stale_mask = arm_.stale_mask();
  out.saturated_mask = arm_.saturated_mask();
  out.bus = arm_.bus_state();
  // A missing reply is the stale mask's business; anything else stops the arm.
  out.fault = st.error == hal::ActuatorError::no_reply ? hal::ActuatorStatus::success() : st;
}

void CanBackend::write(const std::array<double, 2>& tau, double) noexcept {
  (void)arm_.command_torque(std::span<const double>(tau.data(), tau.size()));
  (void)arm_.write();
}

}  // namespace sslbpinn::firmware
