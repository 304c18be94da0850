// SPDX-License-Identifier: Apache-2.0
// set_link_up / flush_link_queue over rtnetlink, on the loopback interface of a private network
// namespace (a forked child; the host's interfaces are never touched): the flags change, a link
// monitor sees the flush go down then up, unknown and bad names, and without CAP_NET_ADMIN the
// message names the capability. Needs root (unshare); skipped otherwise.
#include <linux/capability.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sslbpinn/hal/can_link.hpp"

namespace sslbpinn::hal {
namespace {

// Runs `body` in a child in a new network namespace. Its failures come back as text: "" passed,
// "skip: ..." when the namespace cannot be made here.
std::string in_private_netns(const std::function<void(std::string&)>& body) {
  int p[2];
  if (::pipe(p) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(p[0]);
    std::string out;
    if (::unshare(CLONE_NEWNET) != 0) {
      out = std::string("skip: unshare(CLONE_NEWNET): ") + std::strerror(errno);
    } else {
      body(out);
    }
    (void)!::write(p[1], out.data(), out.size());
    ::_exit(0);
  }
  ::close(p[1]);
  std::string out;
  char buf[512];
  for (ssize_t n; (n = ::read(p[0], buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  ::close(p[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) out += " (the child did not exit cleanly)";
  return out;
}

#define SKIP_OR_EXPECT_PASSED(result)                                  \
  do {                                                                 \
    const std::string r_ = (result);                                   \
    if (r_.rfind("skip: ", 0) == 0) GTEST_SKIP() << r_.substr(6);      \
    EXPECT_EQ(r_, "");                                                 \
  } while (false)

int flags(const char* ifname) {
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
  const int r = ::ioctl(fd, SIOCGIFFLAGS, &ifr);
  ::close(fd);
  return r < 0 ? -1 : ifr.ifr_flags;
}

void check(std::string& out, bool ok, const std::string& what) {
  if (!ok) out += "FAIL: " + what + "\n";
}

// The IFF_UP state of every RTM_NEWLINK notification for `ifindex` pending on a monitor socket.
std::vector<bool> up_events(int monitor, int ifindex) {
  std::vector<bool> ups;
  alignas(nlmsghdr) unsigned char buf[8192];
  for (;;) {
    const ssize_t n = ::recv(monitor, buf, sizeof buf, MSG_DONTWAIT);
    if (n <= 0) return ups;
    std::size_t at = 0;
    while (at + sizeof(nlmsghdr) <= static_cast<std::size_t>(n)) {
      nlmsghdr h;
      std::memcpy(&h, buf + at, sizeof h);
      if (h.nlmsg_len < sizeof h) return ups;
      if (h.nlmsg_type == RTM_NEWLINK) {
        ifinfomsg info;
        std::memcpy(&info, buf + at + NLMSG_ALIGN(sizeof h), sizeof info);
        if (info.ifi_index == ifindex) ups.push_back((info.ifi_flags & IFF_UP) != 0);
      }
      at += NLMSG_ALIGN(h.nlmsg_len);
    }
  }
}

TEST(CanLink, SetsAndClearsIffUpByName) {
#ifdef SSLBPINN_TEST_EMULATED
  GTEST_SKIP() << "network namespaces under the user-mode emulator";
#endif
  SKIP_OR_EXPECT_PASSED(in_private_netns([](std::string& out) {
    check(out, flags("lo") >= 0 && (flags("lo") & IFF_UP) == 0, "a new namespace's lo starts down");
    check(out, set_link_up("lo", true) == 0, "set_link_up(lo, true)");
    check(out, (flags("lo") & IFF_UP) != 0, "lo is up");
    check(out, set_link_up("lo", false) == 0, "set_link_up(lo, false)");
    check(out, (flags("lo") & IFF_UP) == 0, "lo is down");
    check(out, set_link_up("nosuchif0", true) == ENODEV, "an unknown interface is ENODEV");
    check(out, set_link_up("", true) == EINVAL, "an empty name is EINVAL");
    check(out, set_link_up("sixteen-chars-xx", true) == EINVAL, "a name of IFNAMSIZ characters is EINVAL");
  }));
}

TEST(CanLink, FlushTakesTheLinkDownThenUp) {
#ifdef SSLBPINN_TEST_EMULATED
  GTEST_SKIP() << "network namespaces under the user-mode emulator";
#endif
  SKIP_OR_EXPECT_PASSED(in_private_netns([](std::string& out) {
    check(out, set_link_up("lo", true) == 0, "lo up");
    const int monitor = ::socket(AF_NETLINK, SOCK_RAW, NETLINK_ROUTE);
    sockaddr_nl groups{};
    groups.nl_family = AF_NETLINK;
    groups.nl_groups = RTMGRP_LINK;
    check(out, ::bind(monitor, reinterpret_cast<sockaddr*>(&groups), sizeof groups) == 0, "bind the link monitor");
    const Error e = flush_link_queue("lo");
    check(out, e.message.empty() && e.errno_value == 0, "flush_link_queue(lo): " + e.message);
    check(out, (flags("lo") & IFF_UP) != 0, "lo is up after the flush");
    const std::vector<bool> ups = up_events(monitor, static_cast<int>(::if_nametoindex("lo")));
    check(out, ups.size() >= 2 && !ups.front() && ups.back(),
          "the monitor saw lo go down, then up (" + std::to_string(ups.size()) + " notifications)");
    ::close(monitor);
    const Error missing = flush_link_queue("nosuchif0");
    check(out, missing.errno_value == ENODEV && missing.message.find("link down: ") == 0,
          "an unknown interface: " + missing.message);
  }));
}

TEST(CanLink, WithoutCapNetAdminTheMessageNamesIt) {
#ifdef SSLBPINN_TEST_EMULATED
  GTEST_SKIP() << "network namespaces under the user-mode emulator";
#endif
  SKIP_OR_EXPECT_PASSED(in_private_netns([](std::string& out) {
    check(out, set_link_up("lo", true) == 0, "lo up");
    __user_cap_header_struct hdr{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct data[2]{};
    check(out, ::syscall(SYS_capget, &hdr, data) == 0, "capget");
    data[0].effective &= ~(1U << CAP_NET_ADMIN);
    data[0].permitted &= ~(1U << CAP_NET_ADMIN);
    check(out, ::syscall(SYS_capset, &hdr, data) == 0, "capset without CAP_NET_ADMIN");
    check(out, set_link_up("lo", false) == EPERM, "set_link_up is EPERM");
    const Error e = flush_link_queue("lo");
    check(out, e.errno_value == EPERM, "flush_link_queue: EPERM");
    check(out, e.message.find("link down: ") == 0 && e.message.find("needs CAP_NET_ADMIN") != std::string::npos,
          "the message names the step and the capability: " + e.message);
    check(out, (flags("lo") & IFF_UP) != 0, "lo stays up");
  }));
}

}  // namespace
}  // namespace sslbpinn::hal
