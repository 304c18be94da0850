// One second of the paper's trajectory from rest: the controller must produce finite torques.
#include <cstdio>
#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"
int main() {
  sslbpinn::core::Controller<2> c(sslbpinn::core::ControllerConfig<2>{});
  const sslbpinn::core::PaperTrajectory<2> traj;
  sslbpinn::core::Vec<2> tau = sslbpinn::core::Vec<2>::Zero();
  for (int k = 0; k < 1000; ++k) tau = c.step({sslbpinn::core::Vec<2>(0.1, -0.1), sslbpinn::core::Vec<2>::Zero()}, traj.sample(k * 1e-3), 1e-3);
  std::printf("tau = %g %g\n", tau(0), tau(1));
  return tau.allFinite() && tau.norm() > 0.0 ? 0 : 1;
}
