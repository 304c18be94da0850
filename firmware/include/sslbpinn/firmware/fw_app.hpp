// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw as a function: command line, set-up, the run, the exit summary and the exit code.
#pragma once

namespace sslbpinn::firmware {

// Exit codes of sslbpinn-fw.
enum ExitCode : int {
  kExitOk = 0,         // the run ended by --duration or SIGINT/SIGTERM, motors stopped
  kExitRuntime = 1,    // the bus or a file could not be opened or written
  kExitBadInput = 2,   // bad command line or configuration (the message names key, value, range)
  kExitSafeStop = 3,   // the supervisor stopped the run for a fault (stale feedback, a limit, ...)
  kExitFault = 4,      // the drives did not confirm the stop
};

int run_fw(int argc, char** argv);

}  // namespace sslbpinn::firmware
