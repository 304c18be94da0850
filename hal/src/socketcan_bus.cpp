// SPDX-License-Identifier: Apache-2.0
// SocketCanBus: raw CAN socket setup with actionable errors, and the non-blocking per-tick I/O.
#include "sslbpinn/hal/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

#include "sslbpinn/hal/can_link.hpp"
#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::hal {

namespace {

std::string quoted(std::string_view ifname) { return concat({"'", ifname, "'"}); }

// How to create or raise the interface: vcan for a virtual bus, a bitrate for real hardware.
std::string bring_up_hint(std::string_view ifname) {
  if (ifname.rfind("vcan", 0) == 0) {
    return concat({"create it with `ip link add dev ", ifname, " type vcan && ip link set ", ifname, " up`"});
  }
  return concat({"bring it up with `ip link set ", ifname,
                 " up type can bitrate 1000000` (or, for a virtual bus, "
                 "`ip link add dev vcan0 type vcan && ip link set vcan0 up`)"});
}

Error fail(SocketCanStep step, std::string_view ifname, int err) {
  return Error{socketcan_error_message(step, ifname, err), err};
}

}  // namespace

std::string socketcan_error_message(SocketCanStep step, std::string_view ifname, int err) {
  const std::string head = concat({"cannot open CAN interface ", quoted(ifname), ": "});
  const std::string sys = concat({" (", std::strerror(err), ")"});
  switch (step) {
    case SocketCanStep::socket:
      if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
        return concat({head, "this kernel has no CAN support (socket(AF_CAN, SOCK_RAW, CAN_RAW) failed", sys,
                       "). Load the modules with `modprobe can-raw` (and `modprobe vcan` for a virtual bus), "
                       "or use a kernel built with CONFIG_CAN and CONFIG_CAN_RAW; on a host without CAN, "
                       "run under a VM whose kernel has it, or use the in-process virtual bus"});
      }
      if (err == EACCES || err == EPERM) {
        return concat({head, "not permitted to create a CAN socket", sys,
                       "; check the container/seccomp policy or run with the needed capabilities"});
      }
      return concat({head, "socket(AF_CAN) failed", sys});
    case SocketCanStep::find_interface:
      if (err == ENODEV || err == ENXIO) {
        return concat({head, "no such interface; ", bring_up_hint(ifname),
                       ", or pass the right name (`ip -br link` lists interfaces)"});
      }
      return concat({head, "looking the interface up failed", sys});
    case SocketCanStep::interface_flags:
      if (err == ENETDOWN) {
        return concat({head, "the interface is down; bring it up with `ip link set ", ifname,
                       " up` (real CAN: `ip link set ", ifname, " up type can bitrate 1000000`)"});
      }
      if (err == ENODEV) return concat({head, "it is not a CAN interface (its hardware type is not ARPHRD_CAN)"});
      return concat({head, "reading the interface flags failed", sys});
    case SocketCanStep::bind:
      if (err == EACCES || err == EPERM) {
        return concat({head, "permission denied binding the CAN socket", sys,
                       "; run as a user with CAP_NET_RAW or adjust the container policy"});
      }
      if (err == ENETDOWN) {
        return concat({head, "the interface is down; bring it up with `ip link set ", ifname, " up`"});
      }
      if (err == ENODEV) return concat({head, "it is not a CAN interface", sys});
      return concat({head, "bind failed", sys});
    case SocketCanStep::setsockopt:
      return concat({head, "configuring the socket (filters, timestamps, FD) failed", sys});
    case SocketCanStep::mtu:
      return concat({head, "reading the interface MTU failed", sys});
  }
  return concat({head, "failed", sys});
}

Result<SocketCanBus> SocketCanBus::open(std::string_view ifname, std::span<const canid_t> expected_ids,
                                        SocketCanOptions options) {
  if (ifname.empty() || ifname.size() >= IFNAMSIZ) {
    return Error{concat({"cannot open CAN interface ", quoted(ifname), ": the name must be 1..",
                         std::to_string(IFNAMSIZ - 1), " characters, it has ", std::to_string(ifname.size())}),
                 EINVAL};
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return fail(SocketCanStep::socket, ifname, errno);
  // From here the bus owns fd, so every early return closes it.
  SocketCanBus bus(fd, ifname, false);

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname.data(), ifname.size());
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail(SocketCanStep::find_interface, ifname, errno);
  const int ifindex = ifr.ifr_ifindex;

  if (::ioctl(fd, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return fail(SocketCanStep::interface_flags, ifname, ENODEV);
  }
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) return fail(SocketCanStep::interface_flags, ifname, errno);
  if ((ifr.ifr_flags & IFF_UP) == 0) return fail(SocketCanStep::interface_flags, ifname, ENETDOWN);

  if (options.allow_fd) {
    if (::ioctl(fd, SIOCGIFMTU, &ifr) < 0) return fail(SocketCanStep::mtu, ifname, errno);
    if (ifr.ifr_mtu == static_cast<int>(CANFD_MTU)) {
      const int on = 1;
      if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
        return fail(SocketCanStep::setsockopt, ifname, errno);
      }
      bus.fd_enabled_ = true;
    }
  }

  // Filters go in before bind so no unfiltered frame is ever queued on this socket.
  if (!expected_ids.empty()) {
    std::vector<can_filter> filters;
    filters.reserve(expected_ids.size());
    for (const canid_t id : expected_ids) {
      const bool ext = (id & CAN_EFF_FLAG) != 0 || (id & CAN_EFF_MASK) > CAN_SFF_MASK;
      can_filter f{};
      f.can_id = ext ? ((id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (id & CAN_SFF_MASK);
      f.can_mask = (ext ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
      filters.push_back(f);
    }
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
      return fail(SocketCanStep::setsockopt, ifname, errno);
    }
  }
  const can_err_mask_t err_mask = kSocketCanErrorMask;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    return fail(SocketCanStep::setsockopt, ifname, errno);
  }
  // CAN_RAW_LOOPBACK stays at its default (on): on vcan it is the only path between sockets.
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0 ||
      ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) {
    return fail(SocketCanStep::setsockopt, ifname, errno);
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    return fail(SocketCanStep::bind, ifname, errno);
  }
  return bus;
}

