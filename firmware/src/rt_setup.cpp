// SPDX-License-Identifier: Apache-2.0
// mlockall, prefaulted stack and heap, SCHED_FIFO, CPU affinity and /dev/cpu_dma_latency (see rt_setup.hpp).
#include "sslbpinn/firmware/rt_setup.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

namespace sslbpinn::firmware {
namespace {

constexpr std::size_t kStackPrefault = 512 * 1024;
constexpr std::size_t kHeapPrefault = 16 * 1024 * 1024;

std::string err() { return std::strerror(errno); }

// Touches kStackPrefault bytes of stack below the caller, so later growth does not page-fault.
__attribute__((noinline)) void prefault_stack() {
  unsigned char buf[kStackPrefault];
  std::memset(buf, 0, sizeof buf);
  asm volatile("" : : "r"(buf) : "memory");  // keep the stores
}

}  // namespace

RtSetup::~RtSetup() {
  if (dma_fd_ >= 0) ::close(dma_fd_);
}

std::vector<RtStep> RtSetup::apply(const LoopConfig& loop) {
  std::vector<RtStep> steps;
  if (loop.lock_memory) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      steps.push_back({"mlockall", true, "current and future pages locked"});
    } else {
      steps.push_back({"mlockall", false, err() + " (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK, ulimit -l)"});
    }
    // Freed heap stays with the process (no trim, no mmap'ed chunks), so prefaulted pages are reused.
    ::mallopt(M_TRIM_THRESHOLD, -1);
    ::mallopt(M_MMAP_MAX, 0);
    if (void* p = std::malloc(kHeapPrefault)) {
      auto* b = static_cast<volatile unsigned char*>(p);
      for (std::size_t i = 0; i < kHeapPrefault; i += 4096) b[i] = 0;
      std::free(p);
      steps.push_back({"prefault_heap", true, std::to_string(kHeapPrefault >> 20) + " MiB touched and kept"});
    } else {
      steps.push_back({"prefault_heap", false, "malloc failed"});
    }
    prefault_stack();
    steps.push_back({"prefault_stack", true, std::to_string(kStackPrefault >> 10) + " KiB touched"});
  }
  if (loop.priority > 0) {
    sched_param sp{};
    sp.sched_priority = loop.priority;
    const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
      steps.push_back({"sched_fifo", true, "priority " + std::to_string(loop.priority)});
    } else {
      steps.push_back({"sched_fifo", false,
                       "priority " + std::to_string(loop.priority) + ": " + std::strerror(rc) +
                           " (needs CAP_SYS_NICE or an rtprio limit); the loop runs SCHED_OTHER"});
    }
  }
  if (loop.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(loop.cpu), &set);
    const int rc = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
    steps.push_back({"cpu_affinity", rc == 0,
                     rc == 0 ? "CPU " + std::to_string(loop.cpu)
                             : "CPU " + std::to_string(loop.cpu) + ": " + std::strerror(rc) + "; not pinned"});
  }
  if (loop.dma_latency) {
    dma_fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    const std::int32_t zero = 0;
    if (dma_fd_ >= 0 && ::write(dma_fd_, &zero, sizeof zero) == static_cast<ssize_t>(sizeof zero)) {
      steps.push_back({"cpu_dma_latency", true, "held at 0 us"});
    } else {
      steps.push_back({"cpu_dma_latency", false, "/dev/cpu_dma_latency: " + err() + " (needs root); C-states unchanged"});
      if (dma_fd_ >= 0) ::close(dma_fd_);
      dma_fd_ = -1;
    }
  }
  return steps;
}

std::string format_steps(const std::vector<RtStep>& steps) {
  std::string s;
  for (const RtStep& st : steps)
    s += st.ok ? "rt: " + st.name + ": ok, " + st.detail + "\n" : "rt: warning: " + st.name + ": " + st.detail + "\n";
  return s;
}

}  // namespace sslbpinn::firmware
