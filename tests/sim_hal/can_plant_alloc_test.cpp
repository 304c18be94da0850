// SPDX-License-Identifier: Apache-2.0
// Proves CanPlant::service allocates nothing: a counting global operator new around every
// service() and next_deadline_ns() of a seven-joint plant (MIT and ODrive drives on two buses).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "sslbpinn/hal/mit_codec.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

#include "counting_new.hpp"

using sslbpinn::testing::g_allocations;
using sslbpinn::testing::g_counting;

namespace sslbpinn {
namespace {

namespace od = hal::odrive;
using hal::MotorProtocol;

TEST(CanPlantAllocation, CountingOperatorNewSeesAnAllocation) {
  // Guards the guard: if the replacement were not linked in, the test below could not fail.
  g_allocations = 0;
  g_counting = true;
  auto* p = new int(3);
  g_counting = false;
  delete p;
  EXPECT_EQ(g_allocations.load(), 1U);
}

// Joints 0..3 MIT on bus 0, 4..6 ODrive on bus 1; noise, dropped and delayed replies, an error
// frame, a drive fault and the watchdog on, so every path of service() runs.
sim::CanPlantConfig seven_joints(bool lockstep) {
  sim::CanPlantConfig c;
  c.joint_count = 7;
  c.bus_count = 2;
  c.model.kind = sim::ArmModelKind::planar;
  for (int i = 0; i < 7; ++i) c.model.links.push_back({3.0 - 0.3 * i, 0.4, 0.2, 0.05, 1.0, 0.2});
  for (std::size_t j = 0; j < 7; ++j) {
    c.joints[j].protocol = j < 4 ? MotorProtocol::mit : MotorProtocol::odrive;
    c.joints[j].bus = j < 4 ? 0 : 1;
    c.joints[j].motor_id = static_cast<std::uint32_t>(j < 4 ? j + 1 : j - 3);
  }
  c.lockstep = lockstep;
  c.mit_reply_dlc8 = true;
  c.snr_db = 40.0;
  c.drop_every = 9;
  c.delay_ns = 200'000;
  c.delay_from_s = 0.2;
  c.error_frame_at_s = 0.95;  // late: bus 1's host end is bus-off from then on and cannot send
  c.error_frame_bus = 1;
  c.drive_fault_at_s = 0.4;
  c.drive_fault_joint = 5;
  c.drive_fault_code = od::kErrorEstopRequested;
  c.watchdog_ms = 5;
  c.idle_period_ns = 1'000'000;
  return c;
}

// 1000 command periods, with a silence of 20 periods (watchdog, idle feedback) in the middle.
// Returns the allocations seen inside the plant's calls.
std::size_t run(sim::CanPlant& plant, sim::VirtualCanLink& mit_link, sim::VirtualCanLink& odrive_link) {
  const hal::MitLimits lim = hal::kAk80_9Limits;
  std::array<hal::ReceivedFrame, 64> rx{};
  std::int64_t now = 1'000'000'000;
  std::size_t allocations = 0;
  const auto serve = [&] {
    g_allocations = 0;
    g_counting = true;
    plant.service(now);
    (void)plant.next_deadline_ns(now);
    g_counting = false;
    allocations += g_allocations.load();
    while (mit_link.host().receive(rx) > 0 || odrive_link.host().receive(rx) > 0) {
    }
  };
  for (std::uint32_t id = 1; id <= 4; ++id)
    (void)mit_link.host().send(hal::mit::make_special(id, hal::mit::Special::enter_motor_mode));
  for (std::uint32_t node = 1; node <= 3; ++node) {
    (void)odrive_link.host().send(od::encode_set_axis_state(node, od::kAxisStateClosedLoop));
    (void)odrive_link.host().send(od::encode_set_controller_mode(node, od::kControlModeTorque, od::kInputModePassthrough));
  }
  serve();
  for (int k = 0; k < 1000; ++k) {
    now += 1'000'000;
    if (k < 490 || k >= 510) {
      for (std::uint32_t id = 1; id <= 4; ++id) {
        hal::CanFrame f;
        (void)hal::mit::encode_command(id, {0, 0, 0, 0, 2.0 * std::sin(0.01 * k + id)}, lim, f);
        (void)mit_link.host().send(f);
      }
      for (std::uint32_t node = 1; node <= 3; ++node)
        (void)odrive_link.host().send(od::encode_set_input_torque(node, static_cast<float>(0.5 * node)));
    }
    serve();
  }
  return allocations;
}

TEST(CanPlantAllocation, ServiceOfSevenJointsOnTwoBusesAllocatesNothing) {
  for (const bool lockstep : {true, false}) {
    sim::VirtualCanLink mit_link(512), odrive_link(512);
    const sim::CanPlantConfig c = seven_joints(lockstep);
    ASSERT_EQ(sim::validate(c), "");
    std::array<hal::CanBus*, 2> buses{&mit_link.device(), &odrive_link.device()};
    sim::CanPlant plant(buses, c);
    EXPECT_EQ(run(plant, mit_link, odrive_link), 0U) << (lockstep ? "lock step" : "real time");
    // The run did what it claims: rounds, dropped and delayed replies, the faults and the watchdog.
    const sim::CanPlantStats& s = plant.stats();
    EXPECT_GE(s.rounds, 950U);
    EXPECT_GT(s.dropped, 0U);
    EXPECT_GT(s.delayed, 0U);
    EXPECT_EQ(s.error_frames, 1U);
    EXPECT_EQ(s.drive_faults, 1U);
    if (!lockstep) {
      // In the silence: the four MIT drives and the two axes still in closed loop (joint 5 idles on
      // its fault). Lock-step time stands still in it.
      EXPECT_EQ(s.watchdog_expiries, 6U);
    }
    EXPECT_GT(s.bus[0].frames_out, 0U);
    EXPECT_GT(s.bus[1].frames_out, 0U);
  }
}

}  // namespace
}  // namespace sslbpinn
