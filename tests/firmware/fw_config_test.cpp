// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw configuration: the example files parse, every kind of bad value is refused with key, value and range.
#include "sslbpinn/firmware/fw_config.hpp"
#include "sslbpinn/firmware/joint_limits.hpp"

#include <gtest/gtest.h>

#include <functional>

#include <string>
#include <vector>

namespace fw = sslbpinn::firmware;

namespace {

// Parses `text` and returns the error (fails the test when it parses).
fw::ConfigError refused(const std::string& text) {
  try {
    (void)fw::parse_fw_config(text, "bad.toml");
  } catch (const fw::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return fw::ConfigError("", "", "", "");
}

const char* kTwoJoints = "[[joints]]\nname = \"a\"\n[[joints]]\nname = \"b\"\n";

}  // namespace

TEST(FwConfig, ExampleFilesParse) {
  const std::string dir = SSLBPINN_FW_CONFIG_DIR;
  const fw::FwConfig sim = fw::load_fw_config(dir + "/fw-sim.toml");
  EXPECT_TRUE(sim.bus.is_sim());
  EXPECT_EQ(sim.loop.rate, 1000.0);
  EXPECT_EQ(sim.joints[1].name, "elbow");
  EXPECT_EQ(sim.joints[0].torque_max, 80.0);
  const fw::FwConfig mit = fw::load_fw_config(dir + "/fw-vcan-mit.toml");
  EXPECT_EQ(mit.bus.interface, "vcan0");
  EXPECT_EQ(mit.joints[1].motor_id, 2u);
  EXPECT_EQ(mit.joints[1].limits_name, "custom");
  EXPECT_EQ(mit.joints[1].limits.t_max, 18.0);
  const fw::FwConfig od = fw::load_fw_config(dir + "/fw-can-odrive.toml");
  EXPECT_EQ(od.joints[0].protocol, sslbpinn::hal::MotorProtocol::odrive);
  EXPECT_EQ(od.joints[1].sign, -1.0);
  EXPECT_EQ(od.safety.on_safe_stop, fw::OnSafeStop::hold);
  const sslbpinn::hal::CanArmConfig m = fw::can_arm_config(od);
  EXPECT_DOUBLE_EQ(m.joints[0].mapping.torque_max, 15.0 / 9.0);
}

TEST(FwConfig, ControllerTablesUseTheSimParser) {
  const fw::FwConfig c = fw::parse_fw_config("[gains]\nk1 = 20.0\n[plant]\np1 = 4.0\n", "x.toml");
  EXPECT_EQ(c.runtime.controller.gains.k1, 20.0);
  EXPECT_EQ(c.runtime.plant.two_link.p1, 4.0);
  const fw::ConfigError e = refused("[gains]\nk1 = -1.0\n");
  EXPECT_EQ(e.key(), "gains.k1");
  EXPECT_EQ(e.value(), "-1");
  EXPECT_EQ(refused("[simulation]\nrate = 500.0\n").key(), "simulation.rate");
}

// The controller tables reach the sim parser as tables, not printed and read again: small floats
// in arrays (which toml++ 3.3's printer mishandles) and the error's file name come through as given.
TEST(FwConfig, ControllerTablesReachTheSimParserUnchanged) {
  const fw::FwConfig c =
      fw::parse_fw_config("[simulation]\nq0 = [1e-300, -0.05]\nqd0 = [0.0, 0.05]\n[gains]\nxi = [0.01, 3]\n", "x.toml");
  EXPECT_EQ(c.runtime.simulation.q0[0], 1e-300);
  EXPECT_EQ(c.runtime.simulation.q0[1], -0.05);
  EXPECT_EQ(c.runtime.simulation.qd0[1], 0.05);
  EXPECT_EQ(c.runtime.controller.xi[0], 0.01);
  EXPECT_EQ(c.runtime.controller.xi[1], 3.0);
  const fw::ConfigError e = refused("[simulation]\nqd0 = [0.0, nan]\n");
  EXPECT_EQ(e.file(), "bad.toml");
  EXPECT_EQ(e.key(), "simulation.qd0");
  EXPECT_EQ(e.value(), "nan");
}

TEST(FwConfig, BadValuesNameKeyValueAndRange) {
  struct Case {
    std::string text, key, value, allowed_part;
  };
  const Case cases[] = {
      {"[loop]\nrate = 50000.0\n", "loop.rate", "50000", "[1, 20000]"},
      {"[telemetry]\nudp = \"localhost\"\n", "telemetry.udp", "\"localhost\"", "an IPv4 address and port"},
      {"[telemetry]\nudp_decimation = 0\n", "telemetry.udp_decimation", "0", "[1, 1000000]"},
      {"[trajectory]\nsource = \"stream\"\nudp = \"127.0.0.1:70000\"\n", "trajectory.udp", "\"127.0.0.1:70000\"",
       "an IPv4 address and port"},
      {"[loop]\nrate = \"fast\"\n", "loop.rate", "\"fast\"", "a number"},
      {"[loop]\npriority = 120\n", "loop.priority", "120", "[0, 99]"},
      {"[loop]\ncpu = -2\n", "loop.cpu", "-2", "[-1, 1023]"},
      {"[loop]\nread_timeout = 1.5\n", "loop.read_timeout", "1.5", "[0, 0.9]"},
      {"[loop]\nduration = -1.0\n", "loop.duration", "-1", "[0, 1e7]"},
      {"[loop]\nspeed = 1\n", "loop.speed", "1", "the keys of [loop]"},
      {"[bus]\ninterface = \"\"\n", "bus.interface", "\"\"", "1 to 15 characters"},
      {"[bus]\nhost_id = 4096\n", "bus.host_id", "4096", "[0, 2047]"},
      {"[bus]\nbitrate = 2e6\n", "bus.bitrate", "2e+06", "[10000, 1e6] [bit/s]"},
      {"[bus]\nmax_load = 0.0\n", "bus.max_load", "0", "(0, 1]"},
      {"[bus]\nmax_load = 1.5\n", "bus.max_load", "1.5", "(0, 1]"},
      {"[safety]\nstale_ticks = 0\n", "safety.stale_ticks", "0", "[1, 1000]"},
      {"[safety]\non_safe_stop = \"retry\"\n", "safety.on_safe_stop", "\"retry\"", "\"exit\", \"hold\""},
      {"[safety]\noverrun_window = 0.0\n", "safety.overrun_window", "0", "(0, 3600]"},
      {"[safety]\nenable_timeout = 20.0\n", "safety.enable_timeout", "20", "(0, 10]"},
      {"[telemetry]\ndecimation = 0\n", "telemetry.decimation", "0", "[1, 1000000]"},
      {"[weights]\ninit_bound = -1.0\n", "weights.init_bound", "-1", "a number in [0, 1e6]"},
      {std::string(9, ' ') + "[[joints]]\n[[joints]]\n[[joints]]\n[[joints]]\n[[joints]]\n[[joints]]\n[[joints]]\n[[joints]]\n[[joints]]\n",
       "joints", "9 [[joints]] tables", "1 to 8 [[joints]] tables"},
      {"[[joints]]\nname = \"a\"\n", "plant", "two-link arm of 2 joints", "plant.links = 1"},
      {std::string(kTwoJoints) + "torque_max = 0.0\n", "joints[1].torque_max", "0", "a number in (0, 1e6] [N m]"},
      {std::string(kTwoJoints) + "velocity_max = inf\n", "joints[1].velocity_max", "inf", "a number in (0, 10000] [rad/s]"},
      {std::string(kTwoJoints) + "sign = 2.0\n", "joints[1].sign", "2", "1 or -1"},
      {std::string(kTwoJoints) + "gear_ratio = -9.0\n", "joints[1].gear_ratio", "-9", "a number in [0.001, 10000]"},
      {std::string(kTwoJoints) + "position_max = -4.0\n", "joints[1].position_max", "-4", "> position_min"},
      {std::string(kTwoJoints) + "protocol = \"canopen\"\n", "joints[1].protocol", "\"canopen\"", "\"mit\""},
      {std::string(kTwoJoints) + "limits = \"AK99\"\n", "joints[1].limits", "\"AK99\"", "AK80-9"},
      {"[[joints]]\nname = \"a\"\n[[joints]]\nname = \"a\"\n", "joints[1].name", "\"a\"", "no other joint"},
      {"[[joints]]\nname = \"a\"\n[[joints]]\nname = \"upper arm\"\n", "joints[1].name", "\"upper arm\"",
       "1 to 31 letters, digits"},
      {"[[joints]]\nname = \"a\"\n[[joints]]\nname = \"\"\n", "joints[1].name", "\"\"", "1 to 31 letters"},
      {"[[joints]]\nname = \"a\"\n[[joints]]\nname = \"" + std::string(32, 'x') + "\"\n", "joints[1].name",
       "\"" + std::string(32, 'x') + "\"", "1 to 31"},
      {std::string(kTwoJoints) + "[joints.ranges]\nt_min = 5.0\nt_max = 1.0\n", "joints[1].ranges", "custom", "t_min"},
      {"[bus]\ninterface = \"vcan0\"\n[[joints]]\nname = \"a\"\nmotor_id = 1\n[[joints]]\nname = \"b\"\nmotor_id = 1\n",
       "joints", "motor ids and mapping", "1"},
      {"[motors]\nx = 1\n", "motors", "a table", "[loop]"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const fw::ConfigError e = refused(c.text);
    EXPECT_EQ(e.file(), "bad.toml");
    EXPECT_EQ(e.key(), c.key);
    EXPECT_EQ(e.value(), c.value);
    EXPECT_NE(e.allowed().find(c.allowed_part), std::string::npos) << e.allowed();
    EXPECT_NE(std::string(e.what()).find(c.key), std::string::npos) << e.what();
  }
}

// Finite but absurd values (and NaN) are refused before the run, each with its key and range.
TEST(FwConfig, HugeAndNonFiniteValuesNameKeyValueAndRange) {
  struct Case {
    std::string text, key, value, allowed;
  };
  const Case cases[] = {
      {"[loop]\nrate = nan\n", "loop.rate", "nan", "a number in [1, 20000] [Hz]"},
      {"[loop]\nduration = 1e308\n", "loop.duration", "1e+308", "a number in [0, 1e7] [s] (0 = until SIGINT/SIGTERM)"},
      {"[weights]\ninit_bound = 1e308\n", "weights.init_bound", "1e+308", "a number in [0, 1e6]"},
      {std::string(kTwoJoints) + "zero_offset = 1e308\n", "joints[1].zero_offset", "1e+308",
       "a number in [-10000, 10000] [rad]"},
      {std::string(kTwoJoints) + "gear_ratio = 1e-9\n", "joints[1].gear_ratio", "1e-09", "a number in [0.001, 10000]"},
      {std::string(kTwoJoints) + "torque_max = 1e308\n", "joints[1].torque_max", "1e+308", "a number in (0, 1e6] [N m]"},
      {std::string(kTwoJoints) + "position_min = -1e5\n", "joints[1].position_min", "-1e+05",
       "a number in [-10000, 10000] [rad]"},
      {std::string(kTwoJoints) + "position_max = 2e4\n", "joints[1].position_max", "20000",
       "a number > position_min = -3.2 and <= 1e4 [rad]"},
      {std::string(kTwoJoints) + "[joints.ranges]\np_min = -1e308\np_max = 1e308\n", "joints[1].ranges", "custom",
       "p_min = -1e+308, p_max = 1e+308: allowed -10000 <= p_min < p_max <= 10000 [rad]"},
      {"[simulation]\nsnr_db = -1000\n", "simulation.snr_db", "-1000", "a number in [0, 200] [dB]"},
      {"[simulation]\nqdd_average_window = 1e308\n", "simulation.qdd_average_window", "1e+308",
       "a number in (0, 10] [s]"},
      {"[simulation]\nq0 = [1e308, 0.0]\n", "simulation.q0", "1e+308", "a number in [-10000, 10000] [rad]"},
      {"[simulation]\nqd0 = [0.0, -2e4]\n", "simulation.qd0", "-20000", "a number in [-10000, 10000] [rad/s]"},
      {"[plant]\np1 = 1e308\n", "plant.p1", "1e+308", "a number in (0, 10000] [kg m^2]"},
      {"[plant]\ng2 = -1e308\n", "plant.g2", "-1e+308", "a number in [-10000, 10000] [N m]"},
      {"[gains]\nk1 = 1e308\n", "gains.k1", "1e+308", "a number in (0, 1e6]"},
      {"[gains]\ngamma1 = 1e7\n", "gains.gamma1", "1e+07", "a number in [0, 1e6]"},
      {"[projection]\ntheta_bar_M = 1e308\n", "projection.theta_bar_M", "1e+308", "a number in (0, 1e6]"},
      {"[options]\nsign_epsilon = 1e308\n", "options.sign_epsilon", "1e+308", "a number in (0, 1e3]"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const fw::ConfigError e = refused(c.text);
    EXPECT_EQ(e.key(), c.key);
    EXPECT_EQ(e.value(), c.value);
    EXPECT_EQ(e.allowed(), c.allowed);
    EXPECT_EQ(std::string(e.what()), "bad.toml: " + c.key + " = " + c.value + "; allowed: " + c.allowed);
  }
  // The bounds themselves are allowed.
  EXPECT_NO_THROW((void)fw::parse_fw_config(
      "[gains]\nk1 = 1e6\n[simulation]\nsnr_db = 200\nqdd_average_window = 10\n[weights]\ninit_bound = 0\n", "ok.toml"));
}

namespace {

// Two MIT joints on a CAN bus; `j0` and `j1` are the joints' further keys.
std::string can_joints(const std::string& j0, const std::string& j1 = "torque_max = 18.0\n") {
  return "[bus]\ninterface = \"vcan0\"\n[[joints]]\nname = \"shoulder\"\nmotor_id = 1\n" + j0 +
         "[[joints]]\nname = \"elbow\"\nmotor_id = 2\n" + j1;
}

void expect_refused(const std::string& text, const std::string& key, const std::string& value,
                    std::initializer_list<const char*> allowed_parts) {
  SCOPED_TRACE(text);
  const fw::ConfigError e = refused(text);
  EXPECT_EQ(e.key(), key);
  EXPECT_EQ(e.value(), value);
  for (const char* p : allowed_parts) EXPECT_NE(e.allowed().find(p), std::string::npos) << "'" << p << "' not in " << e.what();
}

}  // namespace

// An AK80-9 reads p in [-12.5, 12.5] rad at the motor: behind a 9:1 gear the joint reading saturates
// at 12.5 / 9 = 1.38889 rad, so position_max = 3.2 could never trip (a motor at 30 rad reads 1.3889).
TEST(JointLimits, PositionLimitBeyondTheSaturatedReadingIsRefused) {
  const std::string gear9 = "gear_ratio = 9.0\ntorque_max = 18.0\nvelocity_max = 5.0\n";
  expect_refused(can_joints(gear9 + "position_min = -1.0\nposition_max = 3.2\n"), "joints[0].position_max", "3.2",
                 {"strictly inside", "joint \"shoulder\" (AK80-9)", "(-1.38889, 1.38889) rad",
                  "motor range [-12.5, 12.5] rad through gear_ratio 9, sign 1, zero_offset 0 rad", "saturated"});
  expect_refused(can_joints(gear9 + "position_min = -3.2\nposition_max = 1.0\n"), "joints[0].position_min", "-3.2",
                 {"(-1.38889, 1.38889) rad"});
  const fw::FwConfig ok = fw::parse_fw_config(can_joints(gear9 + "position_min = -1.38\nposition_max = 1.38\n"), "ok.toml");
  EXPECT_EQ(ok.joints[0].position_max, 1.38);
  // Exactly at the end of the range is a saturated reading too: refused.
  expect_refused(can_joints("torque_max = 18.0\nposition_max = 12.5\n"), "joints[0].position_max", "12.5",
                 {"(-12.5, 12.5) rad"});
  EXPECT_NO_THROW((void)fw::parse_fw_config(can_joints("torque_max = 18.0\nposition_max = 12.49\n"), "ok.toml"));
}

// sign -1 and zero_offset 2 rad: joint = -(motor - 2) / 9 maps [-12.5, 12.5] to [-1.16667, 1.61111].
TEST(JointLimits, SignAndZeroOffsetMoveTheMeasurableRange) {
  const std::string mapped = "sign = -1.0\ngear_ratio = 9.0\nzero_offset = 2.0\ntorque_max = 18.0\nvelocity_max = 5.0\n";
  expect_refused(can_joints("torque_max = 18.0\n", mapped + "position_min = -1.2\nposition_max = 1.0\n"),
                 "joints[1].position_min", "-1.2",
                 {"joint \"elbow\"", "(-1.16667, 1.61111) rad", "gear_ratio 9, sign -1, zero_offset 2 rad"});
  expect_refused(can_joints("torque_max = 18.0\n", mapped + "position_min = -1.0\nposition_max = 1.7\n"),
                 "joints[1].position_max", "1.7", {"(-1.16667, 1.61111) rad"});
  const fw::FwConfig c =
      fw::parse_fw_config(can_joints("torque_max = 18.0\n", mapped + "position_min = -1.1\nposition_max = 1.6\n"), "ok.toml");
  const fw::JointInterval p = fw::measurable_position(c.joints[1]);
  EXPECT_DOUBLE_EQ(p.lo, -10.5 / 9.0);
  EXPECT_DOUBLE_EQ(p.hi, 14.5 / 9.0);
  const fw::JointInterval v = fw::measurable_velocity(c.joints[1]);
  EXPECT_DOUBLE_EQ(v.lo, -50.0 / 9.0);
  EXPECT_DOUBLE_EQ(v.hi, 50.0 / 9.0);
}

// v in [-50, 50] rad/s at the motor: 5.55556 rad/s at the joint behind 9:1.
TEST(JointLimits, VelocityLimitBeyondTheSaturatedReadingIsRefused) {
  const std::string gear9 = "gear_ratio = 9.0\ntorque_max = 18.0\nposition_min = -1.0\nposition_max = 1.0\n";
  expect_refused(can_joints(gear9 + "velocity_max = 20.0\n"), "joints[0].velocity_max", "20",
                 {"below the speed", "in both directions: 5.55556 rad/s", "motor range [-50, 50] rad/s",
                  "gear_ratio 9, sign 1"});
  EXPECT_NO_THROW((void)fw::parse_fw_config(can_joints(gear9 + "velocity_max = 5.5\n"), "ok.toml"));
  // An asymmetric range: the slower direction decides (min(30, 50) / 1 = 30).
  expect_refused(can_joints("torque_max = 18.0\nvelocity_max = 30.0\n[joints.ranges]\np_min = -12.5\np_max = 12.5\n"
                            "v_min = -30.0\nv_max = 50.0\nt_min = -18.0\nt_max = 18.0\nkp_min = 0.0\nkp_max = 500.0\n"
                            "kd_min = 0.0\nkd_max = 5.0\n"),
                 "joints[0].velocity_max", "30", {"in both directions: 30 rad/s", "joint \"shoulder\" can"});
}

// t in [-18, 18] N m at the motor: at most 18 N m at the joint with gear 1, 162 N m behind 9:1;
// beyond it the driver clamps the command silently.
TEST(JointLimits, TorqueLimitBeyondWhatTheDriveCanBeCommandedIsRefused) {
  expect_refused(can_joints("torque_max = 80.0\n"), "joints[0].torque_max", "80",
                 {"at most", "in both directions: 18 N m", "motor range [-18, 18] N m times gear_ratio 1", "clamped"});
  const std::string gear9 = "gear_ratio = 9.0\nvelocity_max = 5.0\nposition_min = -1.0\nposition_max = 1.0\n";
  expect_refused(can_joints(gear9 + "torque_max = 163.0\n"), "joints[0].torque_max", "163", {"162 N m"});
  const fw::FwConfig c = fw::parse_fw_config(can_joints(gear9 + "torque_max = 162.0\n"), "ok.toml");
  EXPECT_DOUBLE_EQ(fw::commandable_torque(c.joints[0]), 162.0);
  // The driver's own limit is then exactly the drive's range: nothing is clamped below torque_max.
  EXPECT_DOUBLE_EQ(fw::can_arm_config(c).joints[0].mapping.torque_max, 18.0);
  // An AK70-10 gives 25 N m.
  EXPECT_NO_THROW((void)fw::parse_fw_config(can_joints("limits = \"AK70-10\"\ntorque_max = 25.0\n"), "ok.toml"));
  expect_refused(can_joints("limits = \"AK70-10\"\ntorque_max = 25.5\n"), "joints[0].torque_max", "25.5",
                 {"(AK70-10)", "25 N m"});
}

// ODrive axes report and take floats (no fixed range), and the in-process plant has no drive: the
// limits are not checked against an MIT range there. The check also runs after --bus overrides.
TEST(JointLimits, OnlyMitJointsOnACanBusAreChecked) {
  const std::string odrive = "protocol = \"odrive\"\ngear_ratio = 9.0\ntorque_max = 500.0\nposition_max = 3.2\n";
  EXPECT_NO_THROW((void)fw::parse_fw_config(can_joints(odrive, odrive), "ok.toml"));
  fw::FwConfig sim = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-sim.toml");
  EXPECT_EQ(sim.joints[0].torque_max, 80.0);  // AK80-9 ranges, but no drive behind the sim bus
  sim.bus.interface = "vcan0";
  try {
    fw::validate(sim, "fw-sim.toml with the command line");
    ADD_FAILURE() << "accepted torque_max 80 on AK80-9 drives";
  } catch (const fw::ConfigError& e) {
    EXPECT_EQ(e.key(), "joints[0].torque_max");
    EXPECT_EQ(e.value(), "80");
  }
}

// Every shipped configuration for CAN drives keeps its limits inside what its drives measure.
TEST(JointLimits, ShippedConfigurationsAreInsideTheirDrivesRange) {
  const std::string data = SSLBPINN_TEST_DATA_DIR;
  for (const std::string& file : {std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-vcan-mit.toml",
                                 std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-can-odrive.toml",
                                 data + "/../hil/config/fw-hil-mit.toml", data + "/../hil/config/fw-hil-odrive.toml"}) {
    SCOPED_TRACE(file);
    EXPECT_NO_THROW((void)fw::load_fw_config(file));
  }
}

// Each bus's worst-case load (hal/bus_load.hpp) is checked before anything moves: two MIT drives
// cost 500 bits a tick, half of 1 Mbit/s at 1 kHz; two ODrive axes 462.7.
TEST(FwConfig, ABusLoadAboveMaxLoadIsRefusedWithTheLoadAndTheFramesPerTick) {
  const std::string mit = "[bus]\ninterface = \"vcan0\"\n[[joints]]\nname = \"a\"\nmotor_id = 1\n"
                          "torque_max = 17.0\nvelocity_max = 40.0\n"
                          "[[joints]]\nname = \"b\"\nmotor_id = 2\ntorque_max = 17.0\nvelocity_max = 40.0\n";
  const fw::FwConfig ok = fw::parse_fw_config(mit, "ok.toml");
  const std::vector<fw::BusLoad> loads = fw::bus_loads(ok);
  ASSERT_EQ(loads.size(), 1u);
  EXPECT_EQ(loads[0].interface, "vcan0");
  EXPECT_EQ(loads[0].drives, 2u);
  EXPECT_EQ(loads[0].frames_per_tick, 4.0);
  EXPECT_EQ(loads[0].bits_per_tick, 500.0);
  EXPECT_DOUBLE_EQ(loads[0].load, 0.5);
  EXPECT_EQ(fw::describe(loads[0], ok), "2 drives, 4 frames (500 bits) per tick at 1000 Hz on 1000 kbit/s, worst case");

  // 1.5 kHz: 75 %, under the default 80 %; at max_load 0.7 it is refused.
  EXPECT_NO_THROW((void)fw::parse_fw_config("[loop]\nrate = 1500.0\n" + mit, "ok.toml"));
  const std::string tight = "[loop]\nrate = 1500.0\n" + std::string(mit).insert(std::string("[bus]\n").size(),
                                                                                 "max_load = 0.7\n");
  fw::ConfigError e = refused(tight);
  EXPECT_EQ(e.key(), "load of bus vcan0");
  EXPECT_EQ(e.value(), "75 % (2 drives, 4 frames (500 bits) per tick at 1500 Hz on 1000 kbit/s, worst case)");
  EXPECT_NE(e.allowed().find("bus.max_load = 70 %"), std::string::npos) << e.allowed();
  // 250 kbit/s at 1 kHz: 200 %.
  e = refused(std::string(mit).insert(std::string("[bus]\n").size(), "bitrate = 250e3\n"));
  EXPECT_EQ(e.value(), "200 % (2 drives, 4 frames (500 bits) per tick at 1000 Hz on 250 kbit/s, worst case)");

  // The in-process plant has no bus to fill.
  fw::FwConfig sim = ok;
  sim.bus.interface = "sim";
  sim.loop.rate = 5000.0;
  EXPECT_NO_THROW(fw::validate(sim, "sim"));
  // ... but the same joints on vcan0 at 5 kHz are refused after the command line moved them there.
  sim.bus.interface = "vcan0";
  try {
    fw::validate(sim, "ok.toml with the command line");
    ADD_FAILURE() << "accepted 250 % on vcan0";
  } catch (const fw::ConfigError& err) {
    EXPECT_EQ(err.key(), "load of bus vcan0");
    EXPECT_EQ(err.value().substr(0, 6), "250 % ");
  }

  const std::string odrive = "[bus]\ninterface = \"can0\"\n[[joints]]\nname = \"a\"\nprotocol = \"odrive\"\nmotor_id = 1\n"
                             "[[joints]]\nname = \"b\"\nprotocol = \"odrive\"\nmotor_id = 2\n";
  const fw::FwConfig od = fw::parse_fw_config(odrive, "od.toml");
  EXPECT_NEAR(fw::bus_loads(od)[0].load, 0.4627, 1e-12);
  EXPECT_EQ(fw::describe(fw::bus_loads(od)[0], od), "2 drives, 4.02 frames (463 bits) per tick at 1000 Hz on 1000 kbit/s, worst case");
}

namespace {
// Seven MIT joints at 1 kHz; `bus_of(j)` puts joint j on a bus ("" = [bus] interface).
std::string seven_mit(const std::function<std::string(int)>& bus_of) {
  std::string t = "[bus]\ninterface = \"can0\"\n[buses.can1]\nbitrate = 1e6\n[buses.can2]\nbitrate = 1e6\n";
  for (int j = 0; j < 7; ++j) {
    t += "[[joints]]\nname = \"j" + std::to_string(j) + "\"\nmotor_id = " + std::to_string(j + 1) +
         "\ntorque_max = 17.0\nvelocity_max = 40.0\n";
    if (!bus_of(j).empty()) t += "bus = \"" + bus_of(j) + "\"\n";
  }
  return t;
}
}  // namespace

// 7 MIT drives: 1750 bits a tick on one 1 Mbit/s bus at 1 kHz is 175 %, refused before anything
// moves; 3 + 2 + 2 over three buses is 75 %, 50 % and 50 %, each under the limit.
TEST(FwConfig, SevenMitJointsOverloadOneBusAndFitOnThree) {
  std::string one = seven_mit([](int) { return std::string(); });
  one.replace(one.find("[buses.can1]"), one.find("[[joints]]") - one.find("[buses.can1]"), "");
  const fw::ConfigError e = refused(one);
  EXPECT_EQ(e.key(), "load of bus can0");
  EXPECT_EQ(e.value(), "175 % (7 drives, 14 frames (1750 bits) per tick at 1000 Hz on 1000 kbit/s, worst case)");

  const std::string three = seven_mit([](int j) { return j < 3 ? std::string() : j < 5 ? "can1" : "can2"; });
  const fw::FwConfig c = fw::read_fw_config(three, "three.toml");
  const std::vector<fw::BusLoad> loads = fw::bus_loads(c);
  ASSERT_EQ(loads.size(), 3u);
  EXPECT_EQ(loads[0].interface, "can0");
  EXPECT_DOUBLE_EQ(loads[0].load, 0.75);
  EXPECT_EQ(loads[1].interface, "can1");
  EXPECT_EQ(loads[1].drives, 2u);
  EXPECT_DOUBLE_EQ(loads[1].load, 0.5);
  EXPECT_DOUBLE_EQ(loads[2].load, 0.5);
  const std::vector<fw::ArmBus> buses = fw::arm_buses(c);
  EXPECT_EQ(buses[2].joints, (std::vector<std::size_t>{5, 6}));
  EXPECT_NO_THROW(fw::validate(c, "three.toml"));
  const sslbpinn::hal::CanArmConfig arm = fw::can_arm_config(c);
  EXPECT_EQ(arm.bus_count, 3u);
  EXPECT_EQ(arm.joints[4].bus, 1u);
  EXPECT_EQ(arm.joints[6].bus, 2u);
  EXPECT_STREQ(arm.buses[2].name.data(), "can2");
  // A [buses.X] no joint is on is a mistake, not a default.
  const fw::ConfigError unused = refused(seven_mit([](int j) { return j < 4 ? std::string() : "can1"; }));
  EXPECT_EQ(unused.key(), "buses.can2");
}
