// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw as a process: outputs checked before the first tick, the CSV row count in the
// statistics, write faults (a file-size limit, a full tmpfs) that leave the previous weights and
// end with a non-zero exit, and the locks on output files and on the CAN interface.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"
#include "sslbpinn/firmware/process_lock.hpp"
#include "temp_dir.hpp"

namespace {

using sslbpinn::test::count_of;
using sslbpinn::test::entries;
using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;
namespace test = sslbpinn::test;

// The program (behind the cross build's emulator, if any), '|'-separated.
std::vector<std::string> fw_command() {
  std::vector<std::string> out;
  std::string part;
  for (const char c : std::string(SSLBPINN_FW_COMMAND)) {
    if (c == '|') {
      out.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  out.push_back(part);
  return out;
}

struct FwRun {
  int code;
  std::string err;
};

// fw-sim.toml with an overrun budget a loaded machine without SCHED_FIFO cannot exhaust (these
// tests are about files, not timing), written once per test process.
std::string sim_config() {
  static const std::string path = [] {
    std::string text = read_all(SSLBPINN_FW_CONFIG_DIR "/fw-sim.toml");
    const std::string from = "overrun_budget = 50 ";
    const std::size_t at = text.find(from);
    if (at == std::string::npos) {
      ADD_FAILURE() << "fw-sim.toml has no '" << from << "' line to relax";
      return std::string();
    }
    text.replace(at, from.size(), "overrun_budget = 10000 ");
    const auto file = std::filesystem::temp_directory_path() / ("sslbpinn_fw_outputs_" + std::to_string(::getpid()) + ".toml");
    std::ofstream(file) << text;
    return file.string();
  }();
  return path;
}

// sim_config() unless args has its own --config.
std::vector<std::string> fw_args(std::vector<std::string> args) {
  std::vector<std::string> a = fw_command();
  if (std::find(args.begin(), args.end(), "--config") == args.end()) {
    a.emplace_back("--config");
    a.push_back(sim_config());
  }
  for (const char* s : {"--no-rt", "--quiet"}) a.emplace_back(s);
  a.insert(a.end(), args.begin(), args.end());
  return a;
}

FwRun run_fw(const TempDir& dir, std::vector<std::string> args, long fsize_limit = -1) {
  test::ProcessOptions o;
  o.err = dir / "fw.err";
  o.fsize_limit = fsize_limit;
  o.cwd = dir.path();
  const int code = test::run_process(fw_args(std::move(args)), o);
  return {code, read_all(dir / "fw.err")};
}

std::size_t data_rows(const std::string& csv) {
  std::size_t n = 0;
  for (std::size_t at = csv.find('\n'); at != std::string::npos && at + 1 < csv.size(); at = csv.find('\n', at + 1))
    if (csv[at + 1] != '#') ++n;
  return n;
}

// Removes the generated configuration after the last test.
struct RemoveSimConfig : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove(sim_config(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveSimConfig =
    ::testing::AddGlobalTestEnvironment(new RemoveSimConfig);

TEST(FwOutputs, BadOutputsAreRefusedBeforeTheFirstTick) {
  TempDir dir;
  const auto plain = dir.write("plain", "x");
  const auto cfg = dir.write("save-under-a-file.toml", "[weights]\nsave = \"" + (plain / "w.toml").string() + "\"\n");
  struct Case {
    std::vector<std::string> args;
    int code;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {{"--weights-out", "/nonexistent/w.toml"},
       2,
       {"command line: --weights-out = \"/nonexistent/w.toml\"", "directory /nonexistent does not exist"}},
      {{"--stats-json", dir.path().string()}, 2, {"--stats-json = \"" + dir.path().string() + "\"", "is a directory"}},
      {{"--stats-json", "/dev/full"}, 2, {"--stats-json = \"/dev/full\"", "a character device"}},
      {{"--stats-json", "/proc/sys/s.json"}, 2, {"cannot create a file in /proc/sys"}},
      {{"--csv", dir.path().string() + "/"}, 2, {"--csv = ", "names a directory"}},
      {{"--csv", "/dev/full"}, 1, {"/dev/full: telemetry.csv: writing the header failed (No space left on device)"}},
      {{"--csv", "same", "--weights-out", "same"}, 2, {"the file of another output"}},
      {{"--config", cfg.string()}, 2, {cfg.string() + ": weights.save = ", plain.string() + " is not a directory"}},
      {{"--config", "/dev/zero"}, 2, {"/dev/zero: holds more than 4194304 bytes"}},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    // An hour-long run: refused at once, or the test's deadline kills it (-9).
    for (const char* a : {"--duration", "3600"}) args.emplace_back(a);
    const FwRun r = run_fw(dir, args);
    EXPECT_EQ(r.code, c.code) << c.args[0] << " " << c.args[1] << ": " << r.err;
    for (const std::string& p : c.parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
    EXPECT_EQ(r.err.find("sslbpinn-fw: bus sim"), std::string::npos) << "the run started: " << r.err;
  }
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"fw.err", "plain", "save-under-a-file.toml"}));
}

TEST(FwOutputs, StatisticsCountTheCsvRowsAndTheFilesAreComplete) {
  TempDir dir;
  dir.write("w.toml", "# previous weights\n");
  const FwRun r = run_fw(dir, {"--duration", "0.5", "--csv", "t.csv", "--stats-json", "s.json", "--weights-out", "w.toml"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json s = nlohmann::json::parse(read_all(dir / "s.json"));
  const std::string csv = read_all(dir / "t.csv");
  const std::uint64_t rows = s["csv"]["rows"].get<std::uint64_t>();
  EXPECT_EQ(s["csv"]["file"], "t.csv");
  EXPECT_TRUE(s["csv"]["error"].is_null());
  EXPECT_EQ(s["csv"]["rows_missing"].get<std::uint64_t>(), s["telemetry_dropped"].get<std::uint64_t>());
  EXPECT_EQ(rows + s["csv"]["rows_missing"].get<std::uint64_t>(), s["ticks"].get<std::uint64_t>());
  EXPECT_GT(rows, 100u);
  EXPECT_EQ(data_rows(csv), rows);
  const std::string trailer = "# end: " + std::to_string(rows) + " rows, " +
                              std::to_string(s["csv"]["rows_missing"].get<std::uint64_t>()) + " missing\n";
  ASSERT_GE(csv.size(), trailer.size());
  EXPECT_EQ(csv.substr(csv.size() - trailer.size()), trailer);
  EXPECT_NE(read_all(dir / "w.toml").find("[weights]"), std::string::npos);
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"fw.err", "s.json", "t.csv", "w.toml"}));
}

TEST(FwOutputs, CsvWriteErrorIsReportedOnceTheRunEndsNormallyAndTheExitCodeSaysSo) {
  TempDir dir;
  // RLIMIT_FSIZE of 64 KiB: the CSV (about 300 bytes a row) fails after some 200 rows with EFBIG.
  const FwRun r = run_fw(dir, {"--duration", "1", "--csv", "t.csv", "--stats-json", "s.json"}, 64 * 1024);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(count_of(r.err, "telemetry: telemetry.csv t.csv: write failed after row "), 1u) << r.err;
  EXPECT_NE(r.err.find("File too large; the run goes on without the CSV"), std::string::npos) << r.err;
  const nlohmann::json s = nlohmann::json::parse(read_all(dir / "s.json"));
  EXPECT_EQ(s["supervisor_state"], "safe-stop");
  EXPECT_EQ(s["safe_stop_reason"], "shutdown");  // the arm ran to the end of the run
  const std::uint64_t rows = s["csv"]["rows"].get<std::uint64_t>();
  EXPECT_GT(rows, 100u);
  EXPECT_LT(rows, 300u);
  EXPECT_EQ(rows + s["csv"]["rows_missing"].get<std::uint64_t>(), s["ticks"].get<std::uint64_t>());
  const std::string error = s["csv"]["error"].get<std::string>();
  EXPECT_NE(error.find("write failed after row " + std::to_string(rows) + ": File too large"), std::string::npos) << error;
  EXPECT_EQ(read_all(dir / "t.csv").find("# end:"), std::string::npos);
  EXPECT_NE(r.err.find("telemetry: t.csv: " + std::to_string(rows) + " rows, "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing (stopped by a write error)"), std::string::npos) << r.err;
}

TEST(FwOutputs, WeightsThatCannotBeWrittenLeaveThePreviousFile) {
  TempDir dir;
  // The previous weights file is larger than the 4 KiB limit; the new one (11 KB) cannot be written.
  const std::string previous = "# previous weights\n" + std::string(20'000, '#') + "\n";
  dir.write("w.toml", previous);
  const FwRun r = run_fw(dir, {"--duration", "0.2", "--weights-out", "w.toml"}, 4096);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("w.toml: write failed (File too large), the previous file is left as it was"), std::string::npos)
      << r.err;
  EXPECT_EQ(read_all(dir / "w.toml"), previous);
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"fw.err", "w.toml"}));
}

TEST(FwOutputs, FullDiskLeavesThePreviousWeightsAndStatistics) {
  TempDir dir;
  test::SmallTmpfs fs(dir / "small", 64 * 1024);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << ")";
  const auto w = (fs.path() / "w.toml").string(), s = (fs.path() / "s.json").string();
  ASSERT_EQ(run_fw(dir, {"--duration", "0.1", "--weights-out", w, "--stats-json", s}).code, 0);
  const std::string weights = read_all(w), stats = read_all(s);
  ASSERT_NE(weights.find("[weights]"), std::string::npos);
  fs.fill();
  const FwRun r = run_fw(dir, {"--duration", "0.1", "--weights-out", w, "--stats-json", s});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(count_of(r.err, "No space left on device"), 2u) << r.err;
  EXPECT_EQ(read_all(w), weights);
  EXPECT_EQ(read_all(s), stats);
  EXPECT_EQ(entries(fs.path()), (std::vector<std::string>{"filler", "s.json", "w.toml"}));
}

TEST(FwOutputs, ASecondProcessOnTheSameOutputRefusesAndNamesTheFirst) {
  TempDir dir;
  std::filesystem::create_directory(dir / "sub");
  test::ProcessOptions o;
  o.err = dir / "first.err";
  o.cwd = dir.path();
  const pid_t first = test::start_process(fw_args({"--duration", "60", "--csv", "t.csv"}), o);
  ASSERT_TRUE(test::wait_for_text(dir / "first.err", "sslbpinn-fw: bus sim")) << read_all(dir / "first.err");
  const FwRun second = run_fw(dir, {"--duration", "3600", "--csv", "sub/../t.csv"});
  EXPECT_EQ(second.code, 1) << second.err;
  EXPECT_NE(second.err.find("--csv = \"sub/../t.csv\" is in use by sslbpinn-fw pid " + std::to_string(first)),
            std::string::npos)
      << second.err;
  ::kill(first, SIGKILL);  // the lock goes with the process
  EXPECT_EQ(test::wait_process(first), -SIGKILL);
  const FwRun third = run_fw(dir, {"--duration", "0.1", "--csv", "t.csv"});
  EXPECT_EQ(third.code, 0) << third.err;
}

TEST(FwOutputs, ACanInterfaceInUseIsRefusedBeforeTheBusIsOpened) {
  TempDir dir;
  // This process holds the interface's lock, as a running sslbpinn-fw would.
  const std::string iface = "lk" + std::to_string(::getpid() % 100000);
  const sslbpinn::firmware::ProcessLock held =
      sslbpinn::firmware::ProcessLock::acquire(sslbpinn::firmware::ProcessLock::can_interface_name(iface));
  const FwRun r = run_fw(dir, {"--config", SSLBPINN_FW_CONFIG_DIR "/fw-vcan-mit.toml", "--bus", "can:" + iface,
                               "--duration", "3600"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bus.interface " + iface + " is in use by "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" pid " + std::to_string(::getpid())), std::string::npos) << r.err;
}

// Every bus the joints are on is locked: a second sslbpinn-fw on an arm that shares only its
// second bus with this one is refused, naming that bus, before any socket opens.
TEST(FwOutputs, ASecondBusInUseIsRefusedNamingIt) {
  TempDir dir;
  const std::string second = "lk" + std::to_string(::getpid() % 100000) + "b";
  const sslbpinn::firmware::ProcessLock held =
      sslbpinn::firmware::ProcessLock::acquire(sslbpinn::firmware::ProcessLock::can_interface_name(second));
  const std::string cfg =
      dir.write("two.toml", "[bus]\ninterface = \"lkfree0\"\n[buses." + second + "]\nbitrate = 1e6\n"
                            "[[joints]]\nname = \"a\"\nmotor_id = 1\ntorque_max = 10.0\n"
                            "[[joints]]\nname = \"b\"\nmotor_id = 2\ntorque_max = 10.0\nbus = \"" + second + "\"\n")
          .string();
  const FwRun r = run_fw(dir, {"--config", cfg, "--duration", "3600"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bus " + second + " is in use by "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("bus.interface " + second), std::string::npos) << r.err;  // not the default bus
}

}  // namespace
