// SPDX-License-Identifier: Apache-2.0
// The set-point stream: datagram parsing, UDP addresses, the receiver on loopback and the
// trajectory that plays the set-points, on synthetic time (1 ms ticks).
#include "sslbpinn/firmware/setpoint_stream.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "counting_new.hpp"
#include "sslbpinn/firmware/config_error.hpp"

namespace fw = sslbpinn::firmware;
using sslbpinn::testing::g_allocations;
using sslbpinn::testing::g_counting;

namespace {

fw::DatagramResult parse(const std::string& text, int joints, fw::StreamSetpoint& s) {
  return fw::parse_setpoint_datagram(text, joints, s);
}

fw::DatagramResult parse(const std::string& text, int joints = 2) {
  fw::StreamSetpoint s;
  return fw::parse_setpoint_datagram(text, joints, s);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Datagrams

TEST(SetpointDatagram, ParsesEveryField) {
  fw::StreamSetpoint s;
  ASSERT_EQ(parse(R"({"t": 12.345, "seq": 17, "q": [0.1, -0.2], "qd": [0.0, 0.1], "qdd": [0, 3]})", 2, s),
            fw::DatagramResult::ok);
  EXPECT_EQ(s.t, 12.345);
  EXPECT_EQ(s.seq, 17U);
  EXPECT_EQ(s.q[0], 0.1);
  EXPECT_EQ(s.q[1], -0.2);
  EXPECT_TRUE(s.has_qd);
  EXPECT_EQ(s.qd[0], 0.0);
  EXPECT_EQ(s.qd[1], 0.1);
  EXPECT_TRUE(s.has_qdd);
  EXPECT_EQ(s.qdd[0], 0.0);
  EXPECT_EQ(s.qdd[1], 3.0);
}

TEST(SetpointDatagram, VelocityAndAccelerationAreOptional) {
  fw::StreamSetpoint s;
  ASSERT_EQ(parse(R"({"seq": 0, "t": 5, "q": [1, 2, 3], "extra": "ignored"})", 3, s), fw::DatagramResult::ok);
  EXPECT_EQ(s.t, 5.0);
  EXPECT_EQ(s.seq, 0U);
  EXPECT_EQ(s.q[2], 3.0);
  EXPECT_FALSE(s.has_qd);
  EXPECT_FALSE(s.has_qdd);
  ASSERT_EQ(parse(R"({"t": 1, "seq": 2, "q": [1], "qd": null, "qdd": [0.5]})", 1, s), fw::DatagramResult::ok);
  EXPECT_FALSE(s.has_qd);
  EXPECT_TRUE(s.has_qdd);
  EXPECT_EQ(s.qdd[0], 0.5);
}

TEST(SetpointDatagram, MalformedKinds) {
  const char* cases[] = {
      "",                                                   // empty
      "hello",                                              // not JSON
      R"({"t": 1, "seq": 1, "q": [0, 0])",                  // cut short
      R"([1, 2])",                                          // not an object
      R"({"seq": 1, "q": [0, 0]})",                         // no t
      R"({"t": 1, "q": [0, 0]})",                           // no seq
      R"({"t": 1, "seq": 1})",                              // no q
      R"({"t": "1", "seq": 1, "q": [0, 0]})",               // t a string
      R"({"t": 1, "seq": -1, "q": [0, 0]})",                // seq negative
      R"({"t": 1, "seq": 1.5, "q": [0, 0]})",               // seq not an integer
      R"({"t": 1, "seq": 1, "q": [0, 0, 0]})",              // three joints for two
      R"({"t": 1, "seq": 1, "q": [0]})",                    // one joint for two
      R"({"t": 1, "seq": 1, "q": [0, "0"]})",               // a string in q
      R"({"t": 1, "seq": 1, "q": {"a": 0, "b": 0}})",       // q an object
      R"({"t": 1, "seq": 1, "q": [0, 0], "qd": [0]})",      // qd of the wrong size
      R"({"t": 1, "seq": 1, "q": [0, 0], "qdd": 0})",       // qdd not an array
      R"({"t": NaN, "q": [0, 0]})",                         // non-finite, but no seq: malformed first
      R"({"t": 1, "seq": 1, "q": [0, nan, 0]})",            // non-finite, but three joints
  };
  for (const char* c : cases) EXPECT_EQ(parse(c), fw::DatagramResult::malformed) << c;

  // Too long: a valid set-point padded past 1472 bytes.
  std::string text = R"({"t": 1, "seq": 1, "q": [0, 0]})";
  text.insert(1, fw::kMaxSetpointDatagram - text.size(), ' ');
  ASSERT_EQ(text.size(), fw::kMaxSetpointDatagram);
  EXPECT_EQ(parse(text), fw::DatagramResult::ok);
  text += ' ';
  EXPECT_EQ(parse(text), fw::DatagramResult::malformed);
}

TEST(SetpointDatagram, NonFiniteTokensAndOverflow) {
  const char* cases[] = {
      R"({"t": 1, "seq": 1, "q": [NaN, 0]})",      R"({"t": 1, "seq": 1, "q": [0, nan]})",
      R"({"t": 1, "seq": 1, "q": [Infinity, 0]})", R"({"t": 1, "seq": 1, "q": [-Infinity, 0]})",
      R"({"t": 1, "seq": 1, "q": [0, -inf]})",     R"({"t": 1e999, "seq": 1, "q": [0, 0]})",
      R"({"t": 1, "seq": 1, "q": [-1e999, 0]})",   R"({"t": 1, "seq": 1, "q": [0, 0], "qd": [0, NaN]})",
      R"({"t": 1, "seq": 1, "q": [0, 0], "qdd": [1E400, 0]})",
  };
  for (const char* c : cases) EXPECT_EQ(parse(c), fw::DatagramResult::non_finite) << c;
  // The tokens inside strings are text, and underflow is an ordinary 0.
  fw::StreamSetpoint s;
  EXPECT_EQ(parse(R"({"t": 1, "seq": 1, "q": [0, 1e-999], "note": "NaN Infinity"})", 2, s), fw::DatagramResult::ok);
  EXPECT_EQ(s.q[1], 0.0);
}

TEST(SetpointDatagram, LeavesTheOutputAloneUnlessOk) {
  fw::StreamSetpoint s;
  s.seq = 99;
  s.q[0] = 7.0;
  EXPECT_EQ(parse(R"({"t": 1, "seq": 1, "q": [NaN, 0]})", 2, s), fw::DatagramResult::non_finite);
  EXPECT_EQ(parse(R"({"t": 1, "seq": 1, "q": [0]})", 2, s), fw::DatagramResult::malformed);
  EXPECT_EQ(s.seq, 99U);
  EXPECT_EQ(s.q[0], 7.0);
}

// ---------------------------------------------------------------------------------------------
// Addresses

TEST(UdpEndpoint, ParsesAddressAndPort) {
  const sockaddr_in a = fw::parse_udp_endpoint("127.0.0.1:9870", "c.toml", "telemetry.udp");
  EXPECT_EQ(a.sin_family, AF_INET);
  EXPECT_EQ(ntohl(a.sin_addr.s_addr), 0x7F000001U);
  EXPECT_EQ(ntohs(a.sin_port), 9870);
  const sockaddr_in l = fw::parse_udp_endpoint("localhost:1", "c.toml", "k");
  EXPECT_EQ(ntohl(l.sin_addr.s_addr), 0x7F000001U);
  EXPECT_EQ(ntohs(l.sin_port), 1);
  const sockaddr_in any = fw::parse_udp_endpoint("0.0.0.0:65535", "c.toml", "k");
  EXPECT_EQ(any.sin_addr.s_addr, 0U);
  EXPECT_EQ(ntohs(any.sin_port), 65535);
  const sockaddr_in lan = fw::parse_udp_endpoint("192.168.1.20:9871", "c.toml", "k");
  EXPECT_EQ(fw::to_string(lan), "192.168.1.20:9871");
}

TEST(UdpEndpoint, RejectsWithTheKeyTheValueAndWhatIsAllowed) {
  const char* bad[] = {"127.0.0.1",      "127.0.0.1:",  "127.0.0.1:0",  "127.0.0.1:65536", "127.0.0.1:80x",
                       "127.0.0.1:+80",  ":80",         "1.2.3:80",     "256.0.0.1:80",    "example.com:80",
                       "::1:80",         "127.0.0.1:99999999", "127.0.0.1 :80", ""};
  for (const char* text : bad) {
    try {
      (void)fw::parse_udp_endpoint(text, "arm.toml", "trajectory.udp");
      ADD_FAILURE() << "accepted " << text;
    } catch (const fw::ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("arm.toml: trajectory.udp = \"") + text +
                                           "\"; allowed: an IPv4 address and port, e.g. \"127.0.0.1:9870\"");
      EXPECT_EQ(e.key(), "trajectory.udp");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Receiver

namespace {

sockaddr_in loopback(std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  return a;
}

void send_to(const fw::UdpSocket& s, std::uint16_t port, const std::string& text) {
  const sockaddr_in to = loopback(port);
  ASSERT_EQ(::sendto(s.fd(), text.data(), text.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(text.size()));
}

// Waits (up to 5 s: a loaded VM) until the receiver counted `n` datagrams.
bool wait_received(const fw::StreamCounters& c, std::uint64_t n) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (c.received.load() < n) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

std::vector<fw::JointLimitsView> two_joints() {
  return {{"shoulder", -3.2, 3.2, 20.0}, {"elbow", -1.0, 2.0, 5.0}};
}

}  // namespace

TEST(SetpointReceiver, AcceptsInOrderWithinLimitsAndCountsTheRest) {
  auto ring = std::make_unique<fw::SetpointRing>();
  fw::StreamCounters c;
  const auto limits = two_joints();
  // No new stream within the test however slow the machine: out of order stays out of order.
  fw::SetpointReceiver rx(loopback(0), 2, limits, *ring, c, 3600.0);
  ASSERT_NE(rx.port(), 0);
  rx.start();
  fw::UdpSocket tx;
  const std::string too_long(2000, ' ');
  const std::vector<std::string> datagrams = {
      R"({"t": 0.1, "seq": 1, "q": [0.1, 0.2], "qd": [1, 2]})",   // accepted
      R"({"t": 0.2, "seq": 2, "q": [0.3, 0.4]})",                 // accepted
      R"({"t": 0.3, "seq": 2, "q": [0, 0]})",                     // seq repeated
      R"({"t": 0.4, "seq": 1, "q": [0, 0]})",                     // seq lower
      R"({"t": 0.2, "seq": 3, "q": [0, 0]})",                     // t not later
      R"({"t": 0.5, "seq": 4, "q": [NaN, 0]})",                   // non-finite
      R"({"t": 0.5, "seq": 4, "q": [0, 2.5]})",                   // elbow above 2.0
      R"({"t": 0.5, "seq": 4, "q": [-3.3, 0]})",                  // shoulder below -3.2
      R"({"t": 0.5, "seq": 4, "q": [0, 0], "qd": [0, -5.5]})",    // |elbow qd| above 5
      "junk",                                                     // malformed
      R"({"t": 0.5, "seq": 4, "q": [0]})",                        // malformed: one joint
      too_long,                                                   // malformed: 2000 bytes
      R"({"t": 0.6, "seq": 9, "q": [-3.2, 2.0], "qd": [20, -5]})",  // accepted: on the limits
  };
  for (const std::string& d : datagrams) send_to(tx, rx.port(), d);
  ASSERT_TRUE(wait_received(c, datagrams.size())) << "received " << c.received.load();
  rx.stop();

  EXPECT_EQ(c.received.load(), 13U);
  EXPECT_EQ(c.accepted.load(), 3U);
  EXPECT_EQ(c.out_of_order.load(), 3U);
  EXPECT_EQ(c.non_finite.load(), 1U);
  EXPECT_EQ(c.out_of_limits.load(), 3U);
  EXPECT_EQ(c.malformed.load(), 3U);
  EXPECT_EQ(c.ring_full.load(), 0U);

  fw::StreamSetpoint s;
  ASSERT_TRUE(ring->pop(s));
  EXPECT_EQ(s.seq, 1U);
  EXPECT_EQ(s.t, 0.1);
  EXPECT_EQ(s.q[1], 0.2);
  EXPECT_TRUE(s.has_qd);
  EXPECT_EQ(s.qd[1], 2.0);
  ASSERT_TRUE(ring->pop(s));
  EXPECT_EQ(s.seq, 2U);
  EXPECT_EQ(s.q[0], 0.3);
  EXPECT_FALSE(s.has_qd);
  ASSERT_TRUE(ring->pop(s));
  EXPECT_EQ(s.seq, 9U);
  EXPECT_EQ(s.q[0], -3.2);
  EXPECT_EQ(s.qd[0], 20.0);
  EXPECT_FALSE(ring->pop(s));

  const auto listed = fw::list_counters(c);
  ASSERT_EQ(listed.size(), 10U);
  EXPECT_EQ(listed[0].first, "received");
  EXPECT_EQ(listed[0].second, 13U);
  EXPECT_EQ(listed[3].first, "out_of_order");
  EXPECT_EQ(listed[3].second, 3U);
  EXPECT_EQ(listed[9].first, "resumes");
}

TEST(SetpointReceiver, AcceptsARestartedSenderAfterSilence) {
  auto ring = std::make_unique<fw::SetpointRing>();
  fw::StreamCounters c;
  const auto limits = two_joints();
  fw::SetpointReceiver rx(loopback(0), 2, limits, *ring, c, 0.2);
  rx.start();
  fw::UdpSocket tx;
  send_to(tx, rx.port(), R"({"t": 50, "seq": 1000, "q": [0, 0]})");
  ASSERT_TRUE(wait_received(c, 1));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // at least 0.4 s > 0.2 s
  send_to(tx, rx.port(), R"({"t": 1, "seq": 0, "q": [0, 0]})");
  ASSERT_TRUE(wait_received(c, 2));
  rx.stop();
  EXPECT_EQ(c.accepted.load(), 2U);
  EXPECT_EQ(c.out_of_order.load(), 0U);
}

TEST(SetpointReceiver, ABoundPortIsRefusedNamingTheAddress) {
  auto ring = std::make_unique<fw::SetpointRing>();
  fw::StreamCounters c;
  const auto limits = two_joints();
  fw::SetpointReceiver first(loopback(0), 2, limits, *ring, c);
  try {
    fw::SetpointReceiver second(loopback(first.port()), 2, limits, *ring, c);
    FAIL() << "bound twice";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << m;
    EXPECT_NE(m.find("Address already in use"), std::string::npos) << m;
  }
}

TEST(SetpointReceiver, StopsPromptlyWithoutTraffic) {
  auto ring = std::make_unique<fw::SetpointRing>();
  fw::StreamCounters c;
  const auto limits = two_joints();
  fw::SetpointReceiver rx(loopback(0), 2, limits, *ring, c);
  rx.start();
  rx.stop();  // the 100 ms poll: joins; a hang would hit the test's timeout
  rx.stop();
  EXPECT_EQ(c.received.load(), 0U);
}

// ---------------------------------------------------------------------------------------------
// Trajectory

namespace {

constexpr double kA = 0.2, kF = 0.5, kW = 2 * std::numbers::pi * kF;  // amplitude [rad], frequency [Hz]
constexpr double kSenderT0 = 100.0;                                    // the sender's clock at t = 0
const fw::JointValues kCentre{0.1, -0.1};

// The sender's sine at its time ts: joint 1 in antiphase.
fw::StreamSetpoint sine(std::uint64_t seq, double ts) {
  fw::StreamSetpoint s;
  s.seq = seq;
  s.t = ts;
  const double x = ts - kSenderT0;
  for (int j = 0; j < 2; ++j) {
    const double sign = j == 0 ? 1.0 : -1.0;
    s.q[static_cast<std::size_t>(j)] = kCentre[static_cast<std::size_t>(j)] + sign * kA * std::sin(kW * x);
    s.qd[static_cast<std::size_t>(j)] = sign * kA * kW * std::cos(kW * x);
    s.qdd[static_cast<std::size_t>(j)] = -sign * kA * kW * kW * std::sin(kW * x);
  }
  s.has_qd = s.has_qdd = true;
  return s;
}

struct Rig {
  std::unique_ptr<fw::SetpointRing> ring = std::make_unique<fw::SetpointRing>();
  fw::StreamCounters c;
  fw::JointValues vmax{0.5, 0.5}, amax{1.0, 1.0};
  std::unique_ptr<fw::Trajectory> traj = fw::make_stream_trajectory(2, *ring, c, vmax, amax, 0.1, 0.02);
  fw::Setpoint out;
  std::size_t allocations = 0;

  // One tick at tick i (t = i ms), allocations of sample() alone counted.
  void tick(long i) {
    g_allocations = 0;
    g_counting = true;
    traj->sample(static_cast<double>(i) * 1e-3, out);
    g_counting = false;
    allocations += g_allocations.load();
  }
  // The approach's duration from `from` to s, as the trajectory plans it.
  double approach(const fw::Setpoint& from, const fw::StreamSetpoint& s) const {
    fw::Setpoint to;
    to.q = s.q;
    to.qd = s.qd;
    to.qdd = s.qdd;
    return std::max(fw::quintic_duration(2, from, to, vmax, amax), 0.02);
  }
};

}  // namespace

TEST(StreamTrajectory, ApproachesTracksTimesOutHoldsAndResumes) {
  g_counting = false;
  Rig rig;
  EXPECT_EQ(rig.traj->kind(), "stream");
  EXPECT_EQ(rig.traj->duration(), fw::kNever);
  rig.traj->restart(fw::JointValues{});

  // Waiting: the measured pose, at rest.
  rig.tick(-5);
  EXPECT_FALSE(rig.traj->approaching());
  EXPECT_EQ(rig.out.q[0], 0.0);
  EXPECT_EQ(rig.out.qd[1], 0.0);

  // Set-points at 100 Hz from t = 0 (tick 10 k: the sender's time 100 + 0.01 k) until t = 3 s.
  const double T1 = rig.approach(fw::Setpoint{}, sine(0, kSenderT0));
  ASSERT_GT(T1, 0.5);  // far enough from the start pose to test an approach of its own
  ASSERT_LT(T1, 2.5);  // and short enough to play a while before the stream stops
  const double offset1 = T1 - kSenderT0;  // tau = t - offset1
  double max_err = 0.0, max_vel_err = 0.0;
  fw::Setpoint prev;
  long approach_ticks = 0;
  for (long i = 0; i <= 3000; ++i) {
    if (i % 10 == 0) rig.ring->push(sine(static_cast<std::uint64_t>(i / 10), kSenderT0 + 0.01 * static_cast<double>(i / 10)));
    rig.tick(i);
    const double t = static_cast<double>(i) * 1e-3;
    if (t < T1 - 1e-9) {
      ASSERT_TRUE(rig.traj->approaching()) << "t " << t;
      ++approach_ticks;
    } else if (t > T1 + 1e-9) {
      ASSERT_FALSE(rig.traj->approaching()) << "t " << t;
      const fw::StreamSetpoint want = sine(0, t - offset1);
      for (std::size_t j = 0; j < 2; ++j) {
        max_err = std::max(max_err, std::abs(rig.out.q[j] - want.q[j]));
        max_vel_err = std::max(max_vel_err, std::abs(rig.out.qd[j] - want.qd[j]));
      }
    }
    if (i > 0) {  // continuous through the approach's end: no step beyond the peak speed's
      for (std::size_t j = 0; j < 2; ++j) ASSERT_LT(std::abs(rig.out.q[j] - prev.q[j]), 0.7e-3) << "t " << t;
    }
    prev = rig.out;
  }
  EXPECT_NEAR(static_cast<double>(approach_ticks), T1 * 1000, 1.0);
  // Cubic Hermite through 10 ms samples with exact qd: |q error| <= h^4 / 384 max|q''''| = 5e-10,
  // |qd error| <= h^3 / 72 max|q''''| ~ 3e-7 (bounds stated with margin).
  EXPECT_LT(max_err, 2e-9);
  EXPECT_LT(max_vel_err, 1e-6);
  EXPECT_EQ(rig.c.late.load(), 0U);
  EXPECT_EQ(rig.c.timeouts.load(), 0U);

  // The stream stopped at t = 3 s with its last set-point b (sender time 130): the output goes on
  // at b's velocity for 0.1 s, then slows to rest with |qdd| <= 1, then holds.
  const fw::StreamSetpoint b = sine(300, kSenderT0 + 0.01 * 300.0);  // as pushed
  const double extrapolated_until = 3.0 + T1 + 0.1;  // t at which tau - b.t = stream_timeout
  double peak_qd = 0.0;
  for (std::size_t j = 0; j < 2; ++j) peak_qd = std::max(peak_qd, std::abs(b.qd[j]));
  const double slow_down = 1.5 * peak_qd / 1.0;
  long i = 3001;
  double max_qdd = 0.0;
  long extrapolated_ticks = 0, slowing_ticks = 0;
  for (;; ++i) {
    rig.tick(i);
    const double t = static_cast<double>(i) * 1e-3;
    const double tau = t - offset1;
    if (t < 3.0 + T1 - 1e-9) continue;  // still playing the queued set-points
    if (t < extrapolated_until - 1e-9) {
      for (std::size_t j = 0; j < 2; ++j) {
        ASSERT_NEAR(rig.out.q[j], b.q[j] + b.qd[j] * (tau - b.t), 1e-9) << "t " << t;
        ASSERT_EQ(rig.out.qd[j], b.qd[j]);
        ASSERT_EQ(rig.out.qdd[j], 0.0);
      }
      ++extrapolated_ticks;
      continue;
    }
    for (std::size_t j = 0; j < 2; ++j) max_qdd = std::max(max_qdd, std::abs(rig.out.qdd[j]));
    if (rig.out.qd[0] != 0.0) ++slowing_ticks;
    if (t > extrapolated_until + slow_down + 0.01) break;
  }
  EXPECT_EQ(rig.c.timeouts.load(), 1U);
  EXPECT_NEAR(static_cast<double>(extrapolated_ticks), 100.0, 1.0);
  EXPECT_NEAR(static_cast<double>(slowing_ticks), slow_down * 1000, 2.0);
  EXPECT_LE(max_qdd, 1.0 + 1e-9);
  EXPECT_GT(max_qdd, 0.99);  // the slow-down uses the acceleration it may: T = 1.5 |qd| / a
  // At rest where the slow-down ends: b.q + b.qd (0.1 s + T / 2), to the tick's resolution.
  const fw::Setpoint held = rig.out;
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(held.qd[j], 0.0);
    EXPECT_EQ(held.qdd[j], 0.0);
    EXPECT_NEAR(held.q[j], b.q[j] + b.qd[j] * (0.1 + slow_down / 2), 1e-3 * std::abs(b.qd[j]) + 1e-9);
  }
  // Holding: the same pose, not approaching, until set-points come back.
  const long resume_tick = (i / 1000 + 1) * 1000;  // a second or less of holding
  for (++i; i < resume_tick; ++i) {
    rig.tick(i);
    for (std::size_t j = 0; j < 2; ++j) ASSERT_EQ(rig.out.q[j], held.q[j]);
    ASSERT_FALSE(rig.traj->approaching());
  }
  EXPECT_EQ(rig.c.resumes.load(), 0U);

  // Set-points again (the sine goes on on the sender's clock): an approach from the held pose, one
  // resume, then the sine again, T2 behind.
  const double t_resume = static_cast<double>(resume_tick) * 1e-3;
  const fw::StreamSetpoint first_again =
      sine(0, kSenderT0 + 0.01 * static_cast<double>(resume_tick / 10));
  fw::Setpoint from;
  from.q = held.q;
  const double T2 = rig.approach(from, first_again);
  const double offset2 = t_resume + T2 - first_again.t;
  max_err = 0.0;
  const long end_tick = resume_tick + static_cast<long>(T2 * 1000) + 2000;  // 2 s of playing
  for (; i <= end_tick; ++i) {
    if (i % 10 == 0) rig.ring->push(sine(static_cast<std::uint64_t>(i / 10), kSenderT0 + 0.01 * static_cast<double>(i / 10)));
    rig.tick(i);
    const double t = static_cast<double>(i) * 1e-3;
    if (t < t_resume + T2 - 1e-9) {
      ASSERT_TRUE(rig.traj->approaching()) << "t " << t;
    } else if (t > t_resume + T2 + 1e-9) {
      ASSERT_FALSE(rig.traj->approaching()) << "t " << t;
      const fw::StreamSetpoint want = sine(0, t - offset2);
      for (std::size_t j = 0; j < 2; ++j) max_err = std::max(max_err, std::abs(rig.out.q[j] - want.q[j]));
    }
  }
  EXPECT_EQ(rig.c.resumes.load(), 1U);
  EXPECT_EQ(rig.c.timeouts.load(), 1U);
  EXPECT_LT(max_err, 2e-9);
  EXPECT_EQ(rig.c.late.load(), 0U);
  EXPECT_EQ(rig.c.out_of_order.load(), 0U);
  EXPECT_EQ(rig.allocations, 0U);
  g_counting = true;
}

TEST(StreamTrajectory, LateSetpointsAreCountedAndNotPlayed) {
  g_counting = false;
  Rig rig;
  const fw::JointValues pose{0.3, -0.4};
  rig.traj->restart(pose);
  // The sender holds the measured pose: the approach is stream_delay, playback 20 ms behind.
  const auto at_pose = [&](long k, double dq) {
    fw::StreamSetpoint s;
    s.seq = static_cast<std::uint64_t>(k);
    s.t = kSenderT0 + 0.01 * static_cast<double>(k);
    s.q = pose;
    s.q[0] += dq;
    s.has_qd = true;  // qd = 0
    return s;
  };
  // k = 0..49 on time (tick 10 k); 50..54 delivered 30 ms after their time (> 20 ms: late) and
  // with a wrong pose; from 58 on time again (49 to 58 is 90 ms: under stream_timeout).
  for (long i = 0; i < 1000; ++i) {
    if (i % 10 == 0 && i < 500) rig.ring->push(at_pose(i / 10, 0.0));
    if (i >= 530 && i <= 570 && i % 10 == 0) rig.ring->push(at_pose(i / 10 - 3, 0.5));
    if (i % 10 == 0 && i >= 580) rig.ring->push(at_pose(i / 10, 0.0));
    rig.tick(i);
    if (i == 0) {
      EXPECT_TRUE(rig.traj->approaching());
    }
    for (std::size_t j = 0; j < 2; ++j) ASSERT_NEAR(rig.out.q[j], pose[j], 1e-12) << "tick " << i;
  }
  EXPECT_FALSE(rig.traj->approaching());
  EXPECT_EQ(rig.c.late.load(), 5U);
  EXPECT_EQ(rig.c.timeouts.load(), 0U);
  EXPECT_EQ(rig.allocations, 0U);
  g_counting = true;
}

TEST(StreamTrajectory, LinearWithoutVelocitiesAndOutOfOrderGuarded) {
  g_counting = false;
  Rig rig;
  rig.traj->restart(fw::JointValues{});
  const auto point = [](std::uint64_t seq, double t, double q0) {
    fw::StreamSetpoint s;
    s.seq = seq;
    s.t = t;
    s.q[0] = q0;
    return s;
  };
  // Starts at the measured pose: a 20 ms approach; then linear between set-points without qd.
  rig.ring->push(point(1, 10.0, 0.0));
  rig.tick(0);
  rig.ring->push(point(2, 10.1, 0.01));
  rig.ring->push(point(2, 10.15, 0.5));  // repeated seq: not taken
  rig.ring->push(point(3, 10.05, 0.5));  // earlier t: not taken
  rig.ring->push(point(4, 10.2, 0.03));
  for (long i = 1; i <= 20; ++i) rig.tick(i);
  EXPECT_EQ(rig.c.out_of_order.load(), 2U);
  // tau = t - 0.02 + 10. At t = 0.07: tau = 10.05, halfway from 0 to 0.01 at 0.1 rad/s.
  for (long i = 21; i <= 70; ++i) rig.tick(i);
  EXPECT_NEAR(rig.out.q[0], 0.005, 1e-12);
  EXPECT_NEAR(rig.out.qd[0], 0.1, 1e-9);
  EXPECT_EQ(rig.out.qdd[0], 0.0);
  // At t = 0.17: tau = 10.15, between 0.01 and 0.03: 0.02 at 0.2 rad/s.
  for (long i = 71; i <= 170; ++i) rig.tick(i);
  EXPECT_NEAR(rig.out.q[0], 0.02, 1e-12);
  EXPECT_NEAR(rig.out.qd[0], 0.2, 1e-9);
  // Past the newest (tau = 10.25 at t = 0.27): on at the last segment's 0.2 rad/s.
  for (long i = 171; i <= 270; ++i) rig.tick(i);
  EXPECT_NEAR(rig.out.q[0], 0.03 + 0.2 * 0.05, 1e-12);
  EXPECT_NEAR(rig.out.qd[0], 0.2, 1e-9);
  EXPECT_EQ(rig.c.timeouts.load(), 0U);
  EXPECT_EQ(rig.allocations, 0U);
  g_counting = true;
}

TEST(StreamTrajectory, ARestartDropsWhatItPlayedAndStartsFromTheMeasuredPose) {
  g_counting = false;
  Rig rig;
  rig.traj->restart(fw::JointValues{});
  fw::StreamSetpoint s;
  s.has_qd = true;
  for (std::uint64_t k = 0; k < 10; ++k) {
    s.seq = k;
    s.t = 0.01 * static_cast<double>(k);
    rig.ring->push(s);
    for (int n = 0; n < 10; ++n) rig.tick(static_cast<long>(k * 10) + n);
  }
  // Disabled and enabled again elsewhere: the ring still holds an old set-point (seq 5) and a new one.
  const fw::JointValues measured{0.2, 0.1};
  rig.traj->restart(measured);
  s.seq = 5;
  s.t = 0.05;
  rig.ring->push(s);
  s.seq = 20;
  s.t = 0.2;
  s.q = {0.25, 0.1};
  rig.ring->push(s);
  rig.tick(1000);
  EXPECT_EQ(rig.c.out_of_order.load(), 1U);
  EXPECT_TRUE(rig.traj->approaching());
  EXPECT_NEAR(rig.out.q[0], 0.2, 1e-12);  // the approach starts at the measured pose
  for (long i = 1001; i < 4000; ++i) rig.tick(i);
  EXPECT_FALSE(rig.traj->approaching());
  EXPECT_NEAR(rig.out.q[0], 0.25, 1e-12);
  EXPECT_EQ(rig.c.resumes.load(), 0U);  // a restart is a start, not a resume
  g_counting = true;
}

TEST(StreamTrajectory, AGapIsATimeoutAndARestartedSenderIsFollowed) {
  g_counting = false;
  Rig rig;
  rig.traj->restart(fw::JointValues{});
  const auto point = [](std::uint64_t seq, double t, double q0) {
    fw::StreamSetpoint s;
    s.seq = seq;
    s.t = t;
    s.q[0] = q0;
    return s;
  };
  // The next set-point 0.5 s after the first: more than stream_timeout, so not interpolated over.
  rig.ring->push(point(1, 10.0, 0.0));
  rig.tick(0);
  rig.ring->push(point(2, 10.5, 0.05));
  long i = 1;
  for (; i <= 121; ++i) {
    rig.tick(i);
    ASSERT_EQ(rig.out.q[0], 0.0) << "tick " << i;  // held at the first until the timeout
  }
  // tau - 10.0 > 0.1 at t = 0.121: a timeout, at rest already, then an approach to the newest.
  EXPECT_EQ(rig.c.timeouts.load(), 1U);
  rig.tick(i++);
  EXPECT_TRUE(rig.traj->approaching());
  EXPECT_EQ(rig.c.resumes.load(), 1U);
  for (; i < 2000; ++i) rig.tick(i);
  EXPECT_EQ(rig.out.q[0], 0.05);
  // After another timeout, a sender that started again (seq and t from the start) is followed.
  EXPECT_EQ(rig.c.timeouts.load(), 2U);
  rig.ring->push(point(0, 1.0, -0.02));
  rig.tick(i++);
  EXPECT_TRUE(rig.traj->approaching());
  EXPECT_EQ(rig.c.resumes.load(), 2U);
  // While it plays, the order holds again.
  rig.ring->push(point(0, 1.5, 0.3));
  rig.tick(i++);
  EXPECT_EQ(rig.c.out_of_order.load(), 1U);
  for (; i < 4000; ++i) rig.tick(i);
  EXPECT_EQ(rig.out.q[0], -0.02);
  EXPECT_EQ(rig.c.late.load(), 0U);
  EXPECT_EQ(rig.allocations, 0U);
  g_counting = true;
}
