// sslbpinn-fw configuration: the example files parse, every kind of bad value is refused with key, value and range.
#include "sslbpinn/firmware/fw_config.hpp"

#include <gtest/gtest.h>

#include <string>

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
  const sslbpinn::hal::MotorDriverConfig m = fw::motor_driver_config(od);
  EXPECT_DOUBLE_EQ(m.joints[0].torque_limit, 15.0 / 9.0);
}

TEST(FwConfig, ControllerTablesUseTheSimParser) {
  const fw::FwConfig c = fw::parse_fw_config("[gains]\nk1 = 20.0\n[plant]\np1 = 4.0\n", "x.toml");
  EXPECT_EQ(c.runtime.controller.gains.k1, 20.0);
  EXPECT_EQ(c.runtime.plant.p1, 4.0);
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
  EXPECT_EQ(c.runtime.controller.gains.xi[0], 0.01);
  EXPECT_EQ(c.runtime.controller.gains.xi[1], 3.0);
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
      {"[loop]\nrate = \"fast\"\n", "loop.rate", "\"fast\"", "a number"},
      {"[loop]\npriority = 120\n", "loop.priority", "120", "[0, 99]"},
      {"[loop]\ncpu = -2\n", "loop.cpu", "-2", "[-1, 1023]"},
      {"[loop]\nread_timeout = 1.5\n", "loop.read_timeout", "1.5", "[0, 0.9]"},
      {"[loop]\nduration = -1.0\n", "loop.duration", "-1", "[0, 1e7]"},
      {"[loop]\nspeed = 1\n", "loop.speed", "1", "the keys of [loop]"},
      {"[bus]\ninterface = \"\"\n", "bus.interface", "\"\"", "1 to 15 characters"},
      {"[bus]\nhost_id = 4096\n", "bus.host_id", "4096", "[0, 2047]"},
      {"[safety]\nstale_ticks = 0\n", "safety.stale_ticks", "0", "[1, 1000]"},
      {"[safety]\non_safe_stop = \"retry\"\n", "safety.on_safe_stop", "\"retry\"", "\"exit\", \"hold\""},
      {"[safety]\noverrun_window = 0.0\n", "safety.overrun_window", "0", "(0, 3600]"},
      {"[safety]\nenable_timeout = 20.0\n", "safety.enable_timeout", "20", "(0, 10]"},
      {"[telemetry]\ndecimation = 0\n", "telemetry.decimation", "0", "[1, 1000000]"},
      {"[weights]\ninit_bound = -1.0\n", "weights.init_bound", "-1", "a number in [0, 1e6]"},
      {"[[joints]]\nname = \"a\"\n", "joints", "1 [[joints]] tables", "exactly 2"},
      {std::string(kTwoJoints) + "torque_max = 0.0\n", "joints[1].torque_max", "0", "a number in (0, 1e6] [N m]"},
      {std::string(kTwoJoints) + "velocity_max = inf\n", "joints[1].velocity_max", "inf", "a number in (0, 10000] [rad/s]"},
      {std::string(kTwoJoints) + "sign = 2.0\n", "joints[1].sign", "2", "1 or -1"},
      {std::string(kTwoJoints) + "gear_ratio = -9.0\n", "joints[1].gear_ratio", "-9", "a number in [0.001, 10000]"},
      {std::string(kTwoJoints) + "position_max = -4.0\n", "joints[1].position_max", "-4", "> position_min"},
      {std::string(kTwoJoints) + "protocol = \"canopen\"\n", "joints[1].protocol", "\"canopen\"", "\"mit\""},
      {std::string(kTwoJoints) + "protocol = \"odrive\"\n", "joints[1].protocol", "odrive", "joints[0]"},
      {std::string(kTwoJoints) + "limits = \"AK99\"\n", "joints[1].limits", "\"AK99\"", "AK80-9"},
      {"[[joints]]\nname = \"a\"\n[[joints]]\nname = \"a\"\n", "joints[1].name", "\"a\"", "no other joint"},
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

