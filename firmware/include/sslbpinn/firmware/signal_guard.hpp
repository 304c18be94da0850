// SPDX-License-Identifier: Apache-2.0
// SignalGuard: what every signal does to sslbpinn-fw while the drives may be commanded.
//
// A signal whose default action ends (or stops) the process would leave the motors with their last
// command. While a guard lives, each catchable one has a role instead:
//   stop      HUP INT QUIT TERM USR2 ALRM VTALRM PROF XCPU TSTP STKFLT IO PWR and SIGRTMIN..SIGRTMAX:
//             LoopRequests::stop (and ::signal, the first one's number), so the loop runs its normal
//             stop sequence (zero torque, disable, then statistics and weights). Further ones change
//             nothing: the stop sequence is bounded by its timeouts and is not cut short.
//   reenable  USR1: LoopRequests::reenable.
//   ignore    PIPE XFSZ TTIN TTOU: the write that caused it fails (EPIPE, EFBIG) or the terminal
//             write goes through, instead of the process ending or stopping.
//   crash     SEGV BUS FPE ILL ABRT SYS TRAP (the process itself is broken): on an alternate stack,
//             the handler write()s the stop frames registered with add_crash_stop to their CAN
//             sockets (async-signal-safe, encoded beforehand), restores the default action and
//             raises the signal again, so the exit status and core dump are the real ones.
// SIGHUP already ignored at start (nohup) stays ignored. SIGKILL and SIGSTOP cannot be caught: the
// drives' own watchdogs must cover them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/hal/can_frame.hpp"

namespace sslbpinn::firmware {

enum class SignalRole : std::uint8_t {
  untouched,  // default kept: it does not end the process (CHLD, CONT, URG, WINCH), or uncatchable
  stop,
  reenable,
  ignore,
  crash,
};

[[nodiscard]] SignalRole signal_role(int sig) noexcept;
// "SIGHUP", "SIGRTMIN+3"; "signal 32" for a number with no name.
[[nodiscard]] std::string signal_name(int sig);
// Every signal number with the role, in increasing order (the real-time ones included).
[[nodiscard]] std::vector<int> signals_with_role(SignalRole role);

class SignalGuard {
 public:
  static constexpr std::size_t kMaxCrashSockets = 8;  // one per bus (hal::kMaxJoints)
  static constexpr std::size_t kMaxCrashFrames = 16;

  // Installs the handlers (sigaction) and the alternate signal stack of the calling thread.
  // Throws std::logic_error while another guard exists.
  explicit SignalGuard(LoopRequests& requests);
  // Restores every disposition and the alternate stack as they were.
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

  // The crash handler writes `frames` to the CAN socket `fd`, in order (zero torque for every
  // joint, then the disables: hal::encode_stop_frames). `fd` must stay open while the guard lives.
  // False when kMaxCrashSockets are registered or there are more than kMaxCrashFrames frames.
  bool add_crash_stop(int fd, std::span<const hal::CanFrame> frames) noexcept;

  // For the log: which signals stop, which crash-stop (with how many sockets), which are ignored,
  // and any that could not be installed.
  [[nodiscard]] std::string summary() const;
  // Signals sigaction refused (none on a Linux kernel; an emulator may keep real-time ones).
  [[nodiscard]] const std::vector<int>& not_installed() const noexcept { return failed_; }

 private:
  std::vector<int> failed_;        // sigaction refused them (a real-time signal an emulator keeps)
  std::vector<int> left_ignored_;  // ignored at start and left so
};

}  // namespace sslbpinn::firmware
