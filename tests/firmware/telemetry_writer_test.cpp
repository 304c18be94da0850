// SPDX-License-Identifier: Apache-2.0
// The telemetry writer under slow and failing CSV sinks: a FIFO nobody reads, a reader that
// goes away (EPIPE), a full tmpfs, /dev/full, an overflowing ring. The loop runs in lock-step on a
// virtual clock; only the writer's own threads run on their own.
#include "sslbpinn/firmware/telemetry_writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <csignal>

#include "process.hpp"
#include "temp_dir.hpp"

namespace fw = sslbpinn::firmware;
namespace hal = sslbpinn::hal;
using sslbpinn::test::count_of;
using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;

namespace {

constexpr auto kDeadline = std::chrono::seconds(30);  // for what must happen "soon"; never reached when it works

class VirtualClock final : public hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void sleep_until(std::int64_t deadline_ns) noexcept override { now_ = std::max(now_, deadline_ns); }

 private:
  std::int64_t now_ = 1'000'000'000;
};

fw::FwConfig rig_config(const std::string& csv) {
  fw::FwConfig c = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-sim.toml");
  // The paper's trajectory from the start, no approach: rows of a steady length, as the buffer
  // tests below count on.
  c.runtime.trajectory.approach = false;
  c.loop.rate = 1000.0;
  c.loop.duration = 0.0;  // until the test stops it
  c.telemetry.csv = csv;
  c.telemetry.status = true;
  for (fw::JointConfig& j : c.joints) {
    j.torque_max = 1e6;
    j.velocity_max = 1e6;
    j.position_min = -1e6;
    j.position_max = 1e6;
  }
  return c;
}

// The in-process plant and the loop, ticked by the test.
struct Rig {
  fw::FwConfig cfg;
  VirtualClock clock;
  std::unique_ptr<hal::JointActuators> backend;
  std::unique_ptr<fw::ControlLoop> loop;
  std::int64_t deadline = 0;

  explicit Rig(const std::string& csv)
      : cfg(rig_config(csv)), backend(fw::make_sim_actuators(cfg, clock, cfg.weights.seed)) {
    loop = fw::make_control_loop(cfg, *backend, clock);
    fw::WeightSet w;
    const fw::WeightCounts n = loop->weight_counts();
    w.M.assign(n.M, 0.1);
    w.C.assign(n.C, 0.1);
    w.F.assign(n.F, 0.1);
    loop->set_weights(w);
    EXPECT_TRUE(loop->enable());
    deadline = clock.now_ns();
  }
  void ticks(int n, bool stop = false) {
    for (int i = 0; i < n; ++i, deadline += loop->period_ns()) {
      clock.sleep_until(deadline);
      loop->tick(deadline, deadline, 1, stop ? SIGTERM : 0);
    }
  }
};

bool eventually(const std::function<bool()>& done) {
  const auto end = std::chrono::steady_clock::now() + kDeadline;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// A FIFO whose read end the test holds and reads only when told: a CSV reader that stalls.
struct StalledReader {
  std::filesystem::path path;
  int fd = -1;
  explicit StalledReader(const std::filesystem::path& p) : path(p) {
    EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0);
    fd = ::open(p.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);  // before the writer opens it
    (void)::fcntl(fd, F_SETPIPE_SZ, 4096);                      // one page: stuck after ~12 rows
  }
  ~StalledReader() {
    if (fd >= 0) ::close(fd);
  }
  // Reads everything until the writer closes its end.
  std::string read_to_end() {
    (void)::fcntl(fd, F_SETFL, 0);
    std::string out;
    char buf[65536];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
    return out;
  }
};

struct Csv {
  std::string header;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> comments;  // in order
  std::vector<std::size_t> comment_after;  // rows before each comment
};

Csv parse(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::getline(in, c.header);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("#", 0) == 0) {
      c.comments.push_back(line);
      c.comment_after.push_back(c.rows.size());
      continue;
    }
    std::vector<double> v;
    std::istringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) v.push_back(std::stod(f));
    c.rows.push_back(v);
  }
  return c;
}

