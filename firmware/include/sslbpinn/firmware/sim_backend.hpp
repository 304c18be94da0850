// SimBackend: the in-process plant (RigidBodySim of the two-link arm), moving on the loop's clock
// under the last commanded torque (zero-order hold).
#pragma once

#include <memory>

#include "sslbpinn/firmware/backend.hpp"
#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::firmware {

class SimBackend final : public Backend {
 public:
  // `clock` stamps the feedback's receive time (the loop's clock); it must outlive the backend.
  SimBackend(const FwConfig& config, const hal::Clock& clock);
  ~SimBackend() override;
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  [[nodiscard]] std::string_view name() const noexcept override { return "sim"; }
  hal::ActuatorStatus enable(std::int64_t) noexcept override;
  hal::ActuatorStatus disable(std::int64_t) noexcept override;
  void read(std::int64_t deadline_ns, BackendFeedback& out) noexcept override;
  void write(const std::array<double, 2>& tau, double dt) noexcept override;
  [[nodiscard]] std::vector<std::pair<std::string, std::uint64_t>> counters() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sslbpinn::firmware
