// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw as a process with both live links on, on the in-process arm: a thread of the test
// streams a sine of set-points over loopback, with one of each bad kind among them (late, out of
// order, NaN, out of limits) and then stops; another thread takes the state datagrams. Checked: the
// arm followed the stream, each bad set-point was counted and dropped, the arm slowed to a hold
// after stream_timeout and stayed enabled, and the state came every udp_decimation ticks with its
// fields. Real time (the sender's clock against the loop's): it runs alone.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"
#include "temp_dir.hpp"

namespace {

using json = nlohmann::json;
using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;
namespace test = sslbpinn::test;

sockaddr_in loopback(std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  return a;
}

// A UDP socket on loopback at a port the kernel picks.
int bound_socket(std::uint16_t& port) {
  const int s = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in a = loopback(0);
  if (s < 0 || ::bind(s, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return -1;
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  port = ntohs(a.sin_port);
  return s;
}

// The CSV's columns by name.
struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  [[nodiscard]] std::size_t col(const std::string& n) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == n) return i;
    ADD_FAILURE() << "no column " << n;
    return 0;
  }
};

Csv read_csv(const std::string& text) {
  Csv c;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end - at);
    at = end == std::string::npos ? text.size() : end + 1;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::size_t p = 0;
    for (;;) {
      const std::size_t comma = line.find(',', p);
      cells.push_back(line.substr(p, comma - p));
      if (comma == std::string::npos) break;
      p = comma + 1;
    }
    if (c.columns.empty()) {
      c.columns = cells;
      continue;
    }
    std::vector<double> row;
    for (const std::string& cell : cells) row.push_back(std::strtod(cell.c_str(), nullptr));
    c.rows.push_back(row);
  }
  return c;
}

