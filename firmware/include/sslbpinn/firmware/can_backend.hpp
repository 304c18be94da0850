// CanBackend: the joints as MIT or ODrive drives through hal::CanArm over any hal::CanBus.
#pragma once

#include <memory>
#include <string>

#include "sslbpinn/firmware/backend.hpp"
#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::firmware {

class CanBackend final : public Backend {
 public:
  // `bus` must outlive the backend. Fails with the driver's message.
  [[nodiscard]] static hal::Result<std::unique_ptr<CanBackend>> create(hal::CanBus& bus, const FwConfig& config);

  [[nodiscard]] std::string_view name() const noexcept override { return "can"; }
  // The arm's enable sequence. A fault latched before (stuck TX queue, bus-off on write, a drive
  // fault) is cleared only when the sequence succeeds on a bus that is error-active again; on any
  // other bus state the enable fails with the bus state and the latched fault (hal::CanArm).
  hal::ActuatorStatus enable(std::int64_t deadline_ns) noexcept override { return arm_.enable(deadline_ns); }
  hal::ActuatorStatus disable(std::int64_t deadline_ns) noexcept override { return arm_.disable(deadline_ns); }
  void read(std::int64_t deadline_ns, BackendFeedback& out) noexcept override;
  void write(const std::array<double, 2>& tau, double dt) noexcept override;
  // The bus's flush (hal::CanBus::flush_tx_queue; on SocketCAN the link goes down and up).
  std::string flush_tx_queue() override { return arm_.flush_tx_queue(); }
  [[nodiscard]] std::vector<std::pair<std::string, std::uint64_t>> counters() const override {
    return arm_.counter_list();
  }
  [[nodiscard]] const hal::CanArm& arm() const noexcept { return arm_; }

 private:
  explicit CanBackend(hal::CanArm arm) : arm_(std::move(arm)) {}
  hal::CanArm arm_;
};

}  // namespace sslbpinn::firmware
