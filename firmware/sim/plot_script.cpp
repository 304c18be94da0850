// SPDX-License-Identifier: Apache-2.0
#include "plot_script.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <system_error>

extern char** environ;

namespace sslbpinn::simapp {

namespace fs = std::filesystem;

int spawn_wait(const std::vector<std::string>& argv) {
  std::vector<char*> cargv;
  for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, cargv[0], nullptr, nullptr, cargv.data(), environ) != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

PlotScript find_plot_script(const std::string& source_path, const char* env, const std::string& flag) {
  const auto env_or = [](const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return (v != nullptr && *v != '\0') ? std::string(v) : fallback;
  };
  PlotScript p{env_or("SSLBPINN_PYTHON", "/usr/bin/python3"), env_or(env, source_path)};
  std::error_code ec;
  // An installed binary finds the script beside its data: <prefix>/share/sslbpinn.
  if (!fs::is_regular_file(p.script, ec)) {
    const fs::path installed = fs::read_symlink("/proc/self/exe", ec).parent_path().parent_path() / "share/sslbpinn" /
                               fs::path(source_path).filename();
    if (!ec && fs::is_regular_file(installed, ec)) p.script = installed;
  }
  if (access(p.python.c_str(), X_OK) != 0)
    throw PlotError(flag + ": " + p.python.string() +
                    " is missing or not executable; install python3 and python3-matplotlib (or set SSLBPINN_PYTHON)");
  if (spawn_wait({p.python.string(), "-c", "import matplotlib, numpy"}) != 0)
    throw PlotError(flag + ": " + p.python.string() +
                    " cannot import matplotlib and numpy; install python3-matplotlib (apt) or matplotlib (pip)");
  if (!fs::is_regular_file(p.script, ec))
    throw PlotError(flag + ": plot script " + p.script.string() + " not found (set " + env + ")");
  return p;
}

}  // namespace sslbpinn::simapp
