// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw as a child process on the in-process plant, stopped by real signals: every
// terminating signal runs the stop sequence (exit 0, the stop in the stats JSON naming the signal,
// the weights of this very run saved); ignored signals change nothing; SIGHUP under nohup is left
// alone; signals during the stop sequence do not cut it short; a log pipe whose reader is gone
// (`sslbpinn-fw ... 2>&1 | head -1`) neither kills the run nor the stop sequence.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "experiment.hpp"
#include "sslbpinn/firmware/signal_guard.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace sslbpinn::firmware {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A scratch directory (the parameterised test names hold '/', which TempDir would nest).
class Scratch {
 public:
  Scratch() {
    std::string tmpl = (fs::temp_directory_path() / "sslbpinn_fw_signals_XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
    // The loop's own safety stops for a late tick stay out of the way on a loaded machine: the
    // stop under test is the signal's.
    std::ofstream(path_ / "fw.toml") << "[safety]\nstall_periods = 100000\noverrun_budget = 10000\n";
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  [[nodiscard]] std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// sslbpinn-fw with stdout and stderr on a pipe the test reads.
class Fw {
 public:
  explicit Fw(const std::vector<std::string>& args, const std::function<void()>& before_exec = {}) {
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(p[1], 1);
      ::dup2(p[1], 2);
      if (before_exec) before_exec();
      std::vector<char*> argv;
      std::string prog = SSLBPINN_FW_PROGRAM;
      argv.push_back(prog.data());
      std::vector<std::string> a = args;
      for (std::string& s : a) argv.push_back(s.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(p[1]);
    out_ = p[0];
  }
  ~Fw() {
    if (out_ >= 0) ::close(out_);
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Fw(const Fw&) = delete;
  Fw& operator=(const Fw&) = delete;

  // Reads the output until it contains `text` (true) or ends (false). No timeout: ctest's bounds it.
  bool wait_for(const std::string& text) {
    while (log_.find(text) == std::string::npos)
      if (!read_some()) return false;
    return true;
  }
  // Stops reading: the reading end is closed, as `| head` does once it has its lines.
  void close_output() {
    ::close(out_);
    out_ = -1;
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  // Reads to the end of the output, then waits: the wait status.
  int finish() {
    while (out_ >= 0 && read_some()) {
    }
    int status = 0;
    ::waitpid(pid_, &status, 0);
    waited_ = true;
    return status;
  }
  [[nodiscard]] const std::string& log() const noexcept { return log_; }

 private:
  bool read_some() {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(out_, buf, sizeof buf);
      if (n > 0) {
        log_.append(buf, static_cast<std::size_t>(n));
        return true;
      }
      if (n < 0 && errno == EINTR) continue;
      return false;
    }
  }
  pid_t pid_ = -1;
  int out_ = -1;
  bool waited_ = false;
  std::string log_;
};

std::vector<std::string> run_args(const Scratch& dir) {
  return {"--config", dir / "fw.toml", "--bus", "sim", "--no-rt", "--duration", "0",
          "--stats-json", dir / "stats.json", "--weights-out", dir / "weights.toml"};
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "killed by " + signal_name(WTERMSIG(status));
  return "wait status " + std::to_string(status);
}

// The stop sequence ran to its end: exit `code` (0, or 1 when the CSV was lost), one stop by `sig`
// after the enable and no other transition, the weights of this run (their tick count is the
// statistics') saved.
void expect_stopped_by(int sig, int status, const json& stats, const Scratch& dir, const std::string& log,
                       bool log_read = true, int code = 0) {
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == code) << describe(status) << "\n" << log;
  ASSERT_TRUE(stats.is_object() && stats.contains("transitions") && stats.contains("ticks")) << "no statistics";
  const json& t = stats["transitions"];
  ASSERT_EQ(t.size(), 3U) << stats.dump(1);
  EXPECT_EQ(t[1]["to"], "running");
  EXPECT_EQ(t[2]["from"], "running");
  EXPECT_EQ(t[2]["to"], "safe-stop");
  EXPECT_EQ(t[2]["reason"], "signal");
  const std::string detail = t[2]["detail"];
  EXPECT_NE(detail.find("(" + std::to_string(sig) + ") received"), std::string::npos) << detail;
  if (sig < SIGRTMIN) {
    EXPECT_EQ(detail, signal_name(sig) + " (" + std::to_string(sig) + ") received");
  } else {
    EXPECT_EQ(detail, "SIGRTMIN+" + std::to_string(sig - SIGRTMIN) + " (" + std::to_string(sig) + ") received");
  }
  EXPECT_EQ(stats["supervisor_state"], "safe-stop");
  EXPECT_EQ(stats["safe_stop_reason"], "signal");
  const auto ticks = stats["ticks"].get<std::int64_t>();
  EXPECT_GT(ticks, 0);
  const std::string w = read_file(dir / "weights.toml");
  EXPECT_EQ(w.substr(0, w.find('\n')), "# learned by sslbpinn-fw over " + std::to_string(ticks) + " ticks");
  EXPECT_NO_THROW((void)read_weights(dir / "weights.toml", sslbpinn::firmware::weight_counts(2, false)));
  if (log_read) {
    EXPECT_NE(log.find("weights saved to " + dir / "weights.toml"), std::string::npos) << log;
  }
}

std::string test_name(int sig) {
  std::string n = signal_name(sig);
  for (char& c : n)
    if (c == '+') c = '_';
  return n;
}

class StopSignal : public ::testing::TestWithParam<int> {};

TEST_P(StopSignal, RunsTheStopSequenceAndExitsZero) {
  const int sig = GetParam();
  Scratch dir;
  Fw fw(run_args(dir));
  ASSERT_TRUE(fw.wait_for("enabling -> running")) << fw.log();
  fw.signal(sig);
  const int status = fw.finish();
  expect_stopped_by(sig, status, json::parse(read_file(dir / "stats.json")), dir, fw.log());
}

INSTANTIATE_TEST_SUITE_P(Signals, StopSignal, ::testing::ValuesIn(signals_with_role(SignalRole::stop)),
                         [](const ::testing::TestParamInfo<int>& i) { return test_name(i.param); });

class IgnoredSignal : public ::testing::TestWithParam<int> {};

// An ignored signal is discarded when it is sent; one with its default action would end (PIPE,
// XFSZ) or stop (TTIN, TTOU) the process there and then, so the SIGTERM after it would not be the
// stop's reason.
TEST_P(IgnoredSignal, ChangesNothingAndSigtermStillStops) {
  const int sig = GetParam();
  Scratch dir;
  Fw fw(run_args(dir));
  ASSERT_TRUE(fw.wait_for("enabling -> running")) << fw.log();
  fw.signal(sig);
  fw.signal(SIGTERM);
  const int status = fw.finish();
  expect_stopped_by(SIGTERM, status, json::parse(read_file(dir / "stats.json")), dir, fw.log());
}

INSTANTIATE_TEST_SUITE_P(Signals, IgnoredSignal, ::testing::ValuesIn(signals_with_role(SignalRole::ignore)),
                         [](const ::testing::TestParamInfo<int>& i) { return test_name(i.param); });

TEST(FwSignals, SighupUnderNohupIsLeftIgnored) {
  Scratch dir;
  Fw fw(run_args(dir), [] { ::signal(SIGHUP, SIG_IGN); });
  ASSERT_TRUE(fw.wait_for("enabling -> running")) << fw.log();
  fw.signal(SIGHUP);  // would be delivered before the SIGTERM (lower number) if it were handled
  fw.signal(SIGTERM);
  const int status = fw.finish();
  EXPECT_NE(fw.log().find("HUP ignored at start (nohup): left ignored"), std::string::npos) << fw.log();
  expect_stopped_by(SIGTERM, status, json::parse(read_file(dir / "stats.json")), dir, fw.log());
}

// The CSV goes to a FIFO of one page that the test reads only after it has sent every stop and
// ignored signal once the stop is under way: the telemetry writer is stuck on it, and the stop
// sequence waits for it (up to its close timeout) before the statistics and the weights.
TEST(FwSignals, SignalsDuringTheStopSequenceDoNotCutItShort) {
  Scratch dir;
  const std::string csv = dir / "trace.csv";
  ASSERT_EQ(::mkfifo(csv.c_str(), 0600), 0);
  const int reader = ::open(csv.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);  // before the writer opens it
  ASSERT_GE(reader, 0);
  (void)::fcntl(reader, F_SETPIPE_SZ, 4096);
  std::vector<std::string> args = run_args(dir);
  args.insert(args.end(), {"--csv", csv});
  Fw fw(args);
  ASSERT_TRUE(fw.wait_for("enabling -> running")) << fw.log();
  fw.signal(SIGINT);
  ASSERT_TRUE(fw.wait_for("running -> safe-stop")) << fw.log();
  for (SignalRole role : {SignalRole::stop, SignalRole::ignore})
    for (int sig : signals_with_role(role)) fw.signal(sig);
  std::thread drain([reader] {
    (void)::fcntl(reader, F_SETFL, 0);
    char buf[65536];
    while (::read(reader, buf, sizeof buf) > 0) {
    }
    ::close(reader);
  });
  const int status = fw.finish();
  drain.join();
  expect_stopped_by(SIGINT, status, json::parse(read_file(dir / "stats.json")), dir, fw.log());
}

// `sslbpinn-fw ... 2>&1 | head -4` with the CSV on the same pipe: once the drives run nobody
// reads. The status lines, the CSV rows, the stop's transition and the summary all meet a closed
// pipe (EPIPE); the run goes on until the SIGINT and its stop sequence completes. The lost CSV
// makes the exit code 1.
TEST(FwSignals, ALogPipeWithoutReaderNeitherKillsTheRunNorItsStop) {
  Scratch dir;
  std::vector<std::string> args = run_args(dir);
  args.insert(args.end(), {"--csv", "/dev/stdout"});
  Fw fw(args);
  ASSERT_TRUE(fw.wait_for("enabling -> running")) << fw.log();
  fw.close_output();
  fw.signal(SIGINT);
  const int status = fw.finish();
  expect_stopped_by(SIGINT, status, json::parse(read_file(dir / "stats.json")), dir, fw.log(), false, 1);
}

}  // namespace
}  // namespace sslbpinn::firmware
