// SPDX-License-Identifier: Apache-2.0
// vcan_echo: 1 kHz request/response smoke program for HIL runs on (v)CAN.
//
// A responder thread answers every request frame (ID --req-id) with one reply (ID --rsp-id):
// same payload, last byte inverted. The main thread is the "controller": every period it sends
// request <seq> (seq as u32 little-endian in bytes 0..3, then A5 5A C3, then seq & 0xFF), waits
// for the reply with ppoll() up to the end of the tick, drains its socket with
// recvmsg(MSG_DONTWAIT) and takes the kernel's SO_TIMESTAMP receive stamp. Every --hb-every
// ticks it also sends an extended-ID heartbeat (ID --hb-id, u32 counter). It sends exactly
// seconds * 1e6 / period_us requests: a late tick is sent immediately, never skipped, so the
// frame count in a bus log is exact. Replies that miss their tick are counted as late and
// still matched later; replies still missing 200 ms after the last tick fail the run.
//
// Output: key=value lines on stdout (and in --summary FILE) for a host-side checker.
// Exit status: 0 when every request got exactly one correct reply, no frame was dropped and
// at most --max-late replies were late; 1 otherwise; 2 on usage or socket setup errors.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace {

struct Options {
  std::string iface = "vcan0";
  double seconds = 5.0;
  long period_us = 1000;
  canid_t req_id = 0x101;
  canid_t rsp_id = 0x181;
  canid_t hb_id = 0x1ABCDE00;  // extended
  long hb_every = 100;
  long max_late = -1;  // -1: no limit
  std::string summary;
};

[[noreturn]] void usage_error(const std::string& msg) {
  std::fprintf(stderr,
               "vcan_echo: %s\n"
               "usage: vcan_echo [--iface IF] [--seconds S] [--period-us US] [--req-id HEX]\n"
               "                 [--rsp-id HEX] [--hb-id HEX] [--hb-every N] [--max-late N]\n"
               "                 [--summary FILE]\n",
               msg.c_str());
  std::exit(2);
}

long parse_long(const char* s, int base, const char* what) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s, &end, base);
  if (errno != 0 || end == s || *end != '\0') usage_error(std::string("bad value for ") + what);
  return v;
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) usage_error(std::string(a) + " needs a value");
      return argv[++i];
    };
    if (a == "--iface") {
      o.iface = val();
    } else if (a == "--seconds") {
      char* end = nullptr;
      const char* s = val();
      o.seconds = std::strtod(s, &end);
      if (end == s || *end != '\0' || !(o.seconds > 0.0)) usage_error("bad value for --seconds");
    } else if (a == "--period-us") {
      o.period_us = parse_long(val(), 10, "--period-us");
    } else if (a == "--req-id") {
      o.req_id = static_cast<canid_t>(parse_long(val(), 16, "--req-id"));
    } else if (a == "--rsp-id") {
      o.rsp_id = static_cast<canid_t>(parse_long(val(), 16, "--rsp-id"));
    } else if (a == "--hb-id") {
      o.hb_id = static_cast<canid_t>(parse_long(val(), 16, "--hb-id"));
    } else if (a == "--hb-every") {
      o.hb_every = parse_long(val(), 10, "--hb-every");
    } else if (a == "--max-late") {
      o.max_late = parse_long(val(), 10, "--max-late");
    } else if (a == "--summary") {
      o.summary = val();
    } else {
      usage_error("unknown argument " + std::string(a));
    }
  }
  if (o.period_us < 100 || o.period_us > 1'000'000) usage_error("--period-us must be in 100..1000000");
  if (o.req_id > CAN_SFF_MASK || o.rsp_id > CAN_SFF_MASK || o.req_id == o.rsp_id)
    usage_error("--req-id and --rsp-id must be distinct standard (11-bit) IDs");
  if (o.hb_id > CAN_EFF_MASK) usage_error("--hb-id must be a 29-bit ID");
  if (o.hb_every < 1) usage_error("--hb-every must be >= 1");
  if (o.iface.size() >= IFNAMSIZ) usage_error("interface name too long");
  return o;
}

std::int64_t now_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

