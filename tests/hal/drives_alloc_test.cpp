// Proves the per-tick path of the drive groups and of CanArm allocates nothing: a counting global
// operator new over thousands of ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>

#include "drive_plant.hpp"
#include "sslbpinn/hal/mit_drives.hpp"
#include "sslbpinn/hal/odrive_codec.hpp"
#include "sslbpinn/hal/odrive_drives.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::size_t> g_allocations{0};
}  // namespace

// Replacing the global allocation functions counts every heap allocation in the process.
// They pair malloc with free by construction; GCC cannot see that once it inlines them.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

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

}  // namespace
}  // namespace sslbpinn::hal
