// SPDX-License-Identifier: Apache-2.0
// Proves the per-tick path of the drive groups and of CanArm allocates nothing: a counting global
// operator new over thousands of ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <optional>

#include "drive_plant.hpp"
#include "seqpacket_bus.hpp"
#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/mit_drives.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/odrive_drives.hpp"

#include "counting_new.hpp"

using sslbpinn::testing::g_allocations;
using sslbpinn::testing::g_counting;

namespace sslbpinn::hal {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(DriveAllocation, CountingOperatorNewSeesAnAllocation) {
  // Guards the guard: if the replacement were not linked in, the test below could not fail.
  g_allocations = 0;
  g_counting = true;
  auto* p = new int(3);
  g_counting = false;
  delete p;
  EXPECT_EQ(g_allocations.load(), 1U);
}

TEST(DriveAllocation, ThousandMitTicksIncludingMissingRepliesAllocateNothing) {
  sim::VirtualCanLink link(64);
  testing::DrivePlant plant(link.device());
  plant.add_mit(sim::MitEmulatorConfig{1, 0, kAk80_9Limits, 25, false});
  plant.add_mit(sim::MitEmulatorConfig{2, 0, kAk80_9Limits, 25, true});
  DriveGroupConfig c;
  c.joint_count = 2;
  c.joints[0].motor_id = 1;
  c.joints[1] = JointMapping{2, -1.0, 2.0, 0.5, 10.0, kAk80_9Limits};
  Result<MitDrives> d = MitDrives::create(link.host(), c);
  ASSERT_TRUE(d.ok());
  MitDrives& driver = d.value();
  plant.start();
  ASSERT_TRUE(driver.enable(monotonic_now_ns() + 200 * kMs).ok());
  plant.stop();

  std::size_t ok_reads = 0;
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 1000; ++i) {
    plant.mute(1, i % 100 == 99);  // exercises the error-report path too
    const double tau[2] = {0.001 * i, i % 50 == 0 ? std::numeric_limits<double>::quiet_NaN() : -0.002 * i};
    (void)driver.command_torque(tau);
    (void)driver.write();
    plant.pump(monotonic_now_ns());
    if (driver.read_until(monotonic_now_ns() + (i % 100 == 99 ? 100'000 : 2 * kMs)).ok()) ++ok_reads;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0U);
  EXPECT_EQ(ok_reads, 990U);
  EXPECT_EQ(driver.counters().missing_replies, 10U);
  EXPECT_EQ(driver.counters().command_not_finite, 20U);
}

TEST(DriveAllocation, MitDriveFaultSaturatedAndLateRepliesAllocateNothing) {
  sim::VirtualCanLink link(64);
  testing::DrivePlant plant(link.device());
  plant.add_mit(sim::MitEmulatorConfig{1, 0, kAk80_9Limits, 25, false});
  plant.add_mit(sim::MitEmulatorConfig{2, 0, kAk80_9Limits, 25, true});
  DriveGroupConfig c;
  c.joint_count = 2;
  c.joints[0].motor_id = 1;
  c.joints[1].motor_id = 2;
  Result<MitDrives> d = MitDrives::create(link.host(), c);
  ASSERT_TRUE(d.ok());
  MitDrives& driver = d.value();
  plant.start();
  ASSERT_TRUE(driver.enable(monotonic_now_ns() + 200 * kMs).ok());
  plant.stop();

  std::size_t faults = 0, saturated = 0;
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 300; ++i) {
    // Saturated readings on motor 1 every other tick; from tick 100 on a reply of motor 2 that
    // arrives before the command (late); from tick 200 on motor 2's error byte.
    plant.state(0) = {i % 2 == 0 ? 20.0 : 1.0, 0.0, 0.0};
    if (i >= 100) {
      (void)link.device().send(mit::encode_reply(0, MitReply{2, 0.1, 0.0, 0.0, true, 0, 0}, kAk80_9Limits, true));
    }
    if (i == 200) plant.mit(1).set_error_code(0x05);
    const double tau[2] = {0.01, -0.01};
    (void)driver.command_torque(tau);
    (void)driver.write();
    plant.pump(monotonic_now_ns());
    if (driver.read_until(monotonic_now_ns() + 2 * kMs).error == ActuatorError::drive_fault) ++faults;
    if (driver.saturated_mask() != 0) ++saturated;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0U);
  EXPECT_EQ(faults, 100U);
  EXPECT_EQ(saturated, 150U);
  EXPECT_EQ(driver.counters().late_replies, 200U);
}

TEST(DriveAllocation, ThousandOdriveTicksAllocateNothing) {
  sim::VirtualCanLink link(64);
  testing::DrivePlant plant(link.device());
  plant.add_odrive(sim::OdriveEmulatorConfig{0, 5 * kMs, 1 * kMs, 0, 20.0});
  plant.add_odrive(sim::OdriveEmulatorConfig{1, 5 * kMs, 1 * kMs, 0, 20.0});
  DriveGroupConfig c;
  c.joint_count = 2;
  c.joints[0].motor_id = 0;
  c.joints[1].motor_id = 1;
  Result<OdriveDrives> d = OdriveDrives::create(link.host(), c);
  ASSERT_TRUE(d.ok());
  OdriveDrives& driver = d.value();
  plant.start();
  ASSERT_TRUE(driver.enable(monotonic_now_ns() + 500 * kMs).ok());
  plant.stop();

  std::int64_t sim_time = monotonic_now_ns();
  std::size_t ok_reads = 0;
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 1000; ++i) {
    const double tau[2] = {0.01 * i, -0.01 * i};
    (void)driver.command_torque(tau);
    (void)driver.write();
    sim_time += kMs;
    plant.pump(sim_time);
    if (driver.read_until(monotonic_now_ns() + 2 * kMs).ok()) ++ok_reads;
  }
  // A fault in the drive: the axis idles with an error, and every read reports it.
  plant.odrive(1).raise_error(odrive::kErrorEstopRequested);
  std::size_t faults = 0;
  for (int i = 0; i < 200; ++i) {
    (void)driver.write();
    sim_time += kMs;
    plant.pump(sim_time);
    if (driver.read_until(monotonic_now_ns() + 2 * kMs).error == ActuatorError::drive_fault) ++faults;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0U);
  EXPECT_EQ(ok_reads, 1000U);
  // The next heartbeat is due within its 5 ms period; every read from then on reports the fault.
  EXPECT_GE(faults, 195U);
  EXPECT_LE(faults, 200U);
}


// Seven joints over three buses: can0 MIT motors 1..3 (joints 0..2); can1 MIT motor 1 (joint 3)
// beside ODrive node 4 (joint 4); can2 ODrive nodes 0 and 1 (joints 5, 6). Every 100th tick can2
// is silent, so the read waits out its deadline on the bus that does not answer.
template <class Link>
void seven_joints_on_three_buses(std::array<Link, 3>& links) {
  std::array<std::optional<testing::DrivePlant>, 3> plants;
  for (std::size_t b = 0; b < 3; ++b) plants[b].emplace(links[b].device());
  for (std::uint8_t id = 1; id <= 3; ++id) plants[0]->add_mit(sim::MitEmulatorConfig{id, 0, kAk80_9Limits, 25, false});
  plants[1]->add_mit(sim::MitEmulatorConfig{1, 0, kAk80_9Limits, 25, true});
  plants[1]->add_odrive(sim::OdriveEmulatorConfig{4, 5 * kMs, 1 * kMs, 0, 20.0});
  plants[2]->add_odrive(sim::OdriveEmulatorConfig{0, 5 * kMs, 1 * kMs, 0, 20.0});
  plants[2]->add_odrive(sim::OdriveEmulatorConfig{1, 5 * kMs, 1 * kMs, 0, 20.0});

  CanArmConfig c;
  c.joint_count = 7;
  c.bus_count = 3;
  const std::array<std::size_t, 7> bus{0, 0, 0, 1, 1, 2, 2};
  const std::array<std::uint32_t, 7> id{1, 2, 3, 1, 4, 0, 1};
  for (std::size_t j = 0; j < 7; ++j) {
    c.joints[j].bus = bus[j];
    c.joints[j].protocol = j >= 4 ? MotorProtocol::odrive : MotorProtocol::mit;
    c.joints[j].mapping.motor_id = id[j];
    c.joints[j].mapping.torque_max = 10.0;
  }
  std::array<CanBus*, 3> buses{&links[0].host(), &links[1].host(), &links[2].host()};
  Result<CanArm> a = CanArm::create(buses, c);
  ASSERT_TRUE(a.ok()) << a.error().message;
  CanArm& arm = a.value();
  for (auto& p : plants) p->start();
  const ActuatorStatus enabled = arm.enable(monotonic_now_ns() + 500 * kMs);
  for (auto& p : plants) p->stop();
  ASSERT_TRUE(enabled.ok()) << enabled.what();
  ASSERT_EQ(arm.group_count(), 4U);

  std::int64_t sim_time = monotonic_now_ns();
  std::size_t ok_reads = 0, no_reply = 0;
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 1000; ++i) {
    const bool silent = i % 100 == 99;
    plants[2]->mute(0, silent);
    plants[2]->mute(1, silent);
    std::array<double, 7> tau{};
    for (std::size_t j = 0; j < 7; ++j) tau[j] = 0.001 * i * (j % 2 == 0 ? 1.0 : -1.0);
    if (i % 50 == 0) tau[3] = std::numeric_limits<double>::quiet_NaN();
    (void)arm.command_torque(tau);
    (void)arm.write();
    sim_time += kMs;
    for (auto& p : plants) p->pump(sim_time);
    const ActuatorStatus s = arm.read_until(monotonic_now_ns() + (silent ? 300'000 : 20 * kMs));
    if (s.ok()) ++ok_reads;
    if (s.error == ActuatorError::no_reply) ++no_reply;
    (void)arm.bus_state();
    (void)arm.stale_mask();
    (void)arm.saturated_mask();
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0U);
  EXPECT_EQ(ok_reads, 990U);
  EXPECT_EQ(no_reply, 10U);
  EXPECT_EQ(arm.counters().missing_replies, 20U);  // both axes of can2, ten times
  EXPECT_EQ(arm.counters().command_not_finite, 20U);
  EXPECT_EQ(arm.counters().writes, 4000U);  // four groups
  EXPECT_EQ(arm.counters().wrong_id + arm.counters().malformed + arm.counters().unknown_motor, 0U);
}

TEST(DriveAllocation, CanArmWithSevenJointsOnThreeInProcessBusesAllocatesNothingPerTick) {
  std::array<sim::VirtualCanLink, 3> links{sim::VirtualCanLink{64}, sim::VirtualCanLink{64}, sim::VirtualCanLink{64}};
  seven_joints_on_three_buses(links);
}

TEST(DriveAllocation, CanArmWithSevenJointsOnThreePolledBusesAllocatesNothingPerTick) {
  std::array<testing::SeqpacketLink, 3> links;
  seven_joints_on_three_buses(links);
}
}  // namespace
}  // namespace sslbpinn::hal
