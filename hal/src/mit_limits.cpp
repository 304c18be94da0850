// SPDX-License-Identifier: Apache-2.0
// MIT-mode motor range presets, lookup by name and range validation.
#include <array>
#include <cstdio>

#include "sslbpinn/hal/mit_codec.hpp"

namespace sslbpinn::hal {

namespace {
constexpr std::array<MitPreset, 2> kPresets{{
    {"AK80-9", kAk80_9Limits},
    {"AK70-10", kAk70_10Limits},
}};
}  // namespace

std::span<const MitPreset> mit_presets() noexcept { return kPresets; }

Result<MitLimits> find_mit_preset(std::string_view name) {
  for (const MitPreset& p : kPresets) {
    if (p.name == name) return p.limits;
  }
  std::string msg = concat({"unknown MIT motor preset '", name, "'; known presets:"});
  for (const MitPreset& p : kPresets) msg.append(" ").append(p.name);
  msg.append(" (or give p_min..kd_max explicitly)");
  return Error{msg, 0};
}

std::string validate_mit_limits(const MitLimits& l) {
  struct Range {
    const char* lo_name;
    const char* hi_name;
    double lo, hi;
    double bound_lo, bound_hi;  // lo and hi must lie in [bound_lo, bound_hi]
    const char* unit;
  };
  const std::array<Range, 5> ranges{{{"p_min", "p_max", l.p_min, l.p_max, -kMitMaxPosition, kMitMaxPosition, "rad"},
                                     {"v_min", "v_max", l.v_min, l.v_max, -kMitMaxVelocity, kMitMaxVelocity, "rad/s"},
                                     {"t_min", "t_max", l.t_min, l.t_max, -kMitMaxTorque, kMitMaxTorque, "N m"},
                                     {"kp_min", "kp_max", l.kp_min, l.kp_max, 0.0, kMitMaxKp, "N m/rad"},
                                     {"kd_min", "kd_max", l.kd_min, l.kd_max, 0.0, kMitMaxKd, "N m s/rad"}}};
  for (const Range& r : ranges) {
    // Written so that NaN fails every comparison.
    if (!(r.lo >= r.bound_lo && r.lo < r.hi && r.hi <= r.bound_hi)) {
      std::array<char, 192> buf{};
      std::snprintf(buf.data(), buf.size(), "%s = %g, %s = %g: allowed %g <= %s < %s <= %g [%s]", r.lo_name, r.lo,
                    r.hi_name, r.hi, r.bound_lo, r.lo_name, r.hi_name, r.bound_hi, r.unit);
      return buf.data();
    }
  }
  return {};
}

}  // namespace sslbpinn::hal
