// SPDX-License-Identifier: Apache-2.0
// The set-point stream: datagram parsing, the receiver thread and the trajectory that plays the
// set-points (setpoint_stream.hpp, docs/live-link.md).
#include "sslbpinn/firmware/setpoint_stream.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace sslbpinn::firmware {
namespace {

using nlohmann::json;

bool lower_equal(std::string_view a, std::string_view lower) {
  return a.size() == lower.size() &&
         std::equal(a.begin(), a.end(), lower.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == y;
         });
}

// The text with every non-finite token outside strings (NaN, Infinity, inf in any case; numbers
// that overflow a double) replaced by 0, and how many there were. nlohmann rejects them all.
std::string replace_non_finite(std::string_view text, int& replaced) {
  std::string out;
  out.reserve(text.size());
  replaced = 0;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '"') {  // a string, copied whole with its escapes
      std::size_t k = i + 1;
      while (k < text.size() && text[k] != '"') k += text[k] == '\\' ? 2U : 1U;
      k = std::min(k + 1, text.size());
      out.append(text.substr(i, k - i));
      i = k;
    } else if (std::isalpha(static_cast<unsigned char>(c))) {
      std::size_t k = i;
      while (k < text.size() && std::isalpha(static_cast<unsigned char>(text[k]))) ++k;
      const std::string_view word = text.substr(i, k - i);
      if (lower_equal(word, "nan") || lower_equal(word, "inf") || lower_equal(word, "infinity")) {
        out += '0';
        ++replaced;
      } else {
        out.append(word);
      }
      i = k;
    } else if (c == '-' || std::isdigit(static_cast<unsigned char>(c))) {
      std::size_t k = i + 1;
      while (k < text.size() && (std::isdigit(static_cast<unsigned char>(text[k])) || text[k] == '.' ||
                                 text[k] == 'e' || text[k] == 'E' || text[k] == '+' || text[k] == '-'))
        ++k;
      const std::string number(text.substr(i, k - i));
      char* end = nullptr;
      const double v = std::strtod(number.c_str(), &end);
      if (end == number.c_str() + number.size() && std::isinf(v)) {
        out += '0';
        ++replaced;
      } else {
        out += number;
      }
      i = k;
    } else {
      out += c;
      ++i;
    }
  }
  return out;
}

bool read_number(const json& v, double& out) {
  if (!v.is_number()) return false;
  out = v.get<double>();
  return true;
}

bool read_joints(const json& v, int joints, JointValues& out) {
  if (!v.is_array() || v.size() != static_cast<std::size_t>(joints)) return false;
  for (int j = 0; j < joints; ++j)
    if (!read_number(v[static_cast<std::size_t>(j)], out[static_cast<std::size_t>(j)])) return false;
  return true;
}

// The set-point of a parsed object: false when a field is missing or of the wrong type or size.
bool extract(const json& j, int joints, StreamSetpoint& s) {
  if (!j.is_object()) return false;
  const auto t = j.find("t"), seq = j.find("seq"), q = j.find("q");
  if (t == j.end() || seq == j.end() || q == j.end()) return false;
  if (!read_number(*t, s.t)) return false;
  if (seq->is_number_unsigned()) {
    s.seq = seq->get<std::uint64_t>();
  } else if (seq->is_number_integer() && seq->get<std::int64_t>() >= 0) {
    s.seq = static_cast<std::uint64_t>(seq->get<std::int64_t>());
  } else {
    return false;
  }
  if (!read_joints(*q, joints, s.q)) return false;
  const auto optional = [&](const char* key, JointValues& v, bool& has) {
    const auto it = j.find(key);
    has = it != j.end() && !it->is_null();
    return !has || read_joints(*it, joints, v);
  };
  return optional("qd", s.qd, s.has_qd) && optional("qdd", s.qdd, s.has_qdd);
}

bool all_finite(const StreamSetpoint& s, int joints) {
  if (!std::isfinite(s.t)) return false;
  for (int j = 0; j < joints; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (!std::isfinite(s.q[u]) || (s.has_qd && !std::isfinite(s.qd[u])) || (s.has_qdd && !std::isfinite(s.qdd[u])))
      return false;
  }
  return true;
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void bump(std::atomic<std::uint64_t>& c) noexcept { c.fetch_add(1, std::memory_order_relaxed); }

}  // namespace