std::FILE* line_buffered(const std::filesystem::path& p) {
  std::FILE* f = std::fopen(p.c_str(), "w");
  std::setvbuf(f, nullptr, _IOLBF, 0);
  return f;
}

TEST(TelemetryWriter, StalledCsvReaderHoldsUpNeitherTheRingNorTransitionsNorStatusLines) {
  TempDir dir;
  StalledReader reader(dir / "csv.fifo");
  Rig rig(reader.path.string());
  std::FILE* log = line_buffered(dir / "log.txt");
  fw::TelemetryOptions opt;
  opt.status_period = std::chrono::milliseconds(20);
  fw::TelemetryWriter w(rig.cfg, *rig.loop, log, opt);
  w.start();
  rig.ticks(3000);  // about 900 KB of rows into a pipe that holds 4 KB
  // The ring is drained while the CSV writer is stuck in front of the pipe.
  EXPECT_TRUE(eventually([&] { return rig.loop->ticks().size() == 0; })) << rig.loop->ticks().size() << " undrained";
  EXPECT_EQ(rig.loop->ticks().dropped(), 0u);
  EXPECT_LT(w.rows_written(), 50u) << "the reader read nothing, yet the rows were written";
  // A transition is logged at once, and status lines keep coming, still with the reader stalled.
  rig.ticks(1, true);
  EXPECT_TRUE(eventually([&] { return read_all(dir / "log.txt").find("running -> safe-stop (signal)") != std::string::npos; }));
  const std::size_t status_before = count_of(read_all(dir / "log.txt"), "status: ");
  EXPECT_TRUE(eventually([&] { return count_of(read_all(dir / "log.txt"), "status: ") >= status_before + 3; }));
  EXPECT_LT(w.rows_written(), 50u);
  EXPECT_NE(read_all(dir / "log.txt").find("csv rows "), std::string::npos);
  // The reader catches up: every row arrives, in order, and the file ends with its count.
  std::string text;
  std::thread drain([&] { text = reader.read_to_end(); });
  w.stop();
  drain.join();
  std::fclose(log);
  const Csv c = parse(text);
  EXPECT_EQ(c.header,
            "t,q_shoulder,q_elbow,qd_shoulder,qd_elbow,q_d_shoulder,q_d_elbow,e_shoulder,e_elbow,r_shoulder,r_elbow,"
            "tau_shoulder,tau_elbow,theta_M,theta_C,theta_F,e,tau,e_true,ftilde,ftilde_avg,ftilde_des,M,C,F,Etilde,skew,approach");
  ASSERT_EQ(c.rows.size(), 3001u);
  for (std::size_t k = 0; k < c.rows.size(); k += 500) EXPECT_NEAR(c.rows[k][0], static_cast<double>(k) * 1e-3, 1e-9);
  ASSERT_EQ(c.comments.size(), 1u);
  EXPECT_EQ(c.comments[0], "# end: 3001 rows, 0 missing");
  EXPECT_EQ(w.rows_written(), 3001u);
  EXPECT_EQ(w.rows_dropped(), 0u);
  EXPECT_EQ(w.csv_error(), "");
}

