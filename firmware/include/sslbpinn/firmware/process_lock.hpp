// SPDX-License-Identifier: Apache-2.0
// A lock one process holds until it closes it or dies (even by SIGKILL): an abstract AF_UNIX
// socket bound to the lock's name and listening.
//
// The abstract socket namespace belongs to the network namespace, as CAN interfaces do, and needs
// neither a writable directory nor a lock file (the systemd unit runs with ProtectSystem=strict
// and RestrictAddressFamilies=AF_CAN AF_NETLINK AF_UNIX). The kernel frees the name when the last
// descriptor closes, so a crashed process never leaves a stale lock. A second process finds the
// holder by connecting: SO_PEERCRED gives the pid that listens. `ss -xlp | grep sslbpinn` lists
// the locks held.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sslbpinn::firmware {

// The lock is held by another process (or by this one under another name for the same thing).
class LockBusy : public std::runtime_error {
 public:
  // pid 0: the holder's pid is not visible (another pid namespace, or it did not answer).
  // The message: "<subject> is in use by <program> pid <holder>" ("in use by ..." without subject).
  LockBusy(pid_t holder, std::string program, std::string_view subject = {});
  [[nodiscard]] pid_t holder() const noexcept { return holder_; }
  [[nodiscard]] const std::string& program() const noexcept { return program_; }

 private:
  pid_t holder_;
  std::string program_;
};

class ProcessLock {
 public:
  ProcessLock() = default;
  ~ProcessLock();
  ProcessLock(ProcessLock&& other) noexcept;
  ProcessLock& operator=(ProcessLock&& other) noexcept;
  ProcessLock(const ProcessLock&) = delete;
  ProcessLock& operator=(const ProcessLock&) = delete;

  // Takes the lock `name` (at most 107 bytes). Throws LockBusy naming the holder ("in use by
  // sslbpinn-fw pid 1234"), std::system_error when no socket can be made.
  [[nodiscard]] static ProcessLock acquire(std::string_view name);

  // The lock of one CAN interface: one controller per bus.
  [[nodiscard]] static std::string can_interface_name(std::string_view iface);
  // The lock of one output file: its directory's device and inode and its name, so every path to
  // the same file (relative, through symlinks) takes the same lock. The directory must exist.
  [[nodiscard]] static std::string output_file_name(const std::filesystem::path& file);

  [[nodiscard]] bool held() const noexcept { return fd_ >= 0; }

 private:
  explicit ProcessLock(int fd) noexcept : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace sslbpinn::firmware
