// SPDX-License-Identifier: Apache-2.0
// SignalGuard with real signals: the role of every signal against Linux's default actions, the
// stop flags a raised signal sets, ignored signals turning into EPIPE / EFBIG, and real crashes
// (null write, stack overflow, SIGBUS on a truncated mapping, abort, a crashing thread, ...) in a
// forked child whose stop frames are read back from the socket it was given.
#include <fcntl.h>
#include <linux/can.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <ostream>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sslbpinn/firmware/signal_guard.hpp"
#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/stop_frames.hpp"

namespace sslbpinn::firmware {
namespace {

// Linux's default actions (signal(7)): every signal whose default ends or stops the process.
bool default_terminates_or_stops(int sig) {
  switch (sig) {
    case SIGCHLD:
    case SIGCONT:
    case SIGURG:
    case SIGWINCH: return false;
    default: return sig < SIGRTMIN ? sig <= 31 : sig <= SIGRTMAX;  // 32, 33: the C library's own
  }
}

TEST(SignalRoles, EveryCatchableSignalThatEndsOrStopsTheProcessHasARole) {
  for (int sig = 1; sig <= SIGRTMAX; ++sig) {
    const SignalRole role = signal_role(sig);
    if (sig == SIGKILL || sig == SIGSTOP) {
      EXPECT_EQ(role, SignalRole::untouched) << signal_name(sig);
    } else if (default_terminates_or_stops(sig)) {
      EXPECT_NE(role, SignalRole::untouched) << signal_name(sig) << " (" << sig << ") would end the run unhandled";
    } else {
      EXPECT_EQ(role, SignalRole::untouched) << signal_name(sig);
    }
  }
  EXPECT_EQ(signal_role(SIGUSR1), SignalRole::reenable);
  EXPECT_EQ(signals_with_role(SignalRole::ignore), (std::vector<int>{SIGPIPE, SIGTTIN, SIGTTOU, SIGXFSZ}));
  EXPECT_EQ(signals_with_role(SignalRole::crash),
            (std::vector<int>{SIGILL, SIGTRAP, SIGABRT, SIGBUS, SIGFPE, SIGSEGV, SIGSYS}));
  const std::vector<int> stop = signals_with_role(SignalRole::stop);
  for (int sig : {SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGXCPU, SIGTSTP, SIGIO,
                  SIGPWR, SIGSTKFLT, SIGRTMIN, SIGRTMIN + 1, SIGRTMAX})
    EXPECT_NE(std::find(stop.begin(), stop.end(), sig), stop.end()) << signal_name(sig);
  EXPECT_EQ(stop.size(), 13U + static_cast<std::size_t>(SIGRTMAX - SIGRTMIN + 1));
  EXPECT_EQ(signal_name(SIGHUP), "SIGHUP");
  EXPECT_EQ(signal_name(SIGRTMIN), "SIGRTMIN");
  EXPECT_EQ(signal_name(SIGRTMIN + 3), "SIGRTMIN+3");
}

TEST(SignalGuard, EveryStopSignalSetsTheStopAndTheFirstOneNamesIt) {
  for (int sig : signals_with_role(SignalRole::stop)) {
    LoopRequests rq;
    SignalGuard guard(rq);
    const std::vector<int>& missing = guard.not_installed();
    if (std::find(missing.begin(), missing.end(), sig) != missing.end()) {
#ifdef SSLBPINN_TEST_EMULATED
      continue;  // qemu-user cannot map every real-time signal of the target
#else
      ADD_FAILURE() << signal_name(sig) << " not installed";
      continue;
#endif
    }
    const int raised = ::raise(sig);  // delivered before raise returns
#ifdef SSLBPINN_TEST_EMULATED
    if (raised != 0 && sig >= SIGRTMIN) continue;  // nor deliver every one
#endif
    ASSERT_EQ(raised, 0) << signal_name(sig);
    EXPECT_TRUE(rq.stop.load()) << signal_name(sig);
    EXPECT_EQ(rq.signal.load(), sig) << signal_name(sig);
    EXPECT_FALSE(rq.reenable.load());
    ASSERT_EQ(::raise(sig == SIGTERM ? SIGHUP : SIGTERM), 0);  // a second one while stopping
    EXPECT_EQ(rq.signal.load(), sig) << "the first signal names the stop";
  }
  LoopRequests rq;
  SignalGuard guard(rq);
  ASSERT_EQ(::raise(SIGUSR1), 0);
  EXPECT_TRUE(rq.reenable.load());
  EXPECT_FALSE(rq.stop.load());
}

extern "C" void count_hup(int) {}

TEST(SignalGuard, RestoresTheDispositionsItFound) {
  struct sigaction mine{};
  mine.sa_handler = count_hup;
  sigemptyset(&mine.sa_mask);
  struct sigaction before{};
  ASSERT_EQ(::sigaction(SIGHUP, &mine, &before), 0);
  {
    LoopRequests rq;
    SignalGuard guard(rq);
    struct sigaction now{};
    ASSERT_EQ(::sigaction(SIGHUP, nullptr, &now), 0);
    EXPECT_NE(now.sa_handler, count_hup);
    ASSERT_EQ(::sigaction(SIGPIPE, nullptr, &now), 0);
    EXPECT_EQ(now.sa_handler, SIG_IGN);
    EXPECT_THROW(SignalGuard second(rq), std::logic_error);
  }
  struct sigaction after{};
  ASSERT_EQ(::sigaction(SIGHUP, nullptr, &after), 0);
  EXPECT_EQ(after.sa_handler, count_hup);
  ASSERT_EQ(::sigaction(SIGPIPE, nullptr, &after), 0);
  EXPECT_EQ(after.sa_handler, SIG_DFL);
  ASSERT_EQ(::sigaction(SIGHUP, &before, nullptr), 0);
}

TEST(SignalGuard, SighupIgnoredAtStartStaysIgnored) {
  struct sigaction ign{};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  struct sigaction before{};
  ASSERT_EQ(::sigaction(SIGHUP, &ign, &before), 0);
  {
    LoopRequests rq;
    SignalGuard guard(rq);
    ASSERT_EQ(::raise(SIGHUP), 0);
    EXPECT_FALSE(rq.stop.load());
    EXPECT_NE(guard.summary().find("HUP ignored at start (nohup): left ignored"), std::string::npos) << guard.summary();
    EXPECT_EQ(guard.summary().find("stop on HUP"), std::string::npos) << guard.summary();
  }
  ASSERT_EQ(::sigaction(SIGHUP, &before, nullptr), 0);
}

// Runs `body` in a forked child; returns its wait status.
int in_child(const std::function<void()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    body();
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

TEST(SignalGuard, APipeWithoutReaderIsEpipeAndAFileOverItsLimitIsEfbig) {
  const int status = in_child([] {
    LoopRequests rq;
    SignalGuard guard(rq);
    int p[2];
    if (::pipe(p) != 0) ::_exit(10);
    ::close(p[0]);
    if (::write(p[1], "x", 1) != -1 || errno != EPIPE) ::_exit(11);
    char path[] = "/tmp/sslbpinn_xfsz_XXXXXX";
    const int fd = ::mkstemp(path);
    if (fd < 0) ::_exit(12);
    ::unlink(path);
    const rlimit lim{4096, RLIM_INFINITY};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(13);
    std::vector<char> block(8192, 'x');
    if (::write(fd, block.data(), 4096) != 4096) ::_exit(14);
    if (::write(fd, block.data(), block.size()) != -1 || errno != EFBIG) ::_exit(15);
    if (rq.stop.load()) ::_exit(16);
    ::_exit(0);
  });
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

// ---------------------------------------------------------------- crashes

hal::CanArmConfig mit_two_joints() {
  hal::CanArmConfig c;
  c.joint_count = 2;
  c.joints[0].mapping.motor_id = 1;
  c.joints[1].mapping.motor_id = 2;
  return c;
}

// The faults themselves, out of UBSan's reach (the asan preset would report and exit instead).
#define SSLBPINN_NO_UBSAN __attribute__((no_sanitize("undefined")))

SSLBPINN_NO_UBSAN void null_write() {
  volatile int* volatile p = nullptr;
  *p = 1;
}
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Winfinite-recursion"
int recurse(int depth) {
  volatile char pad[4096];
  pad[0] = static_cast<char>(depth);
  return recurse(depth + 1) + pad[0];
}
#pragma GCC diagnostic pop
// Both crash together: one sends the frames, once; the other waits for it before the process dies.
void two_threads_crash() {
  std::atomic<bool> go{false};
  std::thread a([&] {
    while (!go.load()) {
    }
    null_write();
  });
  std::thread b([&] {
    while (!go.load()) {
    }
    null_write();
  });
  go.store(true);
  a.join();
  b.join();
}
void bus_error() {
  const int fd = static_cast<int>(::syscall(SYS_memfd_create, "sslbpinn_sigbus", 0U));
  if (fd < 0 || ::ftruncate(fd, 4096) != 0) ::raise(SIGBUS);
  auto* p = static_cast<volatile char*>(::mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
  if (p == MAP_FAILED || ::ftruncate(fd, 0) != 0) ::raise(SIGBUS);
  p[0] = 1;  // the page is beyond the end of the file now
}
SSLBPINN_NO_UBSAN void divide_by_zero() {
#if defined(__x86_64__) || defined(__i386__)
  volatile int zero = 0;
  volatile int one = 1;
  one = one / zero;
#endif
  ::raise(SIGFPE);  // ARM integer division by zero does not trap
}
void illegal_instruction() {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("ud2");
#elif defined(__aarch64__)
  asm volatile(".inst 0x00000000");  // udf #0
#endif
  ::raise(SIGILL);
}
void breakpoint() {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("int3");
#elif defined(__aarch64__)
  asm volatile("brk #0");
#endif
  ::raise(SIGTRAP);
}
// A seccomp filter that traps getppid: the kernel's own SIGSYS. Where filters are not available
// (an emulator), the signal is raised.
void bad_system_call() {
  sock_filter code[] = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, nr))),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, static_cast<unsigned>(SYS_getppid), 0, 1),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
  };
  const sock_fprog prog{static_cast<unsigned short>(std::size(code)), code};
  if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) == 0 && ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &prog) == 0)
    (void)::syscall(SYS_getppid);
  ::raise(SIGSYS);
}