TEST(FwLiveLink, FollowsTheStreamDropsTheBadSetPointsHoldsAfterTheTimeoutAndSendsTheState) {
  TempDir dir;
  std::uint16_t state_port = 0, stream_port = 0;
  const int state_rx = bound_socket(state_port);
  ASSERT_GE(state_rx, 0);
  {  // a free port for the firmware's receiver (closed again: the firmware binds it)
    const int probe = bound_socket(stream_port);
    ASSERT_GE(probe, 0);
    ::close(probe);
  }
  const std::string config = dir.write("fw.toml", R"([loop]
rate = 1000.0
[bus]
interface = "sim"
[[joints]]
name = "shoulder"
torque_max = 200.0
position_min = -2.0
position_max = 2.0
[[joints]]
name = "elbow"
torque_max = 200.0
position_min = -2.0
position_max = 2.0
[simulation]
q0 = [0.0, 0.0]
noise = false
[trajectory]
source = "stream"
udp = "127.0.0.1:)" + std::to_string(stream_port) + R"("
stream_timeout = 0.1
stream_delay = 0.03
[safety]
overrun_budget = 10000
stall_periods = 100000
[telemetry]
udp = "127.0.0.1:)" + std::to_string(state_port) + R"("
udp_decimation = 10
)").string();

  // The state datagrams, read as they come.
  std::atomic<bool> stop_reading{false};
  std::vector<json> states;
  struct Joined {  // the reader ends however the test does
    std::atomic<bool>& stop;
    std::thread t;
    ~Joined() {
      stop = true;
      if (t.joinable()) t.join();
    }
  } reader{stop_reading, std::thread([&] {
    const timeval tv{0, 50'000};
    (void)::setsockopt(state_rx, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[8192];
    while (!stop_reading.load()) {
      const ssize_t n = ::recv(state_rx, buf, sizeof buf, 0);
      if (n > 0) states.push_back(json::parse(std::string(buf, static_cast<std::size_t>(n)), nullptr, false));
    }
  })};

  test::ProcessOptions o;
  o.err = dir / "fw.log";
  const pid_t fw = test::start_process({SSLBPINN_FW_BIN, "--config", config, "--no-rt", "--quiet", "--duration", "6",
                                        "--csv", (dir / "fw.csv").string(), "--stats-json",
                                        (dir / "stats.json").string()},
                                       o);
  ASSERT_TRUE(test::wait_for_text(dir / "fw.log", "drives enabled")) << read_all(dir / "fw.log");

  // q = A (1 - cos(w t)) / 2 on the shoulder, its velocity given, at 100 Hz for 3 s: it starts at
  // the arm's pose at rest, so the stream's approach is its least (stream_delay) and so is the
  // lag. Among the set-points: a NaN, a repeated seq, a position beyond position_max, and a stall
  // of 80 ms after which the eight set-points due meanwhile arrive at once, some of their times
  // already played: late.
  const int tx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  const sockaddr_in to = loopback(stream_port);
  const auto send = [&](const std::string& text) {
    (void)::sendto(tx, text.data(), text.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  };
  constexpr double kA = 0.6, kW = M_PI;  // a period of 2 s
  const auto setpoint = [&](double t, int n, double q0) {
    char buf[200];
    std::snprintf(buf, sizeof buf, R"({"t": %.6f, "seq": %d, "q": [%.9f, 0.0], "qd": [%.9f, 0.0]})", t, n, q0,
                  q0 == 5.0 ? 0.0 : kA * kW * std::sin(kW * t) / 2.0);
    return std::string(buf);
  };
  const auto sine = [&](double t) { return kA * (1.0 - std::cos(kW * t)) / 2.0; };
  const auto t0 = std::chrono::steady_clock::now();
  int seq = 0;
  for (int k = 0; k < 300; ++k) {
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(10 * k));
    const double t = 0.01 * k;
    if (k == 100) send(R"({"t": 1.0, "seq": 100000, "q": [NaN, 0.0]})");
    if (k == 120) send(setpoint(t - 0.005, seq, 5.0));       // beyond position_max = 2 rad
    if (k == 140) send(setpoint(t - 0.005, seq - 1, sine(t)));  // the previous one's seq again
    if (k >= 200 && k < 208) continue;                        // stalled...
    if (k == 208)                                             // ... then the eight it owed, at once
      for (int j = 200; j < 208; ++j) send(setpoint(0.01 * j, seq++, sine(0.01 * j)));
    send(setpoint(t, seq++, sine(t)));
  }
  ::close(tx);
  const int code = test::wait_process(fw, std::chrono::seconds(60));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  stop_reading = true;
  reader.t.join();
  ::close(state_rx);
  const std::string log = read_all(dir / "fw.log");
  ASSERT_EQ(code, 0) << log;

  const json stats = json::parse(read_all(dir / "stats.json"));
  const json& s = stats["stream"];
  EXPECT_EQ(s["non_finite"], 1) << s.dump();
  EXPECT_EQ(s["out_of_limits"], 1) << s.dump();
  EXPECT_GE(s["out_of_order"].get<int>(), 1) << s.dump();
  EXPECT_GE(s["late"].get<int>(), 1) << s.dump();
  EXPECT_GE(s["accepted"].get<int>(), 280) << s.dump();
  EXPECT_EQ(s["timeouts"], 1) << s.dump();
  EXPECT_EQ(stats["safe_stop_reason"], "shutdown") << log;

  // The arm followed the stream: over most of it (0.5 .. 2.5 s of the run), the set-point swings
  // over the sine's range and the arm is on it.
  const Csv c = read_csv(read_all(dir / "fw.csv"));
  ASSERT_GT(c.rows.size(), 5000u);
  const std::size_t t = c.col("t"), qd = c.col("q_d_shoulder"), q = c.col("q_shoulder");
  double lo = 0.0, hi = 0.0, e2 = 0.0;
  std::size_t n = 0;
  for (const auto& r : c.rows) {
    if (r[t] < 0.5 || r[t] > 2.5) continue;
    lo = std::min(lo, r[qd]);
    hi = std::max(hi, r[qd]);
    e2 += (r[q] - r[qd]) * (r[q] - r[qd]);
    ++n;
  }
  EXPECT_GT(hi, 0.55);
  EXPECT_LT(hi, kA + 1e-6);  // the out-of-limits 5 rad never reached the set-point
  EXPECT_LT(lo, 0.05);
  EXPECT_GT(lo, -0.03);  // the sine's minimum is 0; the join after the stall may dip a little below
  EXPECT_LT(std::sqrt(e2 / static_cast<double>(n)), 0.03);
  // The stream ended about 3 s in: a hold, not a stop; the last second stands still.
  const std::vector<double>& last = c.rows.back();
  for (const auto& r : c.rows) {
    if (r[t] > last[t] - 1.0) {
      EXPECT_EQ(r[qd], last[qd]);
    }
  }

  // The state: every tenth tick, from tick 0 on, with the fields a plotter reads.
  const std::size_t ticks = stats["ticks"].get<std::size_t>();
  ASSERT_EQ(states.size(), (ticks + 9) / 10);
  for (std::size_t k = 0; k < states.size(); ++k) {
    const json& d = states[k];
    ASSERT_TRUE(d.is_object()) << k;
    EXPECT_EQ(d["tick"], 10 * k);
    EXPECT_DOUBLE_EQ(d["timestamp"].get<double>(), d["t"].get<double>());
    EXPECT_TRUE(d["approach"].is_boolean());
    for (const char* j : {"shoulder", "elbow"})
      for (const char* f : {"q", "qd", "q_d", "qd_d", "e", "r", "tau"})
        EXPECT_TRUE(d["joints"][j].contains(f)) << j << "." << f;
  }
  // Enabled throughout (a hold, not a stop), at rest in the hold at the end.
  for (std::size_t k = 0; k + 1 < states.size(); ++k) EXPECT_EQ(states[k]["state"], "running") << k;
  EXPECT_EQ(states.back()["joints"]["shoulder"]["qd_d"], 0.0);
}

}  // namespace
