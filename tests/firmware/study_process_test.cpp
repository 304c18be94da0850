// SPDX-License-Identifier: Apache-2.0
// sslbpinn-sim study killed (SIGKILL) while it runs, then started again: the finished runs are
// skipped and the results file is the one an uninterrupted study writes.
#include <signal.h>

#include <chrono>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "process.hpp"
#include "temp_dir.hpp"

namespace {

using namespace sslbpinn::test;
namespace fs = std::filesystem;

std::size_t lines(const fs::path& f) { return count_of(read_all(f), "\n"); }

TEST(StudyProcess, AKilledStudyResumesWithoutRepeatingAFinishedRun) {
  TempDir dir;
  // 2 rates x 10 seeds x 2 methods = 40 runs of 20 s, one at a time.
  const fs::path study = dir.write("kill.toml",
                                   "seeds = 10\n[config.simulation]\nduration = 20.0\n[[axis]]\n"
                                   "key = \"simulation.rate\"\nvalues = [500, 1000]\n");
  const fs::path killed = dir / "killed", whole = dir / "whole";
  const pid_t pid = start_process({SSLBPINN_SIM_BIN, "study", study.string(), "--out", killed.string(), "--jobs", "1",
                                   "--quiet"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (lines(killed / "results.csv") < 6 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGKILL);
  ASSERT_EQ(wait_process(pid), -SIGKILL);
  const std::size_t done = lines(killed / "results.csv") - 1;
  ASSERT_GE(done, 5U);
  ASSERT_LT(done, 40U) << "the study ended before the kill: nothing was resumed";

  ProcessOptions o;
  o.out = dir / "out.txt";
  o.err = dir / "err.txt";
  ASSERT_EQ(run_process({SSLBPINN_SIM_BIN, "study", study.string(), "--out", killed.string(), "--jobs", "2"}, o,
                        std::chrono::seconds(300)),
            0)
      << read_all(o.err);
  const std::string err = read_all(o.err);
  EXPECT_NE(err.find(std::to_string(done) + " run(s) done, " + std::to_string(40 - done) + " to run"), std::string::npos)
      << err;
  ASSERT_EQ(run_process({SSLBPINN_SIM_BIN, "study", study.string(), "--out", whole.string(), "--quiet"}, {},
                        std::chrono::seconds(300)),
            0);
  EXPECT_EQ(read_all(killed / "results.csv"), read_all(whole / "results.csv"));
  EXPECT_EQ(read_all(killed / "statistics.csv"), read_all(whole / "statistics.csv"));
}

}  // namespace
