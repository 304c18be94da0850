// SPDX-License-Identifier: Apache-2.0
// Running the programs as processes in tests: output into files, a file-size limit (a write fault
// without root), a deadline; and a small tmpfs, a real full disk.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "temp_dir.hpp"

namespace sslbpinn::test {

struct ProcessOptions {
  std::filesystem::path out, err;  // stdout and stderr go here (empty: /dev/null)
  long fsize_limit = -1;           // RLIMIT_FSIZE in bytes (-1: none); SIGXFSZ ignored, so writes fail with EFBIG
  std::filesystem::path cwd;       // empty: the test's
};

// Starts argv[0] with the arguments; returns its pid.
inline pid_t start_process(const std::vector<std::string>& argv, const ProcessOptions& o = {}) {
  std::vector<char*> cargv;
  for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const auto redirect = [](const std::filesystem::path& p, int fd) {
    const int f = ::open(p.empty() ? "/dev/null" : p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (f >= 0) ::dup2(f, fd);
  };
  redirect(o.out, STDOUT_FILENO);
  redirect(o.err, STDERR_FILENO);
  if (!o.cwd.empty() && ::chdir(o.cwd.c_str()) != 0) ::_exit(126);
  if (o.fsize_limit >= 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // kept across exec
    const rlimit lim{static_cast<rlim_t>(o.fsize_limit), static_cast<rlim_t>(o.fsize_limit)};
    ::setrlimit(RLIMIT_FSIZE, &lim);
  }
  ::execv(cargv[0], cargv.data());
  ::_exit(127);
}

// The exit status, or -SIGNAL; kills the process (and returns -SIGKILL) after `timeout`.
inline int wait_process(pid_t pid, std::chrono::seconds timeout = std::chrono::seconds(60)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0) return -1000;
    if (std::chrono::steady_clock::now() > end) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

inline int run_process(const std::vector<std::string>& argv, const ProcessOptions& o = {},
                       std::chrono::seconds timeout = std::chrono::seconds(60)) {
  return wait_process(start_process(argv, o), timeout);
}

// Waits until `file` contains `text` (true) or the deadline passes (false).
inline bool wait_for_text(const std::filesystem::path& file, const std::string& text,
                          std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (read_all(file).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

inline std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + part.size())) ++n;
  return n;
}

// A tmpfs of `size` bytes mounted on a fresh directory: a file system that really fills up.
// mounted() is false where mounting is not permitted (not root, a container without
// CAP_SYS_ADMIN): the caller skips.
class SmallTmpfs {
 public:
  SmallTmpfs(const std::filesystem::path& dir, std::size_t size) : dir_(dir) {
    std::filesystem::create_directories(dir_);
    const std::string opts = "size=" + std::to_string(size) + ",mode=0755";
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, opts.c_str()) == 0;
    if (!mounted_) why_ = std::strerror(errno);
  }
  ~SmallTmpfs() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  SmallTmpfs(const SmallTmpfs&) = delete;
  SmallTmpfs& operator=(const SmallTmpfs&) = delete;
  [[nodiscard]] bool mounted() const { return mounted_; }
  [[nodiscard]] const std::string& why() const { return why_; }
  [[nodiscard]] const std::filesystem::path& path() const { return dir_; }

  // Fills what is left with a file "filler" (the last write fails with ENOSPC).
  void fill() const {
    const int fd = ::open((dir_ / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const std::string block(4096, 'f');
    while (::write(fd, block.data(), block.size()) > 0) {
    }
    for (char c = 'f'; ::write(fd, &c, 1) == 1;) {
    }
    ::close(fd);
  }

 private:
  std::filesystem::path dir_;
  bool mounted_ = false;
  std::string why_;
};

// Names of the entries of a directory, sorted.
inline std::vector<std::string> entries(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace sslbpinn::test