std::vector<std::pair<std::string_view, std::uint64_t>> list_counters(const StreamCounters& c) {
  const auto v = [](const std::atomic<std::uint64_t>& a) { return a.load(std::memory_order_relaxed); };
  return {{"received", v(c.received)},   {"accepted", v(c.accepted)},       {"malformed", v(c.malformed)},
          {"out_of_order", v(c.out_of_order)}, {"non_finite", v(c.non_finite)}, {"out_of_limits", v(c.out_of_limits)},
          {"ring_full", v(c.ring_full)}, {"late", v(c.late)},               {"timeouts", v(c.timeouts)},
          {"resumes", v(c.resumes)}};
}

std::string_view to_string(DatagramResult r) noexcept {
  switch (r) {
    case DatagramResult::ok: return "ok";
    case DatagramResult::malformed: return "malformed";
    case DatagramResult::non_finite: return "non-finite";
  }
  return "?";
}

DatagramResult parse_setpoint_datagram(std::string_view text, int joints, StreamSetpoint& out) {
  if (text.size() > kMaxSetpointDatagram || joints < 1 || joints > kMaxConfigJoints) return DatagramResult::malformed;
  StreamSetpoint s{};
  json j = json::parse(text, nullptr, false);
  if (!j.is_discarded()) {
    if (!extract(j, joints, s)) return DatagramResult::malformed;
    if (!all_finite(s, joints)) return DatagramResult::non_finite;
    out = s;
    return DatagramResult::ok;
  }
  // Not JSON: non-finite if it is a well-formed set-point once its non-finite tokens are numbers.
  int replaced = 0;
  const std::string finite = replace_non_finite(text, replaced);
  if (replaced == 0) return DatagramResult::malformed;
  j = json::parse(finite, nullptr, false);
  return !j.is_discarded() && extract(j, joints, s) ? DatagramResult::non_finite : DatagramResult::malformed;
}

// ---------------------------------------------------------------------------------------------
// Receiver

SetpointReceiver::SetpointReceiver(const sockaddr_in& endpoint, int joints, std::span<const JointLimitsView> limits,
                                   SetpointRing& ring, StreamCounters& counters, double new_stream_after)
    : socket_([&] {
        try {
          return UdpSocket(endpoint);
        } catch (const std::runtime_error& e) {
          throw std::runtime_error(std::string("set-point stream: ") + e.what());
        }
      }()),
      joints_(joints),
      ring_(ring),
      counters_(counters),
      new_stream_after_ns_(static_cast<std::int64_t>(new_stream_after * 1e9)) {
  if (joints < 1 || joints > kMaxConfigJoints || limits.size() != static_cast<std::size_t>(joints))
    throw std::invalid_argument("set-point stream: " + std::to_string(joints) + " joints and " +
                                std::to_string(limits.size()) + " joint limits");
  for (std::size_t j = 0; j < limits.size(); ++j) {
    q_min_[j] = limits[j].position_min;
    q_max_[j] = limits[j].position_max;
    qd_max_[j] = limits[j].velocity_max;
  }
  port_ = ntohs(socket_.local().sin_port);
}

SetpointReceiver::~SetpointReceiver() { stop(); }

void SetpointReceiver::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
}

