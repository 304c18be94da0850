// SPDX-License-Identifier: Apache-2.0
// SocketCanBus open errors: the no-CAN-kernel path on this host (or a missing interface where CAN exists), and every message.
#include "sslbpinn/hal/socketcan_bus.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <string>

namespace sslbpinn::hal {
namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Whether this kernel can create a CAN socket at all, probed the same way the driver does.
int can_socket_errno() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd >= 0) {
    ::close(fd);
    return 0;
  }
  return errno;
}

TEST(SocketCanBus, OpenFailsWithAnActionableMessage) {
  const canid_t ids[] = {0x000};
  const int probe = can_socket_errno();
  if (probe == EAFNOSUPPORT) {
    const Result<SocketCanBus> r = SocketCanBus::open("vcan0", ids);
    ASSERT_FALSE(r.ok());
    const std::string& m = r.error().message;
    EXPECT_EQ(r.error().errno_value, EAFNOSUPPORT);
    EXPECT_EQ(m.rfind("cannot open CAN interface 'vcan0': this kernel has no CAN support (socket(AF_CAN, SOCK_RAW, "
                      "CAN_RAW) failed (",
                      0),
              0U)
        << m;
    EXPECT_TRUE(contains(m, std::strerror(EAFNOSUPPORT))) << m;
    EXPECT_TRUE(contains(m, "`modprobe can-raw`")) << m;
    EXPECT_TRUE(contains(m, "`modprobe vcan`")) << m;
    EXPECT_TRUE(contains(m, "CONFIG_CAN_RAW")) << m;
  } else {
    ASSERT_EQ(probe, 0) << "socket(AF_CAN) failed with " << std::strerror(probe);
    // CAN exists here: the interface that surely does not exist must be named, with the fix.
    const Result<SocketCanBus> r = SocketCanBus::open("vcansslb9", ids);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().errno_value, ENODEV);
    EXPECT_EQ(r.error().message,
              "cannot open CAN interface 'vcansslb9': no such interface; create it with `ip link add dev vcansslb9 "
              "type vcan && ip link set vcansslb9 up`, or pass the right name (`ip -br link` lists interfaces)");
    // And a non-CAN interface is refused by type.
    const Result<SocketCanBus> lo = SocketCanBus::open("lo", ids);
    ASSERT_FALSE(lo.ok());
    EXPECT_TRUE(contains(lo.error().message, "it is not a CAN interface")) << lo.error().message;
  }
}

TEST(SocketCanBus, InterfaceNameLengthIsCheckedFirst) {
  const Result<SocketCanBus> r = SocketCanBus::open("this-name-is-far-too-long", {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "cannot open CAN interface 'this-name-is-far-too-long': the name must be 1..15 characters, it has 25");
  const Result<SocketCanBus> empty = SocketCanBus::open("", {});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().errno_value, EINVAL);
}

