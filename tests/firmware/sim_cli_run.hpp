// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim's command line run in process: its exit code, stdout and stderr.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"

namespace sslbpinn::test {

struct Cli {
  int code;
  std::string out, err;
};

// args without the program name.
inline Cli cli(std::vector<std::string> args) {
  args.insert(args.begin(), "sslbpinn-sim");
  std::ostringstream out, err;
  const int code = simapp::run_cli(args, out, err);
  return {code, out.str(), err.str()};
}

}  // namespace sslbpinn::test
