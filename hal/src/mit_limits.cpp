// MIT-mode motor range presets, lookup by name and range validation.
#include <array>
#include <cmath>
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
  };
  const std::array<Range, 5> ranges{{{"p_min", "p_max", l.p_min, l.p_max},
                                     {"v_min", "v_max", l.v_min, l.v_max},
                                     {"t_min", "t_max", l.t_min, l.t_max},
                                     {"kp_min", "kp_max", l.kp_min, l.kp_max},
                                     {"kd_min", "kd_max", l.kd_min, l.kd_max}}};
  for (const Range& r : ranges) {
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi) || !(r.lo < r.hi)) {
      std::array<char, 160> buf{};
      std::snprintf(buf.data(), buf.size(), "%s = %g, %s = %g: both must be finite with %s < %s",
                    r.lo_name, r.lo, r.hi_name, r.hi, r.lo_name, r.hi_name);
      return buf.data();
    }
  }
  return {};
}

}  // namespace sslbpinn::hal