// Raw CAN socket on iface, non-blocking, receiving only `id` (standard), plus the error
// classes a real-time loop must see. Exits with status 2 on failure (setup only).
int open_can(const std::string& iface, canid_t id, bool timestamps) {
  const int s = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    std::fprintf(stderr, "vcan_echo: socket(PF_CAN): %s\n", std::strerror(errno));
    std::exit(2);
  }
  auto check = [&](int rc, const char* what) {
    if (rc < 0) {
      std::fprintf(stderr, "vcan_echo: %s: %s\n", what, std::strerror(errno));
      std::exit(2);
    }
  };
  const can_filter filter{id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
  check(setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter), "CAN_RAW_FILTER");
  const can_err_mask_t err_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
  check(setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask), "CAN_RAW_ERR_FILTER");
  const int on = 1;
  check(setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on), "SO_RXQ_OVFL");
  if (timestamps) check(setsockopt(s, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on), "SO_TIMESTAMP");
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), iface.size() + 1);
  check(ioctl(s, SIOCGIFINDEX, &ifr), ("SIOCGIFINDEX " + iface).c_str());
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  check(bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), "bind");
  return s;
}

struct RxFrame {
  can_frame frame{};
  std::int64_t stamp_ns = -1;  // SO_TIMESTAMP (CLOCK_REALTIME), -1 if absent
  std::uint32_t drops = 0;     // SO_RXQ_OVFL cumulative count, if present
  bool has_drops = false;
};

// One recvmsg(MSG_DONTWAIT). Returns 1 with a frame, 0 when the queue is empty, -1 on error.
int recv_frame(int s, RxFrame& out) {
  iovec iov{&out.frame, sizeof out.frame};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(s, &msg, MSG_DONTWAIT);
  if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -1;
  if (n != static_cast<ssize_t>(sizeof(can_frame))) return -1;
  out.stamp_ns = -1;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      out.stamp_ns = std::int64_t{tv.tv_sec} * 1'000'000'000 + std::int64_t{tv.tv_usec} * 1000;
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::memcpy(&out.drops, CMSG_DATA(c), sizeof out.drops);
      out.has_drops = true;
    }
  }
  return 1;
}

struct Responder {
  int sock = -1;
  canid_t rsp_id = 0;
  std::atomic<bool> stop{false};
  long rx = 0, tx = 0, tx_drops = 0, errors = 0;
  std::uint32_t rx_overflow = 0;

  void run() {
    RxFrame in;
    while (!stop.load(std::memory_order_relaxed)) {
      pollfd p{sock, POLLIN, 0};
      const timespec to = to_timespec(20'000'000);  // wake up to notice `stop`
      if (ppoll(&p, 1, &to, nullptr) <= 0) continue;
      int r = 0;
      while ((r = recv_frame(sock, in)) == 1) {
        if (in.has_drops) rx_overflow = in.drops;
        if ((in.frame.can_id & CAN_ERR_FLAG) != 0) {
          ++errors;
          continue;
        }
        ++rx;
        can_frame out = in.frame;
        out.can_id = rsp_id;
        out.data[7] = static_cast<std::uint8_t>(~in.frame.data[7]);
        if (write(sock, &out, sizeof out) == static_cast<ssize_t>(sizeof out)) {
          ++tx;
        } else {
          ++tx_drops;  // ENOBUFS/EAGAIN: drop, never sleep and retry
        }
      }
      if (r < 0) ++errors;
    }
  }
};

struct Stats {
  double p50 = 0, p99 = 0, max = 0, mean = 0;
};

Stats stats_us(std::vector<std::int64_t> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto pct = [&](double p) {
    const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
    return static_cast<double>(v[i]) / 1000.0;
  };
  double sum = 0;
  for (auto x : v) sum += static_cast<double>(x);
  s.p50 = pct(0.50);
  s.p99 = pct(0.99);
  s.max = static_cast<double>(v.back()) / 1000.0;
  s.mean = sum / static_cast<double>(v.size()) / 1000.0;
  return s;
}

