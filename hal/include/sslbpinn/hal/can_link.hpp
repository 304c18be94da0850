// SPDX-License-Identifier: Apache-2.0
// A network interface's administrative state over rtnetlink (AF_NETLINK): the family that a
// sandbox allowing only AF_CAN, AF_NETLINK and AF_UNIX (the service unit's RestrictAddressFamilies)
// still has, unlike the AF_INET socket the SIOCSIFFLAGS ioctl needs.
#pragma once

#include <string>
#include <string_view>

#include "sslbpinn/hal/result.hpp"

namespace sslbpinn::hal {

// Sets IFF_UP of `ifname` (RTM_NEWLINK, looked up by name) and waits up to one second for the
// kernel's answer. Returns 0 or the errno: EPERM without CAP_NET_ADMIN, ENODEV for no such
// interface, EINVAL for an empty name or one longer than IFNAMSIZ - 1.
[[nodiscard]] int set_link_up(std::string_view ifname, bool up) noexcept;

// Takes `ifname` down and up again, which makes the kernel drop every frame its queue holds (the
// bitrate and restart-ms settings stay). An empty message on success; otherwise which step failed
// and why, naming CAP_NET_ADMIN when the kernel refused for the lack of it.
[[nodiscard]] Error flush_link_queue(std::string_view ifname);

}  // namespace sslbpinn::hal
