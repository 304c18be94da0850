// SPDX-License-Identifier: Apache-2.0
// The sslbpinn-sim command line: parses the flags, runs the (method, seed) runs on a thread
// pool and writes the table, the summary, the traces, the weights and the plots.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace sslbpinn::simapp {

// Exit codes: 0 success, 1 a failure while running or writing results, 2 bad input.
inline constexpr int kExitRunFailed = 1;
inline constexpr int kExitBadInput = 2;

// args[0] is the program name. The table goes to out; progress and errors to err.
int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace sslbpinn::simapp