void fill_request(can_frame& f, canid_t id, std::uint32_t seq) {
  f = can_frame{};
  f.can_id = id;
  f.len = 8;
  std::memcpy(f.data, &seq, 4);  // little-endian on the targets that run this (x86-64, arm64)
  f.data[4] = 0xA5;
  f.data[5] = 0x5A;
  f.data[6] = 0xC3;
  f.data[7] = static_cast<std::uint8_t>(seq & 0xFFU);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const Options opt = parse_args(argc, argv);
  const std::int64_t period = opt.period_us * 1000;
  const auto ticks = static_cast<std::uint32_t>(opt.seconds * 1e6 / static_cast<double>(opt.period_us) + 0.5);

  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  Responder responder;
  responder.sock = open_can(opt.iface, opt.req_id, false);
  responder.rsp_id = opt.rsp_id;
  const int sock = open_can(opt.iface, opt.rsp_id, true);

  std::thread plant([&responder] {
    sched_param sp{};
    sp.sched_priority = 79;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    responder.run();
  });
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;

  // Everything the loop touches is allocated here.
  std::vector<std::uint8_t> seen(ticks, 0);
  std::vector<std::int64_t> rtt_stamp, rtt_app, wake;
  rtt_stamp.reserve(ticks);
  rtt_app.reserve(ticks);
  wake.reserve(ticks);
  std::vector<std::int64_t> tx_real(ticks, 0), tx_mono(ticks, 0);

  long sent = 0, tx_drops = 0, replies = 0, late = 0, dup = 0, bad = 0, errors = 0, hb_sent = 0;
  long no_stamp = 0;
  std::uint32_t rx_overflow = 0;
  RxFrame in;

  // Drains the socket; true when the reply to `want` arrived.
  auto drain = [&](std::uint32_t want) {
    bool got = false;
    int r = 0;
    while ((r = recv_frame(sock, in)) == 1) {
      const std::int64_t t_app = now_ns(CLOCK_MONOTONIC);
      if (in.has_drops) rx_overflow = in.drops;
      if ((in.frame.can_id & CAN_ERR_FLAG) != 0) {
        ++errors;
        continue;
      }
      std::uint32_t seq = 0;
      std::memcpy(&seq, in.frame.data, 4);
      can_frame expect{};
      fill_request(expect, opt.rsp_id, seq);
      expect.data[7] = static_cast<std::uint8_t>(~expect.data[7]);
      if (seq >= ticks || in.frame.can_id != opt.rsp_id || in.frame.len != 8 ||
          std::memcmp(in.frame.data, expect.data, 8) != 0) {
        ++bad;
        continue;
      }
      if (seen[seq] != 0) {
        ++dup;
        continue;
      }
      seen[seq] = 1;
      ++replies;
      if (in.stamp_ns >= 0) {
        rtt_stamp.push_back(in.stamp_ns - tx_real[seq]);
      } else {
        ++no_stamp;
      }
      rtt_app.push_back(t_app - tx_mono[seq]);
      if (seq == want) got = true;
    }
    if (r < 0) ++errors;
    return got;
  };

  const std::int64_t t0 = now_ns(CLOCK_MONOTONIC) + 10 * period;
  for (std::uint32_t k = 0; k < ticks; ++k) {
    const std::int64_t deadline = t0 + std::int64_t{k} * period;
    if (now_ns(CLOCK_MONOTONIC) < deadline) {
      const timespec ts = to_timespec(deadline);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
    }
    wake.push_back(now_ns(CLOCK_MONOTONIC) - deadline);

    can_frame tx{};
    fill_request(tx, opt.req_id, k);
    tx_real[k] = now_ns(CLOCK_REALTIME);
    tx_mono[k] = now_ns(CLOCK_MONOTONIC);
    if (write(sock, &tx, sizeof tx) == static_cast<ssize_t>(sizeof tx)) {
      ++sent;
    } else {
      ++tx_drops;
    }
    if (k % static_cast<std::uint32_t>(opt.hb_every) == 0) {
      can_frame hb{};
      hb.can_id = opt.hb_id | CAN_EFF_FLAG;
      hb.len = 4;
      const auto n = static_cast<std::uint32_t>(hb_sent);
      std::memcpy(hb.data, &n, 4);
      if (write(sock, &hb, sizeof hb) == static_cast<ssize_t>(sizeof hb)) {
        ++hb_sent;
      } else {
        ++tx_drops;
      }
    }

    // Wait for this tick's reply until the tick ends; never block past the deadline.
    const std::int64_t reply_deadline = deadline + period;
    bool got = seen[k] != 0;
    while (!got) {
      const std::int64_t left = reply_deadline - now_ns(CLOCK_MONOTONIC);
      if (left <= 0) break;
      pollfd p{sock, POLLIN, 0};
      const timespec to = to_timespec(left);
      const int pr = ppoll(&p, 1, &to, nullptr);
      if (pr < 0 && errno != EINTR) {
        ++errors;
        break;
      }
      if (pr > 0) got = drain(k);
    }
    if (!got) ++late;
  }
  // Collect late replies.
  const std::int64_t end = now_ns(CLOCK_MONOTONIC) + 200'000'000;
  while (replies + tx_drops < static_cast<long>(ticks)) {
    const std::int64_t left = end - now_ns(CLOCK_MONOTONIC);
    if (left <= 0) break;
    pollfd p{sock, POLLIN, 0};
    const timespec to = to_timespec(left);
    if (ppoll(&p, 1, &to, nullptr) > 0) drain(ticks);
  }
  responder.stop = true;
  plant.join();

  const long missing = static_cast<long>(ticks) - replies;
  const Stats rs = stats_us(rtt_stamp), ra = stats_us(rtt_app), wj = stats_us(wake);
  const bool pass = missing == 0 && tx_drops == 0 && responder.tx_drops == 0 && dup == 0 &&
                    bad == 0 && errors == 0 && responder.errors == 0 && no_stamp == 0 &&
                    rx_overflow == 0 && responder.rx_overflow == 0 &&
                    responder.rx == static_cast<long>(ticks) && (opt.max_late < 0 || late <= opt.max_late);

  char buf[2048];
  const int len = std::snprintf(
      buf, sizeof buf,
      "iface=%s\nperiod_us=%ld\nticks=%u\nrequests_sent=%ld\nreplies=%ld\nmissing_replies=%ld\n"
      "late_replies=%ld\nduplicate_replies=%ld\nbad_replies=%ld\nheartbeats_sent=%ld\n"
      "hb_every=%ld\nreq_id=0x%03X\nrsp_id=0x%03X\nhb_id=0x%08X\ntx_drops=%ld\n"
      "responder_rx=%ld\nresponder_tx=%ld\nresponder_tx_drops=%ld\nrx_overflow=%u\n"
      "responder_rx_overflow=%u\nerrors=%ld\nmissing_timestamps=%ld\nsched_fifo=%s\nmlockall=%s\n"
      "rtt_stamp_us_p50=%.1f\nrtt_stamp_us_p99=%.1f\nrtt_stamp_us_max=%.1f\n"
      "rtt_app_us_p50=%.1f\nrtt_app_us_p99=%.1f\nrtt_app_us_max=%.1f\nrtt_app_us_mean=%.1f\n"
      "wake_jitter_us_p50=%.1f\nwake_jitter_us_p99=%.1f\nwake_jitter_us_max=%.1f\nresult=%s\n",
      opt.iface.c_str(), opt.period_us, ticks, sent, replies, missing, late, dup, bad, hb_sent,
      opt.hb_every, opt.req_id, opt.rsp_id, opt.hb_id, tx_drops, responder.rx, responder.tx,
      responder.tx_drops, rx_overflow, responder.rx_overflow, errors + responder.errors, no_stamp,
      fifo ? "yes" : "no", locked ? "yes" : "no", rs.p50, rs.p99, rs.max, ra.p50, ra.p99, ra.max,
      ra.mean, wj.p50, wj.p99, wj.max, pass ? "PASS" : "FAIL");
  std::fwrite(buf, 1, static_cast<std::size_t>(len), stdout);
  if (!opt.summary.empty()) {
    FILE* f = std::fopen(opt.summary.c_str(), "w");
    if (f == nullptr || std::fwrite(buf, 1, static_cast<std::size_t>(len), f) != static_cast<std::size_t>(len) ||
        std::fclose(f) != 0) {
      std::fprintf(stderr, "vcan_echo: cannot write %s: %s\n", opt.summary.c_str(), std::strerror(errno));
      return 2;
    }
  }
  if (!pass) std::fprintf(stderr, "vcan_echo: FAIL (see the counters above)\n");
  return pass ? 0 : 1;
}
