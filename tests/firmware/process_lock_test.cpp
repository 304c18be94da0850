// SPDX-License-Identifier: Apache-2.0
// ProcessLock: one holder per name, the holder named by pid, freed when the holder dies (SIGKILL).
#include "sslbpinn/firmware/process_lock.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>

#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace {

using sslbpinn::firmware::LockBusy;
using sslbpinn::firmware::ProcessLock;

// Unique per test run, so parallel test processes do not meet.
std::string lock_name(const char* what) {
  return "sslbpinn-test/" + std::string(what) + "/" + std::to_string(::getpid());
}

// A child that takes `name`, says so through a pipe and waits to be killed.
struct Holder {
  pid_t pid = -1;
  explicit Holder(const std::string& name) {
    int ready[2];
    if (::pipe(ready) != 0) return;
    pid = ::fork();
    if (pid == 0) {
      const ProcessLock lock = ProcessLock::acquire(name);
      (void)!::write(ready[1], "x", 1);
      ::pause();
      ::_exit(0);
    }
    char c = 0;
    if (::read(ready[0], &c, 1) != 1) pid = -1;
    ::close(ready[0]);
    ::close(ready[1]);
  }
  void kill() {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
  }
};

TEST(ProcessLock, SecondHolderIsRefusedWithTheFirstOnesPid) {
  const std::string name = lock_name("can0");
  Holder h(name);
  ASSERT_GT(h.pid, 0);
  try {
    (void)ProcessLock::acquire(name);
    ADD_FAILURE() << "a second process took the lock";
  } catch (const LockBusy& e) {
    EXPECT_EQ(e.holder(), h.pid);
    EXPECT_FALSE(e.program().empty());  // /proc/<pid>/comm: the test binary
    EXPECT_EQ(std::string(e.what()), "in use by " + e.program() + " pid " + std::to_string(h.pid));
  }
  // Asking again works (the probe connections do not wedge the holder).
  for (int i = 0; i < 20; ++i) EXPECT_THROW((void)ProcessLock::acquire(name), LockBusy);
  h.kill();
  const ProcessLock mine = ProcessLock::acquire(name);
  EXPECT_TRUE(mine.held());
}

TEST(ProcessLock, SubjectNamesWhatIsLocked) {
  const LockBusy e(1234, "sslbpinn-fw", "bus.interface can0");
  EXPECT_STREQ(e.what(), "bus.interface can0 is in use by sslbpinn-fw pid 1234");
  EXPECT_STREQ(LockBusy(0, "", "bus.interface can0").what(),
               "bus.interface can0 is in use by another process (its pid is not visible here)");
}

TEST(ProcessLock, ReleasedWhenDestroyedOrMovedFrom) {
  const std::string name = lock_name("release");
  {
    ProcessLock a = ProcessLock::acquire(name);
    try {
      (void)ProcessLock::acquire(name);
      ADD_FAILURE() << "taken twice";
    } catch (const LockBusy& e) {
      EXPECT_EQ(e.holder(), ::getpid());
    }
    ProcessLock b = std::move(a);
    EXPECT_FALSE(a.held());  // NOLINT(bugprone-use-after-move): moved-from is empty
    EXPECT_TRUE(b.held());
    EXPECT_THROW((void)ProcessLock::acquire(name), LockBusy);
  }
  EXPECT_TRUE(ProcessLock::acquire(name).held());
  EXPECT_THROW((void)ProcessLock::acquire(std::string(200, 'n')), std::invalid_argument);
}

TEST(ProcessLock, OneFileOneNameWhateverThePath) {
  sslbpinn::test::TempDir dir;
  std::filesystem::create_directory(dir / "d");
  std::filesystem::create_directory_symlink(dir / "d", dir / "link");
  const std::string n = ProcessLock::output_file_name(dir / "d" / "x.csv");
  EXPECT_EQ(n.rfind("sslbpinn/file/", 0), 0u) << n;
  EXPECT_EQ(ProcessLock::output_file_name(dir / "link" / "x.csv"), n);
  EXPECT_EQ(ProcessLock::output_file_name(dir / "d" / "." / "x.csv"), n);
  EXPECT_NE(ProcessLock::output_file_name(dir / "d" / "y.csv"), n);
  // A file name too long for a socket name is hashed, and still fits.
  const std::string long_name = ProcessLock::output_file_name(dir / "d" / std::string(200, 'l'));
  EXPECT_LE(long_name.size(), 107u);
  EXPECT_NE(ProcessLock::output_file_name(dir / "d" / (std::string(199, 'l') + "m")), long_name);
  EXPECT_EQ(ProcessLock::can_interface_name("can0"), "sslbpinn/can/can0");
}

}  // namespace