SocketCanBus::SocketCanBus(int fd, std::string_view ifname, bool fd_enabled) noexcept
    : fd_(fd), fd_enabled_(fd_enabled) {
  // open() checked the length against IFNAMSIZ - 1, so the name and its terminator fit.
  std::memcpy(ifname_.data(), ifname.data(), std::min(ifname.size(), ifname_.size() - 1));
}

std::string SocketCanBus::flush_tx_queue() {
  const std::string name(ifname_.data());
  // Over rtnetlink: the service unit's RestrictAddressFamilies has no AF_INET for SIOCSIFFLAGS.
  const Error e = flush_link_queue(name);
  if (e.message.empty()) return "flushed the TX queue of " + name + " (link down/up)";
  return "warning: could not flush the TX queue of " + name + " (" + e.message + "); before re-enabling run: ip link set " +
         name + " down && ip link set " + name + " up";
}

SocketCanBus::SocketCanBus(SocketCanBus&& o) noexcept
    : CanBus(std::move(o)),
      fd_(std::exchange(o.fd_, -1)),
      ifname_(o.ifname_),
      fd_enabled_(o.fd_enabled_),
      state_(o.state_),
      counters_(o.counters_) {}

SocketCanBus& SocketCanBus::operator=(SocketCanBus&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(o.fd_, -1);
    ifname_ = o.ifname_;
    fd_enabled_ = o.fd_enabled_;
    state_ = o.state_;
    counters_ = o.counters_;
  }
  return *this;
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

SendStatus SocketCanBus::send(const CanFrame& frame) noexcept {
  if (frame.fd && !fd_enabled_) {
    ++counters_.tx_errors;
    return SendStatus::error;
  }
  const std::size_t mtu = frame.fd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::write(fd_, &frame.raw, mtu);
  if (n == static_cast<ssize_t>(mtu)) {
    ++counters_.sent;
    return SendStatus::ok;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
    ++counters_.tx_dropped;
    return SendStatus::queue_full;
  }
  ++counters_.tx_errors;
  return SendStatus::error;
}

std::size_t SocketCanBus::receive(std::span<ReceivedFrame> out) noexcept {
  std::size_t got = 0;
  // Realtime-to-monotonic offset, read once per drain: SO_TIMESTAMP is CLOCK_REALTIME.
  std::int64_t rt_minus_mono = 0;
  bool have_offset = false;
  while (got < out.size()) {
    ReceivedFrame& dst = out[got];
    dst = ReceivedFrame{};
    iovec iov{&dst.frame.raw, sizeof(canfd_frame)};
    alignas(cmsghdr) std::uint8_t control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    // EAGAIN ends the drain; any other error does too, and the next tick tries again.
    if (n < 0) break;
    const std::int64_t mono_now = monotonic_now_ns();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMP && c->cmsg_len >= CMSG_LEN(sizeof(timeval))) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        dst.kernel_stamp_realtime_ns = static_cast<std::int64_t>(tv.tv_sec) * kNsPerSecond +
                                       static_cast<std::int64_t>(tv.tv_usec) * 1000;
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        counters_.rx_overflow = drops;  // the kernel's count is cumulative per socket
      }
    }
    if ((msg.msg_flags & MSG_TRUNC) != 0 ||
        (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU))) {
      ++counters_.unexpected;
      continue;
    }
    dst.frame.fd = n == static_cast<ssize_t>(CANFD_MTU);
    if (dst.frame.error()) {
      apply_error_frame(dst.frame, state_, counters_);
      continue;
    }
    if (dst.kernel_stamp_realtime_ns != 0) {
      if (!have_offset) {
        rt_minus_mono = realtime_now_ns() - mono_now;
        have_offset = true;
      }
      // A realtime step (NTP) could put the stamp in the future; never report a frame as newer
      // than the moment it was read.
      dst.rx_time_ns = std::min(dst.kernel_stamp_realtime_ns - rt_minus_mono, mono_now);
    } else {
      dst.rx_time_ns = mono_now;
    }
    ++counters_.received;
    ++got;
  }
  return got;
}

WaitStatus SocketCanBus::wait_readable_until(std::int64_t deadline_ns) noexcept {
  for (;;) {
    const std::int64_t left = deadline_ns - monotonic_now_ns();
    const timespec ts = to_timespec(left > 0 ? left : 0);
    pollfd p{fd_, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) {
      return (p.revents & POLLIN) != 0 ? WaitStatus::readable : WaitStatus::error;
    }
    if (r == 0) return WaitStatus::timeout;
    if (errno != EINTR) return WaitStatus::error;
  }
}

}  // namespace sslbpinn::hal
