// SPDX-License-Identifier: Apache-2.0
// Output files: atomic replacement under real faults (a full tmpfs, a file-size limit, SIGKILL
// mid-write), the checks made before a run, and the lock per output file.
#include "sslbpinn/firmware/output_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "process.hpp"
#include "temp_dir.hpp"

namespace {

using namespace sslbpinn;
using firmware::AtomicFile;
using firmware::ConfigError;
using firmware::OutputKind;
using sslbpinn::test::entries;
using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;

void expect_contains(const std::string& text, std::initializer_list<std::string> parts) {
  for (const std::string& p : parts) EXPECT_NE(text.find(p), std::string::npos) << "'" << p << "' not in: " << text;
}

// The message of check_output_path's refusal ("" when it accepts).
std::string refusal(const std::filesystem::path& p, OutputKind kind, const std::string& key = "weights.save") {
  try {
    firmware::check_output_path(p, key, "fw.toml", kind);
    return "";
  } catch (const ConfigError& e) {
    return e.what();
  }
}

TEST(AtomicFile, ReplacesTheWholeFileKeepsItsModeAndLeavesNothingElse) {
  TempDir dir;
  const auto file = dir.write("w.toml", "old\n");
  ::chmod(file.c_str(), 0640);
  firmware::write_file_atomically(file, "new contents\n");
  EXPECT_EQ(read_all(file), "new contents\n");
  struct stat st {};
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"w.toml"});
  // A new file; and one of several MB (several buffered writes).
  const std::string big(5'000'000, 'x');
  firmware::write_file_atomically(dir / "big.csv", big);
  EXPECT_EQ(read_all(dir / "big.csv"), big);
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"big.csv", "w.toml"}));
}

TEST(AtomicFile, FollowsASymlinkAndKeepsIt) {
  TempDir dir;
  const auto real = dir.write("real.toml", "old\n");
  std::filesystem::create_symlink("real.toml", dir / "link.toml");
  firmware::write_file_atomically(dir / "link.toml", "new\n");
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.toml"));
  EXPECT_EQ(read_all(real), "new\n");
}

TEST(AtomicFile, WithoutCommitTheTargetStaysAndTheTemporaryGoes) {
  TempDir dir;
  const auto file = dir.write("s.json", "{\"old\": 1}\n");
  {
    AtomicFile f(file);
    f.write(std::string(200'000, 'y'));  // flushed in part to the temporary file
    EXPECT_TRUE(std::filesystem::exists(f.temp_path()));
    EXPECT_EQ(f.temp_path().parent_path(), dir.path());
    EXPECT_EQ(read_all(file), "{\"old\": 1}\n");
  }
  EXPECT_EQ(read_all(file), "{\"old\": 1}\n");
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"s.json"});
}

