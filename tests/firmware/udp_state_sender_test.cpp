// SPDX-License-Identifier: Apache-2.0
// The state datagrams: every field read back with a JSON parser, null for the non-finite, the
// snprintf-style length, and decimated records received on loopback.
#include "sslbpinn/firmware/udp_state_sender.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fw = sslbpinn::firmware;
using nlohmann::json;

namespace {

const std::vector<std::string> kNames = {"shoulder", "elbow", "wrist"};

fw::TickRecord three_joints() {
  fw::TickRecord r;
  r.tick = 1234;
  r.t = 1.234;
  r.joints = 3;
  for (std::size_t j = 0; j < 3; ++j) {
    const double x = static_cast<double>(j + 1);
    r.q[j] = 0.1 * x;
    r.qd[j] = -0.2 * x;
    r.q_d[j] = 0.3 * x;
    r.qd_d[j] = -0.4 * x;
    r.e[j] = 0.01 * x;
    r.r[j] = 0.05 * x;
    r.tau[j] = 2.5 * x;
  }
  r.stepped = true;
  r.approach = true;
  return r;
}

json format(const fw::TickRecord& r, std::string_view state, const std::vector<std::string>& names = kNames) {
  char buf[4096];
  const std::size_t n = fw::format_state_datagram(r, names, state, buf, sizeof buf);
  EXPECT_LT(n, sizeof buf);
  EXPECT_EQ(std::strlen(buf), n);
  return json::parse(std::string_view(buf, n));  // throws (fails the test) on invalid JSON
}

}  // namespace

TEST(StateDatagram, EveryFieldReadsBack) {
  const fw::TickRecord r = three_joints();
  const json j = format(r, "running");
  EXPECT_EQ(j.at("timestamp").get<double>(), 1.234);
  EXPECT_EQ(j.at("t").get<double>(), 1.234);
  EXPECT_EQ(j.at("tick").get<std::int64_t>(), 1234);
  EXPECT_EQ(j.at("state").get<std::string>(), "running");
  EXPECT_TRUE(j.at("approach").get<bool>());
  EXPECT_TRUE(j.at("stepped").get<bool>());
  // |e| = 0.01 sqrt(1 + 4 + 9), |tau| = 2.5 sqrt(14), to %.9g's 9 digits.
  EXPECT_NEAR(j.at("e").get<double>(), 0.01 * std::sqrt(14.0), 1e-10);
  EXPECT_NEAR(j.at("tau").get<double>(), 2.5 * std::sqrt(14.0), 1e-8);
  const json& joints = j.at("joints");
  ASSERT_EQ(joints.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(kNames[k]);
    const json& jj = joints.at(kNames[k]);
    EXPECT_EQ(jj.size(), 7U);
    EXPECT_NEAR(jj.at("q").get<double>(), r.q[k], 1e-9 * std::abs(r.q[k]));  // %.9g
    EXPECT_NEAR(jj.at("qd").get<double>(), r.qd[k], 1e-9 * std::abs(r.qd[k]));  // %.9g
    EXPECT_NEAR(jj.at("q_d").get<double>(), r.q_d[k], 1e-9 * std::abs(r.q_d[k]));  // %.9g
    EXPECT_NEAR(jj.at("qd_d").get<double>(), r.qd_d[k], 1e-9 * std::abs(r.qd_d[k]));  // %.9g
    EXPECT_NEAR(jj.at("e").get<double>(), r.e[k], 1e-9 * std::abs(r.e[k]));  // %.9g
    EXPECT_NEAR(jj.at("r").get<double>(), r.r[k], 1e-9 * std::abs(r.r[k]));  // %.9g
    EXPECT_NEAR(jj.at("tau").get<double>(), r.tau[k], 1e-9 * std::abs(r.tau[k]));  // %.9g
  }
  // The configuration's order, as written.
  char buf[4096];
  fw::format_state_datagram(r, kNames, "running", buf, sizeof buf);
  const std::string text = buf;
  EXPECT_LT(text.find("\"shoulder\""), text.find("\"elbow\""));
  EXPECT_LT(text.find("\"elbow\""), text.find("\"wrist\""));
  EXPECT_EQ(text.rfind("{\"timestamp\": 1.234, \"t\": 1.234, \"tick\": 1234, \"state\": \"running\", "
                       "\"approach\": true, \"stepped\": true, ",
                       0),
            0U);
}

