// SPDX-License-Identifier: Apache-2.0
// The set-point stream: another program sends set-points over UDP (docs/live-link.md); a receiver
// thread checks them and hands them to the loop through a ring; the loop plays them as its
// trajectory (source = "stream"). The loop's thread never touches the socket.
//
// Datagram: one JSON object, at most kMaxSetpointDatagram bytes,
//   {"t": 12.345, "seq": 17, "q": [0.1, -0.2], "qd": [0.0, 0.1], "qdd": [0, 0]}
// t [s]: the sender's time of the set-point (any clock of the sender that only moves forward);
// seq: an integer >= 0 that grows with every set-point; q [rad]: one number per joint in the
// configuration's joint order; qd [rad/s] and qdd [rad/s^2]: optional (absent or null: not given).
// Other keys are ignored.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <netinet/in.h>

#include "sslbpinn/firmware/setpoint.hpp"
#include "sslbpinn/firmware/telemetry_ring.hpp"
#include "sslbpinn/firmware/trajectory.hpp"
#include "sslbpinn/firmware/udp_endpoint.hpp"

namespace sslbpinn::firmware {

inline constexpr std::size_t kMaxSetpointDatagram = 1472;  // one Ethernet frame's UDP payload

struct StreamSetpoint {
  double t = 0.0;
  std::uint64_t seq = 0;
  JointValues q{}, qd{}, qdd{};
  bool has_qd = false, has_qdd = false;
};
static_assert(std::is_trivially_copyable_v<StreamSetpoint>);

using SetpointRing = TelemetryRing<StreamSetpoint, 1024>;

// What happened to the datagrams and set-points of a run. The receiver thread writes all but
// late, timeouts and resumes, which the loop's thread writes (the trajectory's).
struct StreamCounters {
  std::atomic<std::uint64_t> received{0};      // datagrams
  std::atomic<std::uint64_t> accepted{0};      // set-points pushed into the ring
  std::atomic<std::uint64_t> malformed{0};     // not JSON, wrong types, missing fields, wrong joint count, too long
  std::atomic<std::uint64_t> out_of_order{0};  // seq or t not greater than the last accepted
  std::atomic<std::uint64_t> non_finite{0};    // NaN, Infinity or a number beyond the double range
  std::atomic<std::uint64_t> out_of_limits{0};  // a q outside [position_min, position_max] or |qd| > velocity_max
  std::atomic<std::uint64_t> ring_full{0};     // dropped: the ring (or the trajectory's queue) was full
  std::atomic<std::uint64_t> late{0};          // reached the trajectory after its time had passed
  std::atomic<std::uint64_t> timeouts{0};      // the stream stopped: slowed down to a hold
  std::atomic<std::uint64_t> resumes{0};       // set-points came back after a timeout
};

// (name, value) of every counter, in the order above, for the exit summary and the stats JSON.
[[nodiscard]] std::vector<std::pair<std::string_view, std::uint64_t>> list_counters(const StreamCounters& c);

enum class DatagramResult : std::uint8_t { ok, malformed, non_finite };
[[nodiscard]] std::string_view to_string(DatagramResult r) noexcept;

// Parses one datagram for `joints` joints into `out` (untouched unless ok; entries beyond `joints`
// and those not given are 0). JSON has no NaN or infinity: the tokens NaN and Infinity (any case,
// also nan, inf, -Infinity) and numbers beyond the double range (1e999) are non_finite when the
// datagram is otherwise well formed, malformed when it is not. Allocates (the JSON tree): the
// receiver's thread only.
[[nodiscard]] DatagramResult parse_setpoint_datagram(std::string_view text, int joints, StreamSetpoint& out);

// The receiving thread: binds at construction (std::runtime_error naming the address when that
// fails), start() runs it, stop() (and the destructor) ends it within ~100 ms. Each datagram is
// parsed and checked (finite, in order, within `limits`) and pushed into `ring`, or counted and
// dropped. Order is by seq and t both; after `new_stream_after` seconds without an accepted
// set-point any seq and t are accepted again (a sender that restarts from seq 0).
class SetpointReceiver {
 public:
  SetpointReceiver(const sockaddr_in& endpoint, int joints, std::span<const JointLimitsView> limits,
                   SetpointRing& ring, StreamCounters& counters, double new_stream_after = 1.0);
  ~SetpointReceiver();
  SetpointReceiver(const SetpointReceiver&) = delete;
  SetpointReceiver& operator=(const SetpointReceiver&) = delete;

  void start();
  void stop();
  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }  // the bound port (for port 0)

 private:
  void run();
  void handle(std::string_view datagram);

  UdpSocket socket_;
  std::uint16_t port_ = 0;
  int joints_;
  JointValues q_min_{}, q_max_{}, qd_max_{};
  SetpointRing& ring_;
  StreamCounters& counters_;
  std::int64_t new_stream_after_ns_;
  bool have_last_ = false;
  double last_t_ = 0.0;
  std::uint64_t last_seq_ = 0;
  std::int64_t last_accepted_ns_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// The trajectory that plays the ring's set-points (kind "stream", duration kNever). tau = t - offset
// is its playback time on the senders' clock.
//  - restart(measured): waiting, holding the measured pose at rest. Set-points in the ring not
//    after the last one it took are dropped (out_of_order) at the first sample.
//  - Waiting or holding (also while slowing down), a set-point s (the newest popped) starts an
//    approach: a quintic from the current output to s (q; qd, qdd as given, else 0) lasting
//    T = max(quintic_duration within the approach limits, stream_delay), approaching() true.
//    The offset makes tau = s.t at its end: playback lags the sender by T, at least stream_delay.
//    After a timeout this counts a resume.
//  - Playing: the output interpolates the two set-points a.t <= tau < b.t: a cubic Hermite in q
//    when both give qd (C1), else linear in q with qd = (b.q - a.q) / (b.t - a.t), qdd = 0 (C0).
//    Set-points popped with t <= tau are late: counted, dropped. Set-points wait in a queue of
//    SetpointRing::kCapacity (overflow counts as ring_full).
//  - Past the newest set-point (or before one more than stream_timeout after it, a gap): the
//    output goes on at its velocity (qd as given, else the last segment's) with qdd = 0; a
//    set-point that arrives in time is joined from the current output on a quintic within the
//    approach limits (playback falls back by what that needs beyond the set-point's own time:
//    the lag grows). After stream_timeout,
//    counts a timeout and slows to rest on a quintic whose |qdd| <= approach_acceleration
//    (T = max_j 1.5 |qd_j| / a_j, ending at q + qd T / 2), then holds that pose: the arm stays
//    enabled.
//  - Order: while playing (or approaching), a set-point not after the last one taken (seq and t)
//    is out_of_order: counted, dropped. Waiting, slowing down or holding, any set-point starts an
//    approach, so a sender that starts again from seq 0 is followed once the old stream ran out.
// Each sample pops at most the ring's capacity; sample() allocates nothing and throws nothing.
// The extrapolation and the slow-down are not checked against the position limits (the
// supervisor's are).
[[nodiscard]] std::unique_ptr<Trajectory> make_stream_trajectory(int joints, SetpointRing& ring,
                                                                 StreamCounters& counters,
                                                                 const JointValues& approach_velocity,
                                                                 const JointValues& approach_acceleration,
                                                                 double stream_timeout, double stream_delay = 0.02);

}  // namespace sslbpinn::firmware
