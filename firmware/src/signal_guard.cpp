// SPDX-License-Identifier: Apache-2.0
// Signal roles and their handlers (see signal_guard.hpp).
//
// Everything a handler touches is static storage written before the handler can see it: the
// requests pointer and the crash sockets are published with release stores and read with acquire
// loads of lock-free atomics, and the handlers call only async-signal-safe functions (write,
// nanosleep, sigaction, raise).
#include "sslbpinn/firmware/signal_guard.hpp"

#include <linux/can.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace sslbpinn::firmware {
namespace {

std::atomic<bool> g_active{false};
std::atomic<LoopRequests*> g_requests{nullptr};
static_assert(std::atomic<LoopRequests*>::is_always_lock_free && std::atomic<int>::is_always_lock_free &&
              std::atomic<bool>::is_always_lock_free && std::atomic<std::size_t>::is_always_lock_free);

struct CrashSocket {
  int fd = -1;
  std::array<hal::CanFrame, SignalGuard::kMaxCrashFrames> frames{};
  std::size_t count = 0;
};
std::array<CrashSocket, SignalGuard::kMaxCrashSockets> g_crash_sockets{};
std::atomic<std::size_t> g_crash_socket_count{0};
enum CrashStop : int { kNotSent, kSending, kSent };
std::atomic<int> g_crash_stop{kNotSent};

// The dispositions before the guard, restored by its destructor.
std::array<struct sigaction, NSIG> g_previous{};
std::array<bool, NSIG> g_saved{};
stack_t g_previous_altstack{};
bool g_altstack_set = false;
// A stack overflow leaves no stack for the handler: it runs here. Static, so mlockall keeps it.
constexpr std::size_t kAltStackSize = 64 * 1024;
alignas(64) unsigned char g_altstack[kAltStackSize];

extern "C" void on_stop_signal(int sig) {
  LoopRequests* r = g_requests.load(std::memory_order_acquire);
  if (r == nullptr) return;
  int none = 0;
  r->signal.compare_exchange_strong(none, sig);  // the first one names the stop
  r->stop.store(true);
}

extern "C" void on_reenable_signal(int) {
  LoopRequests* r = g_requests.load(std::memory_order_acquire);
  if (r != nullptr) r->reenable.store(true);
}

// One frame, retried for a few milliseconds while the interface queue is full.
void send_frame(int fd, const hal::CanFrame& f) noexcept {
  const std::size_t mtu = f.fd ? CANFD_MTU : CAN_MTU;
  for (int attempt = 0; attempt < 5; ++attempt) {
    if (::write(fd, &f.raw, mtu) == static_cast<ssize_t>(mtu)) return;
    if (errno != ENOBUFS && errno != EAGAIN && errno != EINTR) return;
    const timespec pause{0, 1'000'000};
    ::nanosleep(&pause, nullptr);
  }
}

extern "C" void on_fatal_signal(int sig, siginfo_t*, void*) {
  const int saved_errno = errno;
  int expected = kNotSent;
  if (g_crash_stop.compare_exchange_strong(expected, kSending)) {
    const std::size_t n = g_crash_socket_count.load(std::memory_order_acquire);
    for (std::size_t s = 0; s < n; ++s)
      for (std::size_t i = 0; i < g_crash_sockets[s].count; ++i) send_frame(g_crash_sockets[s].fd, g_crash_sockets[s].frames[i]);
    g_crash_stop.store(kSent);
  } else {
    // Another thread is sending: dying now would end the process before its last frame.
    for (int waited = 0; waited < 100 && g_crash_stop.load() == kSending; ++waited) {
      const timespec pause{0, 1'000'000};
      ::nanosleep(&pause, nullptr);
    }
  }
  struct sigaction dfl{};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
  // Blocked in this handler, so pending until it returns; then the default action ends the
  // process with this signal (a hardware fault would also recur on the faulting instruction).
  ::raise(sig);
  errno = saved_errno;
}

bool is_realtime(int sig) noexcept { return sig >= SIGRTMIN && sig <= SIGRTMAX; }

// "HUP", "RTMIN+3", "RTMAX".
std::string short_name(int sig) { return sig == SIGRTMAX ? "RTMAX" : signal_name(sig).substr(3); }

// Short names, consecutive real-time signals as one range: "HUP INT RTMIN..RTMAX".
std::string joined(const std::vector<int>& sigs) {
  std::string s;
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    std::size_t last = i;
    if (is_realtime(sigs[i]))
      while (last + 1 < sigs.size() && sigs[last + 1] == sigs[last] + 1 && is_realtime(sigs[last + 1])) ++last;
    if (!s.empty()) s += ' ';
    s += short_name(sigs[i]);
    if (last > i) s += ".." + short_name(sigs[last]);
    i = last;
  }
  return s;
}

}  // namespace

