// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim: the paper's two-link simulation, SS-LbPINN against the baseline, over many seeds.
#include <iostream>
#include <string>
#include <vector>

#include "cli.hpp"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  return sslbpinn::simapp::run_cli(args, std::cout, std::cerr);
}
