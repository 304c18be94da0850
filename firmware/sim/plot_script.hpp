// SPDX-License-Identifier: Apache-2.0
// Running the plot scripts (matplotlib) that sit beside sslbpinn-sim: found in the source tree, or
// under <prefix>/share/sslbpinn for an installed binary; checked before the first run.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace sslbpinn::simapp {

struct PlotError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct PlotScript {
  std::filesystem::path python;  // $SSLBPINN_PYTHON or /usr/bin/python3
  std::filesystem::path script;
};

// `source_path` is the script in the source tree; `env` the variable that overrides it. Throws
// PlotError (naming `flag`) when python, matplotlib and numpy or the script are missing.
[[nodiscard]] PlotScript find_plot_script(const std::string& source_path, const char* env, const std::string& flag);

// Runs a program with arguments (no shell); its exit status, or -1 if it could not start.
int spawn_wait(const std::vector<std::string>& argv);

}  // namespace sslbpinn::simapp