TEST(StateDatagram, NonFiniteIsNullAndStringsAreEscaped) {
  fw::TickRecord r = three_joints();
  r.q[1] = std::numeric_limits<double>::quiet_NaN();
  r.tau[2] = -std::numeric_limits<double>::infinity();
  r.approach = false;
  r.stepped = false;
  const json j = format(r, "safe-stop \"torque\\limit\"");
  EXPECT_TRUE(j.at("joints").at("elbow").at("q").is_null());
  EXPECT_TRUE(j.at("joints").at("wrist").at("tau").is_null());
  EXPECT_TRUE(j.at("tau").is_null());  // |tau| of an infinite entry
  EXPECT_FALSE(j.at("e").is_null());
  EXPECT_FALSE(j.at("approach").get<bool>());
  EXPECT_FALSE(j.at("stepped").get<bool>());
  EXPECT_EQ(j.at("state").get<std::string>(), "safe-stop \"torque\\limit\"");
  // A joint without a name is "joint<n>".
  const json unnamed = format(r, "running", {"shoulder", "", "wrist"});
  EXPECT_TRUE(unnamed.at("joints").contains("joint2"));
}

TEST(StateDatagram, ReturnsTheFullLengthLikeSnprintf) {
  const fw::TickRecord r = three_joints();
  char big[4096];
  const std::size_t n = fw::format_state_datagram(r, kNames, "running", big, sizeof big);
  ASSERT_GT(n, 100U);
  char small[64];
  std::memset(small, 'x', sizeof small);
  EXPECT_EQ(fw::format_state_datagram(r, kNames, "running", small, sizeof small), n);
  EXPECT_EQ(small[63], '\0');
  EXPECT_EQ(std::string(small), std::string(big, 63));
  EXPECT_EQ(fw::format_state_datagram(r, kNames, "running", nullptr, 0), n);
}

TEST(UdpStateSender, SendsEveryTenthTickOnLoopback) {
  sockaddr_in any{};  // port 0: one the system picks
  any.sin_family = AF_INET;
  any.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const fw::UdpSocket rx(any);
  const sockaddr_in to = rx.local();
  ASSERT_NE(to.sin_port, 0);

  fw::UdpStateSender tx(to, kNames, 10);
  fw::TickRecord r = three_joints();
  for (std::int64_t k = 0; k < 100; ++k) {
    r.tick = k;
    r.t = 0.001 * static_cast<double>(k);
    tx.offer(r, "running");
  }
  EXPECT_EQ(tx.sent(), 10U);
  EXPECT_EQ(tx.send_errors(), 0U);

  std::vector<std::int64_t> ticks;
  char buf[9000];
  while (ticks.size() < 10) {
    pollfd p{rx.fd(), POLLIN, 0};
    if (::poll(&p, 1, 2000) <= 0) break;  // 2 s: nothing more is coming
    const ssize_t n = ::recv(rx.fd(), buf, sizeof buf, 0);
    ASSERT_GT(n, 0);
    const json j = json::parse(std::string_view(buf, static_cast<std::size_t>(n)));
    ticks.push_back(j.at("tick").get<std::int64_t>());
    EXPECT_EQ(j.at("t").get<double>(), 0.001 * static_cast<double>(ticks.back()));
  }
  EXPECT_EQ(ticks, (std::vector<std::int64_t>{0, 10, 20, 30, 40, 50, 60, 70, 80, 90}));
  pollfd p{rx.fd(), POLLIN, 0};
  EXPECT_EQ(::poll(&p, 1, 100), 0);  // and no eleventh
}

TEST(UdpStateSender, NobodyListeningIsNotAnError) {
  // A port nobody has bound: datagrams to it vanish (an unconnected socket gets no ICMP error).
  sockaddr_in any{};
  any.sin_family = AF_INET;
  any.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sockaddr_in to{};
  {
    const fw::UdpSocket probe(any);
    to = probe.local();
  }
  fw::UdpStateSender tx(to, kNames, 1);
  const fw::TickRecord r = three_joints();
  for (int k = 0; k < 5; ++k) tx.offer(r, "running");
  EXPECT_EQ(tx.sent() + tx.send_errors(), 5U);
  EXPECT_EQ(tx.send_errors(), 0U);
}

TEST(UdpStateSender, DecimationBelowOneIsRefused) {
  sockaddr_in to = fw::parse_udp_endpoint("127.0.0.1:9870", "", "");
  EXPECT_THROW(fw::UdpStateSender(to, kNames, 0), std::invalid_argument);
}
