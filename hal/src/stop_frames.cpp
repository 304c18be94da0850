// SPDX-License-Identifier: Apache-2.0
// Stop frames for a crash handler (see stop_frames.hpp).
#include "sslbpinn/hal/stop_frames.hpp"

#include "arm_layout.hpp"
#include "sslbpinn/hal/mit_drives.hpp"
#include "sslbpinn/hal/odrive_drives.hpp"

namespace sslbpinn::hal {

StopFrames encode_stop_frames(const CanArmConfig& config, std::size_t bus) noexcept {
  StopFrames out;
  const detail::ArmLayout layout = detail::arm_layout(config);
  for (const bool disable : {false, true}) {
    for (std::size_t g = 0; g < layout.count; ++g) {
      const detail::GroupLayout& group = layout.groups[g];
      if (group.bus != bus) continue;
      const bool mit = group.protocol == MotorProtocol::mit;
      for (std::size_t l = 0; l < group.count; ++l) {
        const JointMapping& m = config.joints[group.joints[l]].mapping;
        out.frames[out.count++] = disable ? (mit ? MitDrives::encode_disable(m) : OdriveDrives::encode_disable(m))
                                          : (mit ? MitDrives::encode_torque(m, 0.0) : OdriveDrives::encode_torque(m, 0.0));
      }
    }
  }
  return out;
}

}  // namespace sslbpinn::hal