TEST(TelemetryWriter, RowsBeyondTheBufferAreDroppedCountedAndMarked) {
  TempDir dir;
  StalledReader reader(dir / "csv.fifo");
  Rig rig(reader.path.string());
  fw::TelemetryOptions opt;
  opt.csv_buffer_bytes = 16 * 1024;
  fw::TelemetryWriter w(rig.cfg, *rig.loop, nullptr, opt);
  w.start();
  rig.ticks(3000);
  ASSERT_TRUE(eventually([&] { return rig.loop->ticks().size() == 0; }));
  EXPECT_EQ(rig.loop->ticks().dropped(), 0u);  // the ring kept up; the buffer behind it did not
  std::string text;
  std::thread drain([&] { text = reader.read_to_end(); });
  w.stop();
  drain.join();
  const std::uint64_t written = w.rows_written(), dropped = w.rows_dropped();
  EXPECT_EQ(written + dropped, 3000u);
  EXPECT_GT(dropped, 2000u);  // 16 KB + 4 KB hold some 70 rows
  const Csv c = parse(text);
  EXPECT_EQ(c.rows.size(), written);
  // The rows that made it are ticks 0..written-1; one marker says which ticks are missing.
  ASSERT_FALSE(c.rows.empty());
  EXPECT_NEAR(c.rows.back()[0], static_cast<double>(written - 1) * 1e-3, 1e-9);
  ASSERT_EQ(c.comments.size(), 2u);
  EXPECT_EQ(c.comment_after[0], written);
  EXPECT_EQ(c.comments[0], "# gap: " + std::to_string(dropped) + " rows missing (ticks " + std::to_string(written) +
                               " to 2999): the CSV writer fell behind");
  EXPECT_EQ(c.comments[1], "# end: " + std::to_string(written) + " rows, " + std::to_string(dropped) + " missing");
}

TEST(TelemetryWriter, TicksTheRingDroppedLeaveAMarkedGap) {
  TempDir dir;
  Rig rig((dir / "t.csv").string());
  fw::TelemetryWriter w(rig.cfg, *rig.loop, nullptr);
  // Nobody drains yet: the ring keeps ticks 0..8191 and drops 8192..9191.
  rig.ticks(static_cast<int>(fw::TickRing::kCapacity) + 1000);
  EXPECT_EQ(rig.loop->ticks().dropped(), 1000u);
  w.start();
  ASSERT_TRUE(eventually([&] { return rig.loop->ticks().size() == 0; }));
  rig.ticks(10);
  w.stop();
  const Csv c = parse(read_all(dir / "t.csv"));
  ASSERT_EQ(c.rows.size(), 8202u);
  EXPECT_NEAR(c.rows[8191][0], 8.191, 1e-9);
  EXPECT_NEAR(c.rows[8192][0], 9.192, 1e-9);
  ASSERT_EQ(c.comments.size(), 2u);
  EXPECT_EQ(c.comment_after[0], 8192u);
  EXPECT_EQ(c.comments[0], "# gap: 1000 rows missing (ticks 8192 to 9191): the telemetry ring was full");
  EXPECT_EQ(c.comments[1], "# end: 8202 rows, 1000 missing");
  EXPECT_EQ(w.rows_written(), 8202u);
  EXPECT_EQ(w.rows_dropped(), 1000u);
}

TEST(TelemetryWriter, DroppedTicksAtTheEndAndWithDecimationCountRows) {
  TempDir dir;
  Rig rig((dir / "t.csv").string());
  rig.cfg.telemetry.decimation = 10;
  fw::TelemetryWriter w(rig.cfg, *rig.loop, nullptr);
  rig.ticks(static_cast<int>(fw::TickRing::kCapacity) + 25);  // ticks 8192..8216 lost: rows 8200, 8210
  w.stop();
  const Csv c = parse(read_all(dir / "t.csv"));
  EXPECT_EQ(c.rows.size(), 820u);  // ticks 0, 10, ..., 8190
  EXPECT_NEAR(c.rows.back()[0], 8.19, 1e-9);
  ASSERT_EQ(c.comments.size(), 2u);
  EXPECT_EQ(c.comments[0], "# gap: 2 rows missing (ticks 8192 to 8216): the telemetry ring was full");
  EXPECT_EQ(c.comments[1], "# end: 820 rows, 2 missing");
}