struct Crash {
  const char* name;
  int sig;
  std::function<void()> cause;
};

void PrintTo(const Crash& c, std::ostream* os) { *os << c.name; }

class CrashStop : public ::testing::TestWithParam<Crash> {};

// The child installs a guard whose crash stop writes to one end of a SOCK_SEQPACKET pair (one
// message per write(), as a CAN socket takes one frame per write), crashes, and the parent reads
// the frames and the wait status.
TEST_P(CrashStop, WritesZeroTorqueThenTheDisableAndDiesOfTheSignal) {
  const Crash& c = GetParam();
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
  const hal::StopFrames frames = hal::encode_stop_frames(mit_two_joints(), 0);
  ASSERT_EQ(frames.count, 4U);
  const int status = in_child([&] {
    ::close(sv[0]);
    const rlimit no_core{0, 0};
    ::setrlimit(RLIMIT_CORE, &no_core);
    LoopRequests rq;
    SignalGuard guard(rq);
    if (!guard.add_crash_stop(sv[1], frames.view())) ::_exit(20);
    c.cause();
    ::_exit(21);  // not reached: the cause must crash
  });
  ::close(sv[1]);
  ASSERT_TRUE(WIFSIGNALED(status)) << c.name << ": exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  EXPECT_EQ(WTERMSIG(status), c.sig) << c.name;

  std::vector<canfd_frame> got;
  for (;;) {
    canfd_frame f{};
    const ssize_t n = ::recv(sv[0], &f, sizeof f, MSG_DONTWAIT);
    if (n <= 0) break;
    EXPECT_EQ(n, static_cast<ssize_t>(CAN_MTU));
    got.push_back(f);
  }
  ::close(sv[0]);
  ASSERT_EQ(got.size(), 4U) << c.name;
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(got[i].can_id, frames.frames[i].raw.can_id) << c.name << " frame " << i;
    EXPECT_EQ(std::memcmp(got[i].data, frames.frames[i].raw.data, 8), 0) << c.name << " frame " << i;
  }
  // Zero torque to motors 1 and 2, then their exit-motor-mode frames.
  for (std::size_t j = 0; j < 2; ++j) {
    const hal::CanFrame f = hal::CanFrame::classic(got[j].can_id, std::span<const std::uint8_t>(got[j].data, got[j].len));
    const auto d = hal::mit::decode_command(f, static_cast<canid_t>(j + 1), hal::kAk80_9Limits);
    ASSERT_TRUE(d.ok());
    EXPECT_NEAR(d.value.t, 0.0, hal::mit::quantum(-18.0, 18.0, 12));
    EXPECT_EQ(d.value.kp, 0.0);
    EXPECT_EQ(d.value.kd, 0.0);
    const hal::CanFrame e =
        hal::CanFrame::classic(got[2 + j].can_id, std::span<const std::uint8_t>(got[2 + j].data, got[2 + j].len));
    EXPECT_EQ(hal::mit::special_of(e), hal::mit::Special::exit_motor_mode);
    EXPECT_EQ(got[2 + j].can_id, j + 1);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Causes, CrashStop,
    ::testing::Values(Crash{"null_write", SIGSEGV, null_write},
                      Crash{"stack_overflow", SIGSEGV, [] { (void)recurse(0); }},
                      Crash{"crash_in_another_thread", SIGSEGV, [] { std::thread(null_write).join(); }},
                      Crash{"two_threads_at_once", SIGSEGV, two_threads_crash},
                      Crash{"truncated_mapping", SIGBUS, bus_error},
                      Crash{"divide_by_zero", SIGFPE, divide_by_zero},
                      Crash{"illegal_instruction", SIGILL, illegal_instruction},
                      Crash{"abort", SIGABRT, [] { std::abort(); }},
                      Crash{"breakpoint", SIGTRAP, breakpoint},
                      Crash{"bad_system_call", SIGSYS, bad_system_call}),
    [](const ::testing::TestParamInfo<Crash>& i) { return std::string(i.param.name); });

TEST(SignalGuard, CrashStopTakesAtMostItsSocketsAndFrames) {
  LoopRequests rq;
  SignalGuard guard(rq);
  const hal::StopFrames frames = hal::encode_stop_frames(mit_two_joints(), 0);
  std::vector<hal::CanFrame> too_many(SignalGuard::kMaxCrashFrames + 1);
  EXPECT_FALSE(guard.add_crash_stop(3, too_many));
  EXPECT_FALSE(guard.add_crash_stop(-1, frames.view()));
  for (std::size_t i = 0; i < SignalGuard::kMaxCrashSockets; ++i) EXPECT_TRUE(guard.add_crash_stop(100, frames.view()));
  EXPECT_FALSE(guard.add_crash_stop(100, frames.view()));
  EXPECT_NE(guard.summary().find("(32 frames to 8 CAN sockets)"), std::string::npos) << guard.summary();
}

}  // namespace
}  // namespace sslbpinn::firmware