void SetpointReceiver::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void SetpointReceiver::run() {
  char buf[kMaxSetpointDatagram + 1];
  while (!stop_.load(std::memory_order_relaxed)) {
    pollfd p{socket_.fd(), POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;  // timeout (look at stop_) or EINTR
    // What is queued, up to a bound, then stop_ is looked at again.
    for (int i = 0; i < 4096; ++i) {
      // MSG_TRUNC: the datagram's real length, so a longer one is recognised, not cut.
      const ssize_t n = ::recv(socket_.fd(), buf, sizeof buf, MSG_TRUNC);
      if (n < 0) {
        if (errno == EINTR) continue;
        break;  // EAGAIN: all read
      }
      bump(counters_.received);
      if (static_cast<std::size_t>(n) > kMaxSetpointDatagram) {
        bump(counters_.malformed);
        continue;
      }
      handle(std::string_view(buf, static_cast<std::size_t>(n)));
    }
  }
}

void SetpointReceiver::handle(std::string_view datagram) {
  StreamSetpoint s;
  switch (parse_setpoint_datagram(datagram, joints_, s)) {
    case DatagramResult::ok: break;
    case DatagramResult::malformed: bump(counters_.malformed); return;
    case DatagramResult::non_finite: bump(counters_.non_finite); return;
  }
  const std::int64_t now = now_ns();
  if (have_last_ && now - last_accepted_ns_ > new_stream_after_ns_) have_last_ = false;  // a new stream
  if (have_last_ && !(s.seq > last_seq_ && s.t > last_t_)) {
    bump(counters_.out_of_order);
    return;
  }
  for (int j = 0; j < joints_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (!(s.q[u] >= q_min_[u] && s.q[u] <= q_max_[u]) || (s.has_qd && std::abs(s.qd[u]) > qd_max_[u])) {
      bump(counters_.out_of_limits);
      return;
    }
  }
  if (!ring_.push(s)) {
    bump(counters_.ring_full);
    return;
  }
  bump(counters_.accepted);
  have_last_ = true;
  last_seq_ = s.seq;
  last_t_ = s.t;
  last_accepted_ns_ = now;
}

// ---------------------------------------------------------------------------------------------
// Trajectory

namespace {

class StreamTrajectory final : public Trajectory {
 public:
  StreamTrajectory(int joints, SetpointRing& ring, StreamCounters& counters, const JointValues& approach_velocity,
                   const JointValues& approach_acceleration, double stream_timeout, double stream_delay) noexcept
      : Trajectory(joints),
        ring_(ring),
        counters_(counters),
        vmax_(approach_velocity),
        amax_(approach_acceleration),
        timeout_(stream_timeout),
        delay_(stream_delay) {}

  void restart(const JointValues& measured) noexcept override {
    mode_ = Mode::waiting;
    out_ = Setpoint{};
    out_.q = measured;
    count_ = 0;
    have_target_ = false;
    extrapolating_ = false;
    timed_out_ = false;
    first_drain_ = true;
  }

  void sample(double t, Setpoint& out) noexcept override {
    drain(t);
    if (have_target_ && (mode_ == Mode::waiting || mode_ == Mode::slowing || mode_ == Mode::holding))
      start_approach(t);
    switch (mode_) {
      case Mode::waiting:
      case Mode::holding: break;
      case Mode::slowing:
        segment_.sample(t - segment_start_, out_);
        if (t - segment_start_ >= segment_.duration()) hold();
        break;
      case Mode::approaching:
        segment_.sample(t - segment_start_, out_);
        if (t - segment_start_ >= segment_.duration()) {
          mode_ = Mode::playing;
          play(t);
        }
        break;
      case Mode::joining:
        segment_.sample(t - segment_start_, out_);
        if (t - segment_start_ >= segment_.duration()) {
          a_ = joined_;
          mode_ = Mode::playing;
          play(t);
        }
        break;
      case Mode::playing: play(t); break;
    }
    out = out_;
  }

  [[nodiscard]] double duration() const noexcept override { return kNever; }
  [[nodiscard]] bool approaching() const noexcept override { return mode_ == Mode::approaching; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "stream"; }

 private:
  enum class Mode : std::uint8_t { waiting, approaching, playing, joining, slowing, holding };
  static constexpr std::size_t kQueue = SetpointRing::kCapacity;

  [[nodiscard]] std::size_t n() const noexcept { return static_cast<std::size_t>(joints()); }
  StreamSetpoint& front() noexcept { return queue_[head_]; }
  StreamSetpoint& back() noexcept { return queue_[(head_ + count_ - 1) % kQueue]; }
  void pop_front() noexcept {
    head_ = (head_ + 1) % kQueue;
    --count_;
  }

  // Takes what the ring holds. Playing (or approaching): in order (seq and t both after the last
  // taken) into the queue unless late. Otherwise the newest becomes the target, whatever its seq:
  // a sender that started again is followed; only at the first sample after a restart are the
  // set-points not after the last one played dropped (they were in the ring before the enable).
  void drain(double t) noexcept {
    const bool live = mode_ == Mode::approaching || mode_ == Mode::playing || mode_ == Mode::joining;
    const double tau = t - offset_;
    StreamSetpoint s;
    for (std::size_t i = 0; i < SetpointRing::kCapacity && ring_.pop(s); ++i) {
      if ((live || first_drain_) && have_last_ && !(s.seq > last_seq_ && s.t > last_t_)) {
        bump(counters_.out_of_order);
        continue;
      }
      have_last_ = true;
      last_seq_ = s.seq;
      last_t_ = s.t;
      if (!live) {
        target_ = s;
        have_target_ = true;
      } else if (s.t <= tau) {
        bump(counters_.late);
      } else if (count_ == kQueue) {
        bump(counters_.ring_full);
      } else {
        queue_[(head_ + count_) % kQueue] = s;
        ++count_;
      }
    }
    first_drain_ = false;
  }

  void start_approach(double t) noexcept {
    if (mode_ == Mode::slowing) segment_.sample(t - segment_start_, out_);  // from where it is now
    Setpoint to;
    for (std::size_t j = 0; j < n(); ++j) {
      to.q[j] = target_.q[j];
      to.qd[j] = target_.has_qd ? target_.qd[j] : 0.0;
      to.qdd[j] = target_.has_qdd ? target_.qdd[j] : 0.0;
    }
    const double T = std::max(quintic_duration(joints(), out_, to, vmax_, amax_), delay_);
    segment_ = QuinticSegment(joints(), out_, to, T);
    segment_start_ = t;
    offset_ = t + T - target_.t;  // tau = target.t at the approach's end
    a_ = target_;
    a_.qd = to.qd;  // the velocity to go on with if nothing follows
    count_ = 0;
    have_target_ = false;
    extrapolating_ = false;
    mode_ = Mode::approaching;
    if (timed_out_) {
      bump(counters_.resumes);
      timed_out_ = false;
    }
  }

  void play(double t) noexcept {
    const double tau = t - offset_;
    while (count_ > 0 && front().t <= tau) {
      StreamSetpoint& b = front();
      if (!b.has_qd)  // the segment's slope: the velocity to go on with if nothing follows b
        for (std::size_t j = 0; j < n(); ++j) b.qd[j] = (b.q[j] - a_.q[j]) / (b.t - a_.t);
      a_ = b;
      pop_front();
      extrapolating_ = false;
    }
    // A next set-point more than stream_timeout after a is a gap: the stream stopped in between.
    if (count_ > 0 && front().t - a_.t <= timeout_) {
      if (!extrapolating_) {
        interpolate(front(), tau);
        return;
      }
      // Join b from where the output went on, on a quintic within the approach limits: a
      // set-point that came in just ahead of the playback would otherwise ask for any
      // acceleration. Where the limits need longer than b is ahead, playback falls back by the
      // difference (the lag grows), so b is still reached at its own time.
      joined_ = front();
      pop_front();
      Setpoint to;
      for (std::size_t j = 0; j < n(); ++j) {
        to.q[j] = joined_.q[j];
        if (!joined_.has_qd) joined_.qd[j] = (joined_.q[j] - out_.q[j]) / (joined_.t - tau);
        to.qd[j] = joined_.qd[j];
      }
      const double T = std::max(joined_.t - tau, quintic_duration(joints(), out_, to, vmax_, amax_));
      offset_ += T - (joined_.t - tau);
      segment_ = QuinticSegment(joints(), out_, to, T);
      segment_start_ = t;
      extrapolating_ = false;
      mode_ = Mode::joining;
      return;
    }
    const double dt = tau - a_.t;
    if (dt > timeout_) {
      time_out(t, tau);
      return;
    }
    for (std::size_t j = 0; j < n(); ++j) {
      out_.q[j] = a_.q[j] + a_.qd[j] * dt;
      out_.qd[j] = a_.qd[j];
      out_.qdd[j] = 0.0;
    }
    extrapolating_ = true;
  }

  void interpolate(const StreamSetpoint& b, double tau) noexcept {
    const double h = b.t - a_.t, x = (tau - a_.t) / h;
    if (a_.has_qd && b.has_qd) {  // cubic Hermite: C1
      const double x2 = x * x, x3 = x2 * x;
      const double h00 = 2 * x3 - 3 * x2 + 1, h10 = x3 - 2 * x2 + x, h01 = -2 * x3 + 3 * x2, h11 = x3 - x2;
      const double d00 = 6 * x2 - 6 * x, d10 = 3 * x2 - 4 * x + 1, d11 = 3 * x2 - 2 * x;
      const double dd00 = 12 * x - 6, dd10 = 6 * x - 4, dd11 = 6 * x - 2;
      for (std::size_t j = 0; j < n(); ++j) {
        const double qa = a_.q[j], qb = b.q[j], va = a_.qd[j] * h, vb = b.qd[j] * h;
        out_.q[j] = h00 * qa + h10 * va + h01 * qb + h11 * vb;
        out_.qd[j] = (d00 * (qa - qb) + d10 * va + d11 * vb) / h;
        out_.qdd[j] = (dd00 * (qa - qb) + dd10 * va + dd11 * vb) / (h * h);
      }
    } else {  // linear: C0
      for (std::size_t j = 0; j < n(); ++j) {
        const double slope = (b.q[j] - a_.q[j]) / h;
        out_.q[j] = a_.q[j] + slope * (tau - a_.t);
        out_.qd[j] = slope;
        out_.qdd[j] = 0.0;
      }
    }
  }

  // No set-point for stream_timeout: slow down from the extrapolated state to rest with
  // |qdd| <= approach_acceleration. From (q, v, 0) to (q + v T / 2, 0, 0) in T the quintic's
  // velocity is v (1 - 3 s^2 + 2 s^3), s = t / T, whose peak |qdd| is 1.5 |v| / T.
  void time_out(double t, double tau) noexcept {
    bump(counters_.timeouts);
    timed_out_ = true;
    Setpoint from, to;
    double T = 0.0;
    for (std::size_t j = 0; j < n(); ++j) {
      from.q[j] = a_.q[j] + a_.qd[j] * (tau - a_.t);
      from.qd[j] = a_.qd[j];
      if (amax_[j] > 0.0) T = std::max(T, 1.5 * std::abs(from.qd[j]) / amax_[j]);
    }
    for (std::size_t j = 0; j < n(); ++j) to.q[j] = from.q[j] + from.qd[j] * T / 2;
    segment_ = QuinticSegment(joints(), from, to, T);
    segment_start_ = t;
    out_ = from;
    mode_ = Mode::slowing;
    if (count_ > 0) {  // set-points after a gap: the next sample approaches the newest
      target_ = back();
      have_target_ = true;
      count_ = 0;
    }
    if (T <= 0.0) hold();
  }

  void hold() noexcept {
    mode_ = Mode::holding;
    for (std::size_t j = 0; j < n(); ++j) out_.qd[j] = out_.qdd[j] = 0.0;
  }

  SetpointRing& ring_;
  StreamCounters& counters_;
  JointValues vmax_, amax_;
  double timeout_, delay_;

  Mode mode_ = Mode::waiting;
  Setpoint out_{};
  QuinticSegment segment_;
  double segment_start_ = 0.0, offset_ = 0.0;
  StreamSetpoint a_{}, target_{}, joined_{};
  bool have_target_ = false, extrapolating_ = false, timed_out_ = false, first_drain_ = false;
  bool have_last_ = false;
  std::uint64_t last_seq_ = 0;
  double last_t_ = 0.0;
  std::array<StreamSetpoint, kQueue> queue_{};
  std::size_t head_ = 0, count_ = 0;
};

}  // namespace

std::unique_ptr<Trajectory> make_stream_trajectory(int joints, SetpointRing& ring, StreamCounters& counters,
                                                   const JointValues& approach_velocity,
                                                   const JointValues& approach_acceleration, double stream_timeout,
                                                   double stream_delay) {
  if (joints < 1 || joints > kMaxConfigJoints) throw std::invalid_argument("stream: 1 to 8 joints");
  return std::make_unique<StreamTrajectory>(joints, ring, counters, approach_velocity, approach_acceleration,
                                            stream_timeout, stream_delay);
}

}  // namespace sslbpinn::firmware
