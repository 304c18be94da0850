// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw's outputs and bus, checked and locked before the run (see fw_resources.hpp).
#include "sslbpinn/firmware/fw_resources.hpp"

#include <system_error>

#include "sslbpinn/firmware/fw_app.hpp"

namespace sslbpinn::firmware {

int FwResources::claim(const FwConfig& cfg, const FwOutputFlags& flags, const std::string& config_file,
                       std::FILE* log) {
  try {
    const struct {
      const std::string& path;
      bool flag;
      const char* flag_name;
      const char* key;
      OutputKind kind;
    } outputs[] = {
        {cfg.weights.save, !flags.weights_out.empty(), "--weights-out", "weights.save", OutputKind::replaced},
        {flags.stats_json, true, "--stats-json", "", OutputKind::replaced},
        {cfg.telemetry.csv, !flags.csv.empty(), "--csv", "telemetry.csv", OutputKind::streamed}};
    for (const auto& o : outputs)
      if (!o.path.empty())
        outputs_.push_back(OutputClaim::claim(o.path, o.flag ? o.flag_name : o.key,
                                              o.flag || config_file.empty() ? "command line" : config_file, o.kind));
    for (const ArmBus& b : arm_buses(cfg)) {
      try {
        buses_.push_back(ProcessLock::acquire(ProcessLock::can_interface_name(b.interface)));
      } catch (const LockBusy& e) {
        throw LockBusy(e.holder(), e.program(),
                       (b.interface == cfg.bus.interface ? "bus.interface " : "bus ") + b.interface);
      }
    }
  } catch (const ConfigError& e) {
    std::fprintf(log, "sslbpinn-fw: %s\n", e.what());
    return kExitBadInput;
  } catch (const LockBusy& e) {
    std::fprintf(log, "sslbpinn-fw: %s\n", e.what());
    return kExitRuntime;
  } catch (const std::system_error& e) {
    std::fprintf(log, "sslbpinn-fw: lock: %s\n", e.what());
    return kExitRuntime;
  }
  return kExitOk;
}

}  // namespace sslbpinn::firmware
