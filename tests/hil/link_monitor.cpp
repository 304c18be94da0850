// SPDX-License-Identifier: Apache-2.0
// link-monitor IFACE: prints "<CLOCK_MONOTONIC ns> IFACE down|up" each time the interface's IFF_UP
// changes (rtnetlink RTM_NEWLINK notifications), until SIGINT or SIGTERM. "ready" once it listens,
// so a script can start it, wait for that line, then make the change it wants to see.
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace {
volatile sig_atomic_t g_quit = 0;
extern "C" void on_quit(int) { g_quit = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: link-monitor IFACE\n");
    return 2;
  }
  struct sigaction sa{};
  sa.sa_handler = on_quit;  // no SA_RESTART: recv returns EINTR
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  const int fd = ::socket(AF_NETLINK, SOCK_RAW, NETLINK_ROUTE);
  sockaddr_nl groups{};
  groups.nl_family = AF_NETLINK;
  groups.nl_groups = RTMGRP_LINK;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&groups), sizeof groups) != 0) {
    std::fprintf(stderr, "link-monitor: netlink: %s\n", std::strerror(errno));
    return 1;
  }
  const unsigned index = ::if_nametoindex(argv[1]);
  if (index == 0) {
    std::fprintf(stderr, "link-monitor: no interface %s\n", argv[1]);
    return 1;
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::printf("ready\n");
  int last = -1;  // IFF_UP as last reported
  alignas(nlmsghdr) unsigned char buf[16384];
  while (g_quit == 0) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::fprintf(stderr, "link-monitor: recv: %s\n", std::strerror(errno));
      return 1;
    }
    std::size_t at = 0;
    while (at + sizeof(nlmsghdr) <= static_cast<std::size_t>(n)) {
      nlmsghdr h;
      std::memcpy(&h, buf + at, sizeof h);
      if (h.nlmsg_len < sizeof h) break;
      if (h.nlmsg_type == RTM_NEWLINK && h.nlmsg_len >= NLMSG_ALIGN(sizeof h) + sizeof(ifinfomsg)) {
        ifinfomsg info;
        std::memcpy(&info, buf + at + NLMSG_ALIGN(sizeof h), sizeof info);
        const int up = (info.ifi_flags & IFF_UP) != 0 ? 1 : 0;
        if (info.ifi_index == static_cast<int>(index) && up != last) {
          timespec ts{};
          ::clock_gettime(CLOCK_MONOTONIC, &ts);
          std::printf("%lld %s %s\n", static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec, argv[1],
                      up != 0 ? "up" : "down");
          last = up;
        }
      }
      at += NLMSG_ALIGN(h.nlmsg_len);
    }
  }
  return 0;
}
