// Stop frames for a crash handler (see stop_frames.hpp).
#include "sslbpinn/hal/stop_frames.hpp"

#include <algorithm>

#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"

namespace sslbpinn::hal {

StopFrames encode_stop_frames(const MotorDriverConfig& config) noexcept {
  StopFrames out;
  const std::size_t n = std::min(config.joint_count, kMaxJoints);
  const bool mit = config.protocol == MotorProtocol::mit;
  for (std::size_t j = 0; j < n; ++j) {
    const JointMapping& m = config.joints[j];
    CanFrame& f = out.frames[out.count++];
    if (mit) {
      (void)mit::encode_command(m.motor_id, MitCommand{0.0, 0.0, 0.0, 0.0, 0.0}, m.mit_limits, f);
    } else {
      f = odrive::encode_set_input_torque(m.motor_id, 0.0F);
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint32_t id = config.joints[j].motor_id;
    out.frames[out.count++] = mit ? mit::make_special(id, mit::Special::exit_motor_mode)
                                  : odrive::encode_set_axis_state(id, odrive::kAxisStateIdle);
  }
  return out;
}

}  // namespace sslbpinn::hal
