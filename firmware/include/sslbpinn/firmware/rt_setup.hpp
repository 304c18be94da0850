// SPDX-License-Identifier: Apache-2.0
// Real-time set-up of the process and the loop thread: memory locking, prefaulting, SCHED_FIFO, CPU, DMA latency.
#pragma once

#include <string>
#include <vector>

#include "sslbpinn/firmware/fw_config.hpp"

namespace sslbpinn::firmware {

struct RtStep {
  std::string name;    // "mlockall", "sched_fifo", ...
  bool ok = false;
  std::string detail;  // what was done, or the warning (with the privilege that is missing)
};

// Holds /dev/cpu_dma_latency open (the request lasts as long as the file is open).
class RtSetup {
 public:
  RtSetup() = default;
  RtSetup(const RtSetup&) = delete;
  RtSetup& operator=(const RtSetup&) = delete;
  ~RtSetup();

  // Applies every step the configuration asks for to the process and the calling thread (the
  // loop thread: start non-real-time threads before). Never fails: a missing privilege is a step
  // with ok = false and a warning.
  std::vector<RtStep> apply(const LoopConfig& loop);

 private:
  int dma_fd_ = -1;
};

// "rt: <name>: ok, <detail>" / "rt: warning: <name>: <detail>" lines.
[[nodiscard]] std::string format_steps(const std::vector<RtStep>& steps);

}  // namespace sslbpinn::firmware