SignalRole signal_role(int sig) noexcept {
  switch (sig) {
    case SIGHUP:
    case SIGINT:
    case SIGQUIT:
    case SIGTERM:
    case SIGUSR2:
    case SIGALRM:
    case SIGVTALRM:
    case SIGPROF:
    case SIGXCPU:  // also RLIMIT_RTTIME's soft limit: the loop used too much CPU without sleeping
    case SIGTSTP:  // its default stops the process, which freezes the loop with the last torque applied
    case SIGIO:
#ifdef SIGSTKFLT
    case SIGSTKFLT:
#endif
#ifdef SIGPWR
    case SIGPWR:
#endif
      return SignalRole::stop;
    case SIGUSR1: return SignalRole::reenable;
    case SIGPIPE:
    case SIGXFSZ:
    case SIGTTIN:
    case SIGTTOU: return SignalRole::ignore;
    case SIGSEGV:
    case SIGBUS:
    case SIGFPE:
    case SIGILL:
    case SIGABRT:
    case SIGSYS:
    case SIGTRAP: return SignalRole::crash;
    default: break;
  }
  return is_realtime(sig) ? SignalRole::stop : SignalRole::untouched;
}

std::string signal_name(int sig) {
  if (is_realtime(sig)) return sig == SIGRTMIN ? "SIGRTMIN" : "SIGRTMIN+" + std::to_string(sig - SIGRTMIN);
  const char* abbrev = sig > 0 ? sigabbrev_np(sig) : nullptr;
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

std::vector<int> signals_with_role(SignalRole role) {
  std::vector<int> out;
  for (int sig = 1; sig <= SIGRTMAX; ++sig)
    if (signal_role(sig) == role) out.push_back(sig);
  return out;
}

SignalGuard::SignalGuard(LoopRequests& requests) {
  if (g_active.exchange(true)) throw std::logic_error("SignalGuard: another guard is installed");
  g_crash_socket_count.store(0);
  g_crash_stop.store(kNotSent);
  g_requests.store(&requests, std::memory_order_release);

  stack_t ss{};
  ss.ss_sp = g_altstack;
  ss.ss_size = sizeof g_altstack;
  g_altstack_set = ::sigaltstack(&ss, &g_previous_altstack) == 0;

  for (int sig = 1; sig <= SIGRTMAX && sig < NSIG; ++sig) {
    const SignalRole role = signal_role(sig);
    if (role == SignalRole::untouched) continue;
    struct sigaction sa{};
    sigemptyset(&sa.sa_mask);
    switch (role) {
      case SignalRole::stop:
        sa.sa_handler = on_stop_signal;
        sa.sa_flags = SA_RESTART;
        break;
      case SignalRole::reenable:
        sa.sa_handler = on_reenable_signal;
        sa.sa_flags = SA_RESTART;
        break;
      case SignalRole::ignore: sa.sa_handler = SIG_IGN; break;
      case SignalRole::crash:
        sa.sa_sigaction = on_fatal_signal;
        sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
        sigfillset(&sa.sa_mask);
        break;
      case SignalRole::untouched: break;
    }
    if (sig == SIGHUP) {
      struct sigaction now{};
      if (::sigaction(sig, nullptr, &now) == 0 && (now.sa_flags & SA_SIGINFO) == 0 && now.sa_handler == SIG_IGN) {
        left_ignored_.push_back(sig);  // nohup: the caller wants the run to outlive the terminal
        continue;
      }
    }
    const auto u = static_cast<std::size_t>(sig);
    if (::sigaction(sig, &sa, &g_previous[u]) == 0) {
      g_saved[u] = true;
    } else {
      failed_.push_back(sig);
    }
  }
}

SignalGuard::~SignalGuard() {
  for (int sig = 1; sig < NSIG; ++sig) {
    const auto u = static_cast<std::size_t>(sig);
    if (g_saved[u]) ::sigaction(sig, &g_previous[u], nullptr);
    g_saved[u] = false;
  }
  if (g_altstack_set) ::sigaltstack(&g_previous_altstack, nullptr);
  g_altstack_set = false;
  g_crash_socket_count.store(0, std::memory_order_release);
  g_requests.store(nullptr, std::memory_order_release);
  g_active.store(false);
}

bool SignalGuard::add_crash_stop(int fd, std::span<const hal::CanFrame> frames) noexcept {
  const std::size_t n = g_crash_socket_count.load(std::memory_order_relaxed);
  if (n >= kMaxCrashSockets || frames.size() > kMaxCrashFrames || fd < 0) return false;
  CrashSocket& s = g_crash_sockets[n];
  s.fd = fd;
  std::copy(frames.begin(), frames.end(), s.frames.begin());
  s.count = frames.size();
  g_crash_socket_count.store(n + 1, std::memory_order_release);
  return true;
}

std::string SignalGuard::summary() const {
  const std::size_t sockets = g_crash_socket_count.load();
  std::size_t frames = 0;
  for (std::size_t s = 0; s < sockets; ++s) frames += g_crash_sockets[s].count;
  std::vector<int> stop = signals_with_role(SignalRole::stop);
  std::erase_if(stop, [&](int sig) {
    return std::find(left_ignored_.begin(), left_ignored_.end(), sig) != left_ignored_.end() ||
           std::find(failed_.begin(), failed_.end(), sig) != failed_.end();
  });
  std::string s = "signals: stop on " + joined(stop) + "; re-enable on USR1; crash stop on " +
                  joined(signals_with_role(SignalRole::crash)) + " (" + std::to_string(frames) + " frames to " +
                  std::to_string(sockets) + " CAN socket" + (sockets == 1 ? "" : "s") + "); ignored " +
                  joined(signals_with_role(SignalRole::ignore));
  if (!left_ignored_.empty()) s += "; " + joined(left_ignored_) + " ignored at start (nohup): left ignored";
  if (!failed_.empty()) s += "; could not install " + joined(failed_);
  return s;
}

}  // namespace sslbpinn::firmware
