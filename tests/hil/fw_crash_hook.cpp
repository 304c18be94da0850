// SPDX-License-Identifier: Apache-2.0
// Test-only crash trigger of sslbpinn-fw-crash (tests/hil): the firmware linked with
// -Wl,--wrap=write, so its write() calls land here. The K-th CAN frame the process writes, with
// K = $SSLBPINN_TEST_CRASH_AT_FRAME, is not sent: the write dereferences a null pointer instead
// (SIGSEGV inside the loop's tick, in the drives' write()). Every other write, the crash handler's
// stop frames among them, goes through unchanged. Never part of the released program.
#include <linux/can.h>
#include <sys/socket.h>
#include <sys/types.h>

#include <atomic>
#include <cstdlib>

extern "C" ssize_t __real_write(int fd, const void* buf, size_t n);

namespace {

long g_crash_at = 0;  // 0: never
std::atomic<long> g_can_frames{0};
std::atomic<bool> g_crashed{false};

__attribute__((constructor)) void read_crash_frame() {
  if (const char* v = std::getenv("SSLBPINN_TEST_CRASH_AT_FRAME")) g_crash_at = std::strtol(v, nullptr, 10);
}

bool is_can_socket(int fd) {
  int domain = 0;
  socklen_t len = sizeof domain;
  return ::getsockopt(fd, SOL_SOCKET, SO_DOMAIN, &domain, &len) == 0 && domain == AF_CAN;
}

}  // namespace

extern "C" ssize_t __wrap_write(int fd, const void* buf, size_t n) {
  if (g_crash_at > 0 && !g_crashed.load() && (n == CAN_MTU || n == CANFD_MTU) && is_can_socket(fd) &&
      g_can_frames.fetch_add(1) + 1 == g_crash_at) {
    g_crashed.store(true);
    volatile int* volatile p = nullptr;
    *p = 0;
  }
  return __real_write(fd, buf, n);
}