TEST(AtomicFile, FullDiskLeavesThePreviousFile) {
  TempDir dir;
  test::SmallTmpfs fs(dir / "small", 64 * 1024);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << ")";
  const std::string old = "[weights]\nM = [1.0]\n";
  firmware::write_file_atomically(fs.path() / "w.toml", old);
  fs.fill();
  try {
    firmware::write_file_atomically(fs.path() / "w.toml", std::string(100'000, 'z'));
    ADD_FAILURE() << "a write to a full tmpfs succeeded";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {(fs.path() / "w.toml").string(), "No space left on device", "previous file"});
  }
  EXPECT_EQ(read_all(fs.path() / "w.toml"), old);
  EXPECT_EQ(entries(fs.path()), (std::vector<std::string>{"filler", "w.toml"}));  // no temporary left
}

TEST(AtomicFile, FileSizeLimitLeavesThePreviousFile) {
  // RLIMIT_FSIZE in a child: every write past 16 KiB fails with EFBIG, as on a quota.
  TempDir dir;
  const std::string old(50'000, 'o');  // larger than the limit: only new writes are limited
  const auto file = dir.write("w.toml", old);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{16 * 1024, 16 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      firmware::write_file_atomically(file, std::string(100'000, 'n'));
      ::_exit(1);
    } catch (const ConfigError& e) {
      ::_exit(std::string(e.what()).find("File too large") != std::string::npos ? 0 : 2);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the write succeeded, 2: the message lacks strerror(EFBIG)";
  EXPECT_EQ(read_all(file), old);
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"w.toml"});
}

TEST(AtomicFile, KilledMidWriteLeavesTheOldFile) {
  TempDir dir;
  const std::string old = "old weights\n";
  const auto file = dir.write("w.toml", old);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    AtomicFile f(file);
    f.write(std::string(1'000'000, 'p'));  // half a file on disk, then stuck
    (void)!::write(ready[1], "x", 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_EQ(read_all(file), old);
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ::close(ready[0]);
  ::close(ready[1]);
  EXPECT_EQ(read_all(file), old);
  // What SIGKILL leaves: the hidden partial temporary beside the untouched file.
  const std::vector<std::string> names = entries(dir.path());
  ASSERT_EQ(names.size(), 2u);
  EXPECT_EQ(names[0].rfind(".w.toml.tmp-" + std::to_string(pid) + "-", 0), 0u) << names[0];
}

TEST(AtomicFile, KilledWhileRewritingInALoopAlwaysLeavesAWholeVersion) {
  TempDir dir;
  const std::string a(3'000'000, 'a'), b(2'000'000, 'b');
  const auto file = dir.write("w.toml", a);
  int done[2];
  ASSERT_EQ(::pipe(done), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (int i = 0;; ++i) {
      firmware::write_file_atomically(file, i % 2 ? a : b);
      (void)!::write(done[1], "x", 1);
    }
  }
  char c = 0;
  for (int i = 0; i < 3; ++i) ASSERT_EQ(::read(done[0], &c, 1), 1);  // three versions committed
  ::kill(pid, SIGKILL);  // most likely in the middle of the fourth
  ::waitpid(pid, nullptr, 0);
  ::close(done[0]);
  ::close(done[1]);
  const std::string now = read_all(file);
  EXPECT_TRUE(now == a || now == b) << "a cut file of " << now.size() << " bytes";
}

TEST(AtomicFile, NonRegularTargetIsRefused) {
  try {
    firmware::write_file_atomically("/dev/full", "x");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"/dev/full", "a character device", "rename"});
  }
}

TEST(OutputPath, BadPathsAreRefusedWithKeyValueAndReason) {
  TempDir dir;
  const auto file = dir.write("plain", "x");
  expect_contains(refusal("/nonexistent/w.toml", OutputKind::replaced),
                  {"fw.toml: weights.save = \"/nonexistent/w.toml\"", "directory /nonexistent does not exist", "allowed"});
  expect_contains(refusal(dir.path(), OutputKind::replaced), {dir.path().string(), "is a directory"});
  expect_contains(refusal(dir.path().string() + "/", OutputKind::streamed), {"names a directory"});
  expect_contains(refusal(file / "w.toml", OutputKind::replaced), {file.string() + " is not a directory"});
  expect_contains(refusal(file / "sub" / "w.toml", OutputKind::replaced), {"Not a directory"});
  // Root ignores permission bits; /proc/sys refuses new files even to root.
  expect_contains(refusal("/proc/sys/w.toml", OutputKind::replaced), {"cannot create a file in /proc/sys"});
  expect_contains(refusal("/dev/full", OutputKind::replaced, "--stats-json"),
                  {"--stats-json = \"/dev/full\"", "a character device", "cannot be replaced by rename"});
  expect_contains(refusal("", OutputKind::replaced), {"empty"});
  // Accepted: a new or existing regular file; for a streamed output also FIFOs and devices.
  EXPECT_EQ(refusal(dir / "new.toml", OutputKind::replaced), "");
  EXPECT_EQ(refusal(file, OutputKind::replaced), "");
  EXPECT_EQ(refusal(file, OutputKind::streamed), "");
  EXPECT_EQ(refusal("/dev/full", OutputKind::streamed), "");
  EXPECT_EQ(refusal("/dev/null", OutputKind::streamed), "");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  EXPECT_EQ(refusal(dir / "fifo", OutputKind::streamed), "");
  expect_contains(refusal(dir / "fifo", OutputKind::replaced), {"a FIFO"});
  // The check leaves nothing behind.
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"fifo", "plain"}));
}

TEST(OutputClaim, TheSameFileTwiceInOneRunIsRefused) {
  TempDir dir;
  const firmware::OutputClaim a = firmware::OutputClaim::claim(dir / "x.csv", "telemetry.csv", "fw.toml", OutputKind::streamed);
  EXPECT_TRUE(a.locked());
  std::filesystem::create_directory(dir / "sub");
  try {
    // The same file by another spelling.
    (void)firmware::OutputClaim::claim(dir / "sub" / ".." / "x.csv", "weights.save", "fw.toml", OutputKind::replaced);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"weights.save", "the file of another output"});
  }
  // Devices are not locked: several writers of /dev/null are fine.
  const firmware::OutputClaim n1 = firmware::OutputClaim::claim("/dev/null", "telemetry.csv", "", OutputKind::streamed);
  const firmware::OutputClaim n2 = firmware::OutputClaim::claim("/dev/null", "--csv", "", OutputKind::streamed);
  EXPECT_FALSE(n1.locked());
  EXPECT_FALSE(n2.locked());
}

TEST(OutputClaim, AnotherProcessWritingTheFileIsNamedByPid) {
  TempDir dir;
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const firmware::OutputClaim c =
        firmware::OutputClaim::claim(dir / "w.toml", "weights.save", "", OutputKind::replaced);
    (void)!::write(ready[1], "x", 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  try {
    (void)firmware::OutputClaim::claim(dir / "w.toml", "--weights-out", "command line", OutputKind::replaced);
    ADD_FAILURE() << "no error";
  } catch (const firmware::LockBusy& e) {
    EXPECT_EQ(e.holder(), pid);
    expect_contains(e.what(), {"command line: --weights-out = \"" + (dir / "w.toml").string() + "\" is in use by",
                               "pid " + std::to_string(pid)});
  }
  ::kill(pid, SIGKILL);  // the kernel frees the lock with the process
  ::waitpid(pid, nullptr, 0);
  ::close(ready[0]);
  ::close(ready[1]);
  EXPECT_TRUE(firmware::OutputClaim::claim(dir / "w.toml", "--weights-out", "", OutputKind::replaced).locked());
}

}  // namespace
