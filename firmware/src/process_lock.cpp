// SPDX-License-Identifier: Apache-2.0
// Locks as listening abstract AF_UNIX sockets; the holder is found with SO_PEERCRED (see process_lock.hpp).
#include "sslbpinn/firmware/process_lock.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>
#include <thread>

namespace sslbpinn::firmware {
namespace {

constexpr std::size_t kMaxName = sizeof(sockaddr_un::sun_path) - 1;  // after the leading NUL

std::string holder_text(pid_t pid, const std::string& program, std::string_view subject) {
  std::string out = subject.empty() ? std::string("in use by ") : std::string(subject) + " is in use by ";
  if (pid <= 0) return out + "another process (its pid is not visible here)";
  return out + (program.empty() ? std::string("process") : program) + " pid " + std::to_string(pid);
}

struct Address {
  sockaddr_un addr{};
  socklen_t len = 0;
};

Address abstract_address(std::string_view name) {
  Address a;
  a.addr.sun_family = AF_UNIX;
  a.addr.sun_path[0] = '\0';
  std::memcpy(a.addr.sun_path + 1, name.data(), name.size());
  a.len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
  return a;
}

std::string program_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/comm");
  std::string comm;
  std::getline(in, comm);
  return comm;
}

// The pid listening on `a`: 0 when nobody listens (the holder is between bind and listen, or just
// exited), -1 when the holder cannot be asked (its backlog is full).
pid_t listening_pid(const Address& a) {
  const int c = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (c < 0) return -1;
  pid_t pid = -1;
  if (::connect(c, reinterpret_cast<const sockaddr*>(&a.addr), a.len) == 0) {
    ucred cred{};
    socklen_t len = sizeof cred;
    if (::getsockopt(c, SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) pid = cred.pid;
  } else if (errno == ECONNREFUSED || errno == ENOENT) {
    pid = 0;
  }
  ::close(c);
  return pid;
}

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 14695981039346656037ULL;
  for (const char ch : s) h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ULL;
  return h;
}

}  // namespace

LockBusy::LockBusy(pid_t holder, std::string program, std::string_view subject)
    : std::runtime_error(holder_text(holder, program, subject)), holder_(holder), program_(std::move(program)) {}

ProcessLock::~ProcessLock() {
  if (fd_ >= 0) ::close(fd_);
}

ProcessLock::ProcessLock(ProcessLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

ProcessLock& ProcessLock::operator=(ProcessLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

ProcessLock ProcessLock::acquire(std::string_view name) {
  if (name.empty() || name.size() > kMaxName)
    throw std::invalid_argument("lock name of " + std::to_string(name.size()) + " bytes; allowed: 1 to " +
                                std::to_string(kMaxName));
  const Address a = abstract_address(name);
  // A holder may be between bind and listen, or exit while we look: ask again a few times.
  pid_t holder = -1;
  for (int attempt = 0; attempt < 50; ++attempt) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) throw std::system_error(errno, std::generic_category(), "lock socket");
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&a.addr), a.len) == 0) {
      if (::listen(fd, SOMAXCONN) != 0) {
        const int e = errno;
        ::close(fd);
        throw std::system_error(e, std::generic_category(), "lock listen");
      }
      return ProcessLock(fd);
    }
    const int e = errno;
    ::close(fd);
    if (e != EADDRINUSE) throw std::system_error(e, std::generic_category(), "lock bind");
    holder = listening_pid(a);
    if (holder != 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  throw LockBusy(holder > 0 ? holder : 0, holder > 0 ? program_of(holder) : std::string());
}

std::string ProcessLock::can_interface_name(std::string_view iface) {
  return "sslbpinn/can/" + std::string(iface);
}

std::string ProcessLock::output_file_name(const std::filesystem::path& file) {
  const std::filesystem::path resolved = std::filesystem::weakly_canonical(std::filesystem::absolute(file));
  const std::filesystem::path dir = resolved.parent_path();
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0)
    throw std::system_error(errno, std::generic_category(), "lock of " + file.string() + ": " + dir.string());
  char prefix[64];
  std::snprintf(prefix, sizeof prefix, "sslbpinn/file/%llx:%llx/", static_cast<unsigned long long>(st.st_dev),
                static_cast<unsigned long long>(st.st_ino));
  const std::string name = resolved.filename().string();
  std::string out = prefix + name;
  if (out.size() > kMaxName) {
    char hash[24];
    std::snprintf(hash, sizeof hash, "#%016llx", static_cast<unsigned long long>(fnv1a(name)));
    out = prefix + std::string(hash);
  }
  return out;
}

}  // namespace sslbpinn::firmware