TEST(TelemetryWriter, AReaderThatGoesAwayIsReportedOnceAndTheLoopGoesOn) {
  TempDir dir;
  StalledReader reader(dir / "csv.fifo");
  Rig rig(reader.path.string());
  std::FILE* log = line_buffered(dir / "log.txt");
  fw::TelemetryOptions opt;
  opt.status_period = std::chrono::hours(1);
  fw::TelemetryWriter w(rig.cfg, *rig.loop, log, opt);
  w.start();
  rig.ticks(500);
  ASSERT_TRUE(eventually([&] { return rig.loop->ticks().size() == 0; }));
  ::close(reader.fd);  // the reader exits: EPIPE (SIGPIPE would have killed this process)
  reader.fd = -1;
  ASSERT_TRUE(eventually([&] { return !w.csv_error().empty(); }));
  rig.ticks(1000);
  EXPECT_TRUE(eventually([&] { return rig.loop->ticks().size() == 0; }));
  EXPECT_EQ(rig.loop->supervisor().state(), fw::SupervisorState::running);  // telemetry never stops the arm
  w.stop();
  std::fclose(log);
  const std::string e = w.csv_error();
  EXPECT_NE(e.find("telemetry.csv " + reader.path.string()), std::string::npos) << e;
  EXPECT_NE(e.find("write failed after row " + std::to_string(w.rows_written()) + ": Broken pipe"), std::string::npos) << e;
  EXPECT_NE(e.find("the run goes on without the CSV"), std::string::npos) << e;
  EXPECT_EQ(count_of(read_all(dir / "log.txt"), "telemetry: "), 1u);
  EXPECT_EQ(w.rows_written() + w.rows_dropped(), 1500u);
}

TEST(TelemetryWriter, AReaderStalledAtExitIsGivenUpOnAfterTheTimeout) {
  TempDir dir;
  StalledReader reader(dir / "csv.fifo");
  Rig rig(reader.path.string());
  fw::TelemetryOptions opt;
  opt.close_timeout = std::chrono::milliseconds(100);
  fw::TelemetryWriter w(rig.cfg, *rig.loop, nullptr, opt);
  w.start();
  rig.ticks(500);
  w.stop();  // returns although the reader never reads
  const std::string e = w.csv_error();
  EXPECT_NE(e.find("the reader did not take the rest within 100 ms of the end"), std::string::npos) << e;
  EXPECT_LT(w.rows_written(), 50u);
  EXPECT_EQ(w.rows_written() + w.rows_dropped(), 500u);
}

TEST(TelemetryWriter, DevFullFailsAtTheHeaderBeforeTheFirstTick) {
  Rig rig("/dev/full");
  try {
    fw::TelemetryWriter w(rig.cfg, *rig.loop, nullptr);
    ADD_FAILURE() << "the CSV header went to /dev/full";
  } catch (const fw::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full: telemetry.csv: writing the header failed (No space left on device)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(rig.loop->tick_count(), 0);
}

TEST(TelemetryWriter, FullDiskMidRunEndsTheCsvVisiblyIncomplete) {
  TempDir dir;
  sslbpinn::test::SmallTmpfs fs(dir / "small", 64 * 1024);
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << fs.why() << ")";
  Rig rig((fs.path() / "t.csv").string());
  fw::TelemetryWriter w(rig.cfg, *rig.loop, nullptr);
  w.start();
  rig.ticks(2000);  // about 600 KB
  ASSERT_TRUE(eventually([&] { return !w.csv_error().empty(); }));
  w.stop();
  EXPECT_NE(w.csv_error().find("write failed after row " + std::to_string(w.rows_written()) +
                               ": No space left on device"),
            std::string::npos)
      << w.csv_error();
  EXPECT_GT(w.rows_written(), 100u);
  EXPECT_LT(w.rows_written(), 300u);
  EXPECT_EQ(w.rows_written() + w.rows_dropped(), 2000u);
  const std::string text = read_all(fs.path() / "t.csv");
  EXPECT_EQ(text.find("# end:"), std::string::npos);  // no trailer: visibly incomplete
  // Complete lines: the header and exactly the rows counted as written (the last may be cut).
  EXPECT_EQ(static_cast<std::uint64_t>(std::count(text.begin(), text.end(), '\n')), w.rows_written() + 1);
}

}  // namespace
