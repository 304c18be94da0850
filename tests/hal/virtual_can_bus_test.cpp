// SPDX-License-Identifier: Apache-2.0
// VirtualCanLink: delivery, stamps, bounded waits, queue overflow, filters and injected faults.
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <array>
#include <thread>

#include "sslbpinn/hal/clock.hpp"

namespace sslbpinn::sim {
namespace {

using hal::CanFrame;
using hal::ReceivedFrame;
using hal::SendStatus;
using hal::WaitStatus;

constexpr std::int64_t kMs = 1'000'000;

TEST(VirtualCanBus, DeliversInOrderToThePeerWithMonotonicStamps) {
  VirtualCanLink link(8);
  const std::int64_t t0 = hal::monotonic_now_ns();
  ASSERT_EQ(link.host().send(CanFrame::classic(0x10, {1})), SendStatus::ok);
  ASSERT_EQ(link.host().send(CanFrame::classic(0x11, {2})), SendStatus::ok);
  std::array<ReceivedFrame, 4> rx{};
  EXPECT_EQ(link.host().receive(rx), 0U);  // no loopback to the sender
  ASSERT_EQ(link.device().receive(rx), 2U);
  EXPECT_EQ(rx[0].frame.id(), 0x10U);
  EXPECT_EQ(rx[1].frame.id(), 0x11U);
  EXPECT_GE(rx[0].rx_time_ns, t0);
  EXPECT_LE(rx[0].rx_time_ns, rx[1].rx_time_ns);
  EXPECT_EQ(link.host().counters().sent, 2U);
  EXPECT_EQ(link.device().counters().received, 2U);
}

TEST(VirtualCanBus, WaitIsBoundedByTheAbsoluteDeadline) {
  VirtualCanLink link;
  const std::int64_t t0 = hal::monotonic_now_ns();
  EXPECT_EQ(link.device().wait_readable_until(t0 + 5 * kMs), WaitStatus::timeout);
  const std::int64_t waited = hal::monotonic_now_ns() - t0;
  EXPECT_GE(waited, 5 * kMs);
  EXPECT_LT(waited, 100 * kMs);
  EXPECT_EQ(link.device().wait_readable_until(t0 - kMs), WaitStatus::timeout);  // past: polls once

  std::thread sender([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    (void)link.host().send(CanFrame::classic(1, {}));
  });
  EXPECT_EQ(link.device().wait_readable_until(hal::monotonic_now_ns() + 1000 * kMs), WaitStatus::readable);
  sender.join();
}

TEST(VirtualCanBus, FullReceiveQueueCountsOverflowAtTheReceiver) {
  VirtualCanLink link(4);
  for (int i = 0; i < 6; ++i) ASSERT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::ok);
  EXPECT_EQ(link.device().pending(), 4U);
  EXPECT_EQ(link.device().counters().rx_overflow, 2U);
}

TEST(VirtualCanBus, InjectedDropsAndSendFailures) {
  VirtualCanLink link;
  link.host().drop_next_sends(2);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::ok);
  EXPECT_EQ(link.device().pending(), 1U);
  EXPECT_EQ(link.host().frames_lost(), 2U);

  link.host().fail_next_sends(1, SendStatus::queue_full);
  EXPECT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::queue_full);
  link.host().fail_next_sends(1, SendStatus::error);
  EXPECT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::error);
  EXPECT_EQ(link.host().counters().tx_dropped, 1U);
  EXPECT_EQ(link.host().counters().tx_errors, 1U);
  EXPECT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::ok);
}

TEST(VirtualCanBus, FilterDropsAndCountsUnexpectedIds) {
  VirtualCanLink link;
  const canid_t ids[] = {0x000};
  ASSERT_TRUE(link.host().set_filter(ids));
  (void)link.device().send(CanFrame::classic(0x000, {}));
  (void)link.device().send(CanFrame::classic(0x001, {}));
  EXPECT_EQ(link.host().pending(), 1U);
  EXPECT_EQ(link.host().counters().unexpected, 1U);
  std::array<canid_t, VirtualCanBus::kMaxFilterIds + 1> too_many{};
  EXPECT_FALSE(link.host().set_filter(too_many));
}

TEST(VirtualCanBus, ErrorFramesDriveStateAndBusOffRefusesSends) {
  VirtualCanLink link;
  link.host().inject_error_frame(hal::make_controller_error_frame(CAN_ERR_CRTL_TX_PASSIVE));
  std::array<ReceivedFrame, 4> rx{};
  EXPECT_EQ(link.host().receive(rx), 0U);  // consumed, not returned
  EXPECT_EQ(link.host().state(), hal::BusState::error_passive);
  link.host().inject_error_frame(hal::make_bus_off_error_frame());
  (void)link.host().receive(rx);
  EXPECT_EQ(link.host().state(), hal::BusState::bus_off);
  EXPECT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::error);
  link.host().inject_error_frame(hal::make_restarted_error_frame());
  (void)link.host().receive(rx);
  EXPECT_EQ(link.host().send(CanFrame::classic(1, {})), SendStatus::ok);
  EXPECT_EQ(link.host().counters().error_frames, 3U);
}

TEST(VirtualCanBus, FdFramesNeedAnFdBus) {
  VirtualCanLink link;
  const std::array<std::uint8_t, 12> payload{};
  const CanFrame fd = CanFrame::fd_frame(0x20, payload, CANFD_BRS);
  EXPECT_EQ(link.host().send(fd), SendStatus::error);
  link.host().set_fd_enabled(true);
  EXPECT_EQ(link.host().send(fd), SendStatus::ok);
  std::array<ReceivedFrame, 1> rx{};
  ASSERT_EQ(link.device().receive(rx), 1U);
  EXPECT_TRUE(rx[0].frame.fd);
  EXPECT_EQ(rx[0].frame.size(), 12U);
}

}  // namespace
}  // namespace sslbpinn::sim
