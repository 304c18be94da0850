// SPDX-License-Identifier: Apache-2.0
// Link down/up over rtnetlink (see can_link.hpp).
#include "sslbpinn/hal/can_link.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

namespace sslbpinn::hal {
namespace {

// One request: header, ifinfomsg, then the IFLA_IFNAME attribute (all 4-byte aligned).
struct LinkRequest {
  nlmsghdr header;
  ifinfomsg info;
  rtattr name_attr;
  char name[IFNAMSIZ];
};
static_assert(offsetof(LinkRequest, info) == NLMSG_ALIGN(sizeof(nlmsghdr)));
static_assert(offsetof(LinkRequest, name_attr) == NLMSG_ALIGN(sizeof(nlmsghdr)) + NLMSG_ALIGN(sizeof(ifinfomsg)));
static_assert(offsetof(LinkRequest, name) == offsetof(LinkRequest, name_attr) + RTA_ALIGN(sizeof(rtattr)));

// Sends the request and returns the errno of the kernel's acknowledgement (0: done).
int exchange(int fd, const LinkRequest& req) noexcept {
  sockaddr_nl kernel{};
  kernel.nl_family = AF_NETLINK;
  if (::sendto(fd, &req, req.header.nlmsg_len, 0, reinterpret_cast<const sockaddr*>(&kernel), sizeof kernel) < 0)
    return errno;
  alignas(nlmsghdr) unsigned char buf[1024];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK ? ETIMEDOUT : errno;
    }
    std::size_t at = 0;
    const auto len = static_cast<std::size_t>(n);
    while (at + sizeof(nlmsghdr) <= len) {
      nlmsghdr h;
      std::memcpy(&h, buf + at, sizeof h);
      if (h.nlmsg_len < sizeof h || at + h.nlmsg_len > len) return EPROTO;
      if (h.nlmsg_seq == req.header.nlmsg_seq && h.nlmsg_type == NLMSG_ERROR) {
        if (h.nlmsg_len < NLMSG_ALIGN(sizeof h) + sizeof(nlmsgerr)) return EPROTO;
        nlmsgerr e;
        std::memcpy(&e, buf + at + NLMSG_ALIGN(sizeof h), sizeof e);
        return -e.error;  // the acknowledgement: 0, or a negative errno
      }
      at += NLMSG_ALIGN(h.nlmsg_len);
    }
  }
}

}  // namespace

int set_link_up(std::string_view ifname, bool up) noexcept {
  if (ifname.empty() || ifname.size() >= IFNAMSIZ) return EINVAL;
  const int fd = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) return errno;
  const timeval timeout{1, 0};
  (void)::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);

  LinkRequest req{};
  req.header.nlmsg_type = RTM_NEWLINK;
  req.header.nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK;
  req.header.nlmsg_seq = 1;
  req.info.ifi_family = AF_UNSPEC;
  req.info.ifi_index = 0;  // the kernel finds the interface by IFLA_IFNAME
  req.info.ifi_flags = up ? static_cast<unsigned>(IFF_UP) : 0U;
  req.info.ifi_change = IFF_UP;
  req.name_attr.rta_type = IFLA_IFNAME;
  req.name_attr.rta_len = static_cast<unsigned short>(RTA_LENGTH(ifname.size() + 1));
  std::memcpy(req.name, ifname.data(), ifname.size());  // zero-terminated: req is zeroed
  req.header.nlmsg_len = static_cast<std::uint32_t>(offsetof(LinkRequest, name_attr) + RTA_ALIGN(req.name_attr.rta_len));

  const int err = exchange(fd, req);
  ::close(fd);
  return err;
}

Error flush_link_queue(std::string_view ifname) {
  const auto failed = [&](const char* step, int err) {
    std::string msg = concat({step, ": ", std::strerror(err)});
    if (err == EPERM)
      msg += "; it needs CAP_NET_ADMIN (the service unit grants it in AmbientCapabilities and "
             "CapabilityBoundingSet)";
    return Error{std::move(msg), err};
  };
  if (const int err = set_link_up(ifname, false); err != 0) return failed("link down", err);
  if (const int err = set_link_up(ifname, true); err != 0) return failed("link up (the interface is left down)", err);
  return Error{};
}

}  // namespace sslbpinn::hal