// Every class the socket subscribes to is counted by its own counter, and every fault class the
// kernel reports is subscribed: one error frame per class, as the CAN drivers build them.
TEST(SocketCanErrorMask, EveryFaultClassIsSubscribedAndCountedInItsOwnCounter) {
  struct Row {
    canid_t cls;
    std::array<std::uint8_t, CAN_ERR_DLC> data;
    std::uint64_t CanCounters::*counter;
  };
  const Row rows[] = {
      {CAN_ERR_TX_TIMEOUT, {}, &CanCounters::tx_timeouts},
      {CAN_ERR_LOSTARB, {7}, &CanCounters::lost_arbitration},  // lost in bit 7
      {CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_OVERFLOW}, &CanCounters::controller_overflow},
      {CAN_ERR_PROT, {0, 0, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_LOC_DATA}, &CanCounters::protocol_errors},
      {CAN_ERR_TRX, {0, 0, 0, 0, CAN_ERR_TRX_CANH_NO_WIRE}, &CanCounters::transceiver_errors},
      {CAN_ERR_ACK, {}, &CanCounters::ack_errors},
      {CAN_ERR_BUSOFF, {}, &CanCounters::bus_off},
      {CAN_ERR_BUSERROR, {}, &CanCounters::bus_errors},
      {CAN_ERR_RESTARTED, {}, &CanCounters::restarted},
  };
  const auto class_counts = [](const CanCounters& c) {
    return c.tx_timeouts + c.lost_arbitration + c.controller_overflow + c.protocol_errors + c.transceiver_errors +
           c.ack_errors + c.bus_off + c.bus_errors + c.restarted + c.error_warning + c.error_passive;
  };
  can_err_mask_t covered = 0;
  for (const Row& row : rows) {
    EXPECT_NE(kSocketCanErrorMask & row.cls, 0U) << "class 0x" << std::hex << row.cls << " not subscribed";
    BusState state = BusState::error_active;
    CanCounters c;
    apply_error_frame(make_error_frame(row.cls, row.data), state, c);
    EXPECT_EQ(c.*row.counter, 1U) << "class 0x" << std::hex << row.cls;
    EXPECT_EQ(class_counts(c), 1U) << "class 0x" << std::hex << row.cls << " counted elsewhere too";
    EXPECT_EQ(c.error_frames, 1U);
    EXPECT_EQ(c.received, 0U);  // an error frame is never data
    covered |= row.cls;
  }
  // Nothing subscribed that no counter reads; the counter flag alone is not a class.
  EXPECT_EQ(covered, kSocketCanErrorMask);
  EXPECT_EQ(kSocketCanErrorMask & CAN_ERR_CNT, 0U);
}

TEST(SocketCanErrorMessage, MissingInterfaceSuggestsVcanOrBitrate) {
  EXPECT_EQ(socketcan_error_message(SocketCanStep::find_interface, "vcan0", ENODEV),
            "cannot open CAN interface 'vcan0': no such interface; create it with `ip link add dev vcan0 type vcan && "
            "ip link set vcan0 up`, or pass the right name (`ip -br link` lists interfaces)");
  const std::string m = socketcan_error_message(SocketCanStep::find_interface, "can0", ENODEV);
  EXPECT_TRUE(contains(m, "'can0': no such interface")) << m;
  EXPECT_TRUE(contains(m, "`ip link set can0 up type can bitrate 1000000`")) << m;
  EXPECT_TRUE(contains(m, "`ip link add dev vcan0 type vcan && ip link set vcan0 up`")) << m;
}

TEST(SocketCanErrorMessage, InterfaceDownSaysHowToBringItUp) {
  EXPECT_EQ(socketcan_error_message(SocketCanStep::interface_flags, "can1", ENETDOWN),
            "cannot open CAN interface 'can1': the interface is down; bring it up with `ip link set can1 up` "
            "(real CAN: `ip link set can1 up type can bitrate 1000000`)");
  EXPECT_TRUE(contains(socketcan_error_message(SocketCanStep::bind, "vcan0", ENETDOWN), "`ip link set vcan0 up`"));
}

TEST(SocketCanErrorMessage, PermissionsAndOtherFailuresNameTheCause) {
  const std::string bind = socketcan_error_message(SocketCanStep::bind, "can0", EACCES);
  EXPECT_TRUE(contains(bind, "'can0': permission denied binding the CAN socket")) << bind;
  EXPECT_TRUE(contains(bind, "CAP_NET_RAW")) << bind;
  const std::string sock = socketcan_error_message(SocketCanStep::socket, "can0", EPERM);
  EXPECT_TRUE(contains(sock, "not permitted to create a CAN socket")) << sock;
  EXPECT_EQ(socketcan_error_message(SocketCanStep::interface_flags, "eth0", ENODEV),
            "cannot open CAN interface 'eth0': it is not a CAN interface (its hardware type is not ARPHRD_CAN)");
  const std::string other = socketcan_error_message(SocketCanStep::setsockopt, "can0", ENOMEM);
  EXPECT_TRUE(contains(other, std::strerror(ENOMEM))) << other;
  EXPECT_TRUE(contains(socketcan_error_message(SocketCanStep::socket, "x", EPROTONOSUPPORT), "no CAN support"));
}

}  // namespace
}  // namespace sslbpinn::hal
