// SPDX-License-Identifier: Apache-2.0
// One second of the paper's trajectory from rest: the controller must produce finite torques, and
// the installed version header must agree with the version find_package found.
#include <cstdio>
#include <string_view>
#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
#include "sslbpinn/version.hpp"
int main() {
  sslbpinn::core::Controller<2> c(sslbpinn::core::ControllerConfig<2>{});
  const sslbpinn::core::PaperTrajectory<2> traj;
  sslbpinn::core::Vec<2> tau = sslbpinn::core::Vec<2>::Zero();
  for (int k = 0; k < 1000; ++k) tau = c.step({sslbpinn::core::Vec<2>(0.1, -0.1), sslbpinn::core::Vec<2>::Zero()}, traj.sample(k * 1e-3), 1e-3);
  std::printf("tau = %g %g, sslbpinn %.*s (package %s)\n", tau(0), tau(1), static_cast<int>(sslbpinn::kVersion.size()),
              sslbpinn::kVersion.data(), SSLBPINN_PACKAGE_VERSION);
  if (sslbpinn::kVersion != std::string_view(SSLBPINN_PACKAGE_VERSION)) return 1;
  return tau.allFinite() && tau.norm() > 0.0 ? 0 : 1;
}
