// SPDX-License-Identifier: Apache-2.0
// What one sslbpinn-fw process holds from before its first tick to its exit: its CAN interface
// (one controller per bus) and its output files, each checked and locked (output_file.hpp).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "sslbpinn/firmware/process_lock.hpp"

namespace sslbpinn::firmware {

// The outputs given on the command line (empty: not given; cfg then has the configuration's).
struct FwOutputFlags {
  std::string weights_out, csv, stats_json;
};

class FwResources {
 public:
  // Checks weights.save and --stats-json (replaced atomically at exit) and telemetry.csv
  // (streamed), locks them and, unless the bus is "sim", the CAN interface. Messages name the
  // flag or, when the path came from `config_file`, its key. On failure prints
  // "sslbpinn-fw: <why>" to `log` and returns kExitBadInput for a path that cannot be written,
  // kExitRuntime for a file or bus another process holds; kExitOk when all is held.
  int claim(const FwConfig& cfg, const FwOutputFlags& flags, const std::string& config_file, std::FILE* log);

 private:
  std::vector<ProcessLock> buses_;  // every CAN interface the joints are on
  std::vector<OutputClaim> outputs_;
};

}  // namespace sslbpinn::firmware
