// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim study and sslbpinn-sim merge: the grid's runs on a thread pool, appended to the
// results file as they finish (a stopped study resumes), shards, and the statistics and plots at
// the end (docs/studies.md).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace sslbpinn::simapp {

// args[0] is the program name, args[1] "study" or "merge". Exit codes as sslbpinn-sim's (cli.hpp).
int run_study_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int run_merge_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace sslbpinn::simapp
