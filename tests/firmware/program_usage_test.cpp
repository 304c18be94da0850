// SPDX-License-Identifier: Apache-2.0
// sslbpinn-fw and sslbpinn-plant run as processes: every bad flag value, however it is bad (NaN,
// negative, a fraction for an integer, empty, out of range), stops before anything runs with exit
// code 2 and a message naming the flag, the value and the allowed range.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sslbpinn/firmware/weights_file.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace {

using sslbpinn::test::read_all;
using sslbpinn::test::TempDir;

struct Exit {
  int code = -1;
  std::string output;  // stdout and stderr
};

Exit run(const TempDir& dir, const std::string& program, const std::vector<std::string>& args) {
  std::vector<std::string> argv{program};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const std::string out = (dir / "output.txt").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  Exit r;
  if (posix_spawn(&pid, program.c_str(), &fa, nullptr, cargv.data(), environ) == 0) {
    int status = 0;
    if (waitpid(pid, &status, 0) == pid && WIFEXITED(status)) r.code = WEXITSTATUS(status);
  }
  posix_spawn_file_actions_destroy(&fa);
  r.output = read_all(out);
  return r;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

struct Case {
  std::vector<std::string> args;
  std::string line;  // the first line of the output
};

void expect_usage_errors(const std::string& program, const std::vector<Case>& cases) {
  TempDir dir;
  for (const Case& c : cases) {
    std::string all;
    for (const std::string& a : c.args) all += "'" + a + "' ";
    SCOPED_TRACE(program + " " + all);
    const Exit r = run(dir, program, c.args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_EQ(first_line(r.output), c.line);
  }
}

TEST(ProgramUsage, FwFlagsOutsideTheirRangeExitWithCodeTwo) {
  const std::string fw_sim_toml = std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-sim.toml";
  expect_usage_errors(
      SSLBPINN_FW_BIN,
      {
          {{"--duration", "nan"}, "--duration: nan; allowed: a number in [0, 1e7] [s] (0 = until SIGINT/SIGTERM)"},
          {{"--duration", "-1"}, "--duration: -1; allowed: a number in [0, 1e7] [s] (0 = until SIGINT/SIGTERM)"},
          {{"--duration", "1e8"}, "--duration: 1e8; allowed: a number in [0, 1e7] [s] (0 = until SIGINT/SIGTERM)"},
          {{"--duration", "ten"}, "--duration: ten; allowed: a number in [0, 1e7] [s] (0 = until SIGINT/SIGTERM)"},
          {{"--rate", "-1"}, "--rate: -1; allowed: a number in [1, 20000] [Hz]"},
          {{"--rate", "nan"}, "--rate: nan; allowed: a number in [1, 20000] [Hz]"},
          {{"--rate", "inf"}, "--rate: inf; allowed: a number in [1, 20000] [Hz]"},
          {{"--bus", ""},
           "sslbpinn-fw: command line: --bus = \"\"; allowed: sim or can:IFACE with IFACE 1 to 15 characters "
           "(can:vcan0, can:can0)"},
          {{"--bus", "can:"},
           "sslbpinn-fw: command line: --bus = \"can:\"; allowed: sim or can:IFACE with IFACE 1 to 15 characters "
           "(can:vcan0, can:can0)"},
          {{"--bus", "can:an_interface_name_too_long"},
           "sslbpinn-fw: command line: bus.interface = \"an_interface_name_too_long\"; allowed: \"sim\" or a SocketCAN "
           "interface name of 1 to 15 characters"},
          {{"--csv", ""}, "--csv: \"\"; allowed: a file path"},
          {{"--weights-in", ""}, "--weights-in: \"\"; allowed: a file path"},
          {{"--config", ""}, "--config: \"\"; allowed: a file path"},
          {{"--frobnicate"}, "The following argument was not expected: --frobnicate"},
          // The default AK80-9 joints take 18 N m; torque_max 80 would be clamped silently.
          {{"--config", fw_sim_toml, "--bus", "can:vcan0"},
           "sslbpinn-fw: " + fw_sim_toml +
               " with the command line: joints[0].torque_max = 80; allowed: at most the torque the drive of joint "
               "\"shoulder\" (AK80-9) can be commanded in both directions: 18 N m (motor range [-18, 18] N m times "
               "gear_ratio 1; beyond it commands are clamped)"},
      });
}

TEST(ProgramUsage, FwRefusesInitialWeightsOutsideTheProjectionBall) {
  TempDir dir;
  sslbpinn::firmware::WeightSet w{std::vector<double>(165, 0.1), std::vector<double>(179, 4.0),
                                  std::vector<double>(149, 0.1), {}};  // |theta_C| = 4 sqrt(179) = 53.5
  const std::string file = (dir / "w.toml").string();
  sslbpinn::firmware::write_weights(file, w);
  Exit r = run(dir, SSLBPINN_FW_BIN, {"--weights-in", file, "--duration", "0.01", "--no-rt", "--quiet"});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(first_line(r.output), "sslbpinn-fw: " + file +
                                      ": weights.C = |theta_C| = 53.51635264103861 (norm of 179 values); allowed: "
                                      "|theta_C| <= projection.theta_bar_C = 50, the ball the controller's "
                                      "projection keeps the weights in");
  // The U(-b, b) draw is checked too: b = 10 gives |theta_M| of about 74.
  const std::string cfg = dir.write("c.toml", "[weights]\ninit_bound = 10.0\n").string();
  r = run(dir, SSLBPINN_FW_BIN, {"--config", cfg, "--duration", "0.01", "--no-rt", "--quiet"});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("weights drawn U(-b, b) with weights.init_bound = b = 10, seed 0: weights.M = |theta_M| = "),
            std::string::npos)
      << r.output;
}

// Valid values still run: 0.05 s on the in-process plant, stopped by --duration (exit code 0).
TEST(ProgramUsage, FwValidFlagsRun) {
  TempDir dir;
  const Exit r = run(dir, SSLBPINN_FW_BIN, {"--duration", "0.05", "--rate", "1000", "--bus", "sim", "--no-rt", "--quiet"});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("sslbpinn-fw: bus sim, 1000 Hz, duration 0.050000 s"), std::string::npos) << r.output;
}

TEST(ProgramUsage, PlantFlagsOutsideTheirRangeExitWithCodeTwo) {
  const auto with_bus = [](std::vector<std::string> args) {
    args.insert(args.begin(), {"--bus", "can:sslbpinn_nx"});
    return args;
  };
  expect_usage_errors(
      SSLBPINN_PLANT_BIN,
      {
          {{}, "--bus is required"},
          {{"--bus", ""}, "sslbpinn-plant: --bus '': allowed: can:IFACE with IFACE 1 to 15 characters (e.g. can:vcan0)"},
          {{"--bus", "vcan0"},
           "sslbpinn-plant: --bus 'vcan0': allowed: can:IFACE with IFACE 1 to 15 characters (e.g. can:vcan0)"},
          {with_bus({"--t-max", "0"}), "--t-max: 0; allowed: a number in (0, 10000] [N m]"},
          {with_bus({"--t-max", "-5"}), "--t-max: -5; allowed: a number in (0, 10000] [N m]"},
          {with_bus({"--t-max", "nan"}), "--t-max: nan; allowed: a number in (0, 10000] [N m]"},
          {with_bus({"--t-max", "1e308"}), "--t-max: 1e308; allowed: a number in (0, 10000] [N m]"},
          {with_bus({"--t-max", "abc"}), "--t-max: abc; allowed: a number in (0, 10000] [N m]"},
          {with_bus({"--motor-ids", "1.9,2"}), "--motor-ids: 1.9; allowed: an integer in [0, 255]"},
          {with_bus({"--motor-ids=-1,2"}), "--motor-ids: -1; allowed: an integer in [0, 255]"},
          {with_bus({"--motor-ids", "1,256"}), "--motor-ids: 256; allowed: an integer in [0, 255]"},
          {with_bus({"--motor-ids", "1"}), "--motor-ids: At least 2 required but received 1"},
          {with_bus({"--motor-ids", "1,1"}), "sslbpinn-plant: motor ids 1,1: the two joints need different ids"},
          {with_bus({"--motor-ids", "0,1"}), "sslbpinn-plant: motor id 0 of joint 0: allowed 1..255 and != host id 0"},
          {with_bus({"--protocol", "odrive", "--motor-ids", "1,64"}),
           "sslbpinn-plant: node id 64 of joint 1: allowed 0..63"},
          {with_bus({"--host-id=-1"}), "--host-id: -1; allowed: an integer in [0, 2047]"},
          {with_bus({"--host-id", "2048"}), "--host-id: 2048; allowed: an integer in [0, 2047]"},
          {with_bus({"--q0", "0.4"}), "--q0: At least 2 required but received 1"},
          {with_bus({"--q0", "0.4,nan"}), "--q0: nan; allowed: a number in [-10000, 10000] [rad]"},
          {with_bus({"--rate", "0"}),
           "--rate: 0; allowed: a number in [1, 10000] [Hz] (a whole number of nanoseconds per period)"},
          {with_bus({"--rate", "3000"}), "sslbpinn-plant: rate 3000 Hz: the period must be a whole number of nanoseconds"},
          {with_bus({"--duration=-1"}), "--duration: -1; allowed: a number in [0, 1e7] [s] (0 = until SIGINT/SIGTERM)"},
          {with_bus({"--snr-db=-1000"}), "--snr-db: -1000; allowed: a number in [0, 200] [dB]"},
          {with_bus({"--seed=-1"}), "--seed: -1; allowed: an integer in [0, 18446744073709551615]"},
          {with_bus({"--seed", "1.5"}), "--seed: 1.5; allowed: an integer in [0, 18446744073709551615]"},
          {with_bus({"--drop-every", "1e9"}), "--drop-every: 1e9; allowed: an integer in [0, 1000000] (0 = none)"},
          {with_bus({"--delay-us", "2000000"}),
           "--delay-us: 2000000; allowed: an integer in [0, 1000000] (microseconds)"},
          {with_bus({"--delay-from-s", "inf"}), "--delay-from-s: inf; allowed: a number in [0, 1e7] [s]"},
          {with_bus({"--stop-after-s", "nan"}),
           "--stop-after-s: nan; allowed: a number in [0, 1e7] [s] (omit for never)"},
          {with_bus({"--error-frame-at-s=-2"}),
           "--error-frame-at-s: -2; allowed: a number in [0, 1e7] [s] (omit for never)"},
          {with_bus({"--watchdog-ms", "25.5"}), "--watchdog-ms: 25.5; allowed: an integer in [0, 60000] (0 = off)"},
          {with_bus({"--summary", ""}), "--summary: \"\"; allowed: a file path"},
          {with_bus({"--limits", "ak99"}), "--limits: ak99 not in {ak80-9,ak70-10}"},
      });
}

// Valid values pass every check and get as far as opening the bus, which does not exist here.
TEST(ProgramUsage, PlantValidFlagsReachTheBus) {
  TempDir dir;
  const Exit r = run(dir, SSLBPINN_PLANT_BIN,
                    {"--bus", "can:sslbpinn_nx", "--motor-ids", "3,4", "--q0=-0.1,0.2", "--t-max", "60", "--rate",
                     "500", "--seed", "18446744073709551615", "--stop-after-s", "1.5", "--duration", "0"});
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_EQ(r.output.rfind("sslbpinn-plant: --bus can:sslbpinn_nx: ", 0), 0u) << r.output;
}

}  // namespace

// --check-config: every shipped configuration passes and prints its plan; a bad one fails with the
// message a start with --config gives, and neither writes an output nor opens the bus.
TEST(ProgramUsage, CheckConfigPrintsThePlanOfEveryShippedConfiguration) {
  TempDir dir;
  const std::string cfg_dir = SSLBPINN_FW_CONFIG_DIR;
  const std::string hil_dir = SSLBPINN_HIL_CONFIG_DIR;
  struct Shipped {
    std::string file, bus_line;
    std::string controller = "controller: sslbpinn, 2 joints; weights M 165, C 179, F 149, G off";
  };
  const Shipped shipped[] = {
      {cfg_dir + "/fw-sim.toml", "bus: sim (the in-process plant, no CAN; the joints' bus keys are not used)\nplant: two-link arm of 2 joints"},
      {cfg_dir + "/fw-vcan-mit.toml",
       "bus vcan0: load 50.0 % (limit 80 %): 2 drives, 4 frames (500 bits) per tick at 1000 Hz on 1000 kbit/s, "
       "worst case"},
      {cfg_dir + "/fw-can-odrive.toml",
       "bus can0: load 46.3 % (limit 80 %): 2 drives, 4.02 frames (463 bits) per tick at 1000 Hz on 1000 kbit/s, "
       "worst case"},
      {hil_dir + "/fw-hil-mit.toml", "bus vcan0: load 50.0 % (limit 80 %)"},
      {hil_dir + "/fw-hil-odrive.toml", "bus vcan0: load 46.3 % (limit 80 %)"},
      {hil_dir + "/fw-hil-3mit.toml",
       "bus vcan0: load 75.0 % (limit 80 %): 3 drives, 6 frames (750 bits) per tick at 1000 Hz on 1000 kbit/s, "
       "worst case",
       "controller: sslbpinn, 3 joints; weights M "},
      {hil_dir + "/fw-hil-4-two-buses.toml",
       "bus vcan0: load 50.0 % (limit 80 %): 2 drives, 4 frames (500 bits) per tick at 1000 Hz on 1000 kbit/s, "
       "worst case\nbus vcan1: load 48.1 % (limit 80 %): 2 drives, 4.01 frames (481 bits) per tick",
       "controller: sslbpinn, 4 joints; weights M "},
      {std::string(SSLBPINN_FW_BENCH_DIR) + "/fw-soak.toml", "bus: sim"},
  };
  for (const Shipped& s : shipped) {
    SCOPED_TRACE(s.file);
    const Exit r = run(dir, SSLBPINN_FW_BIN, {"--check-config", s.file});
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(first_line(r.output), "configuration: " + s.file);
    EXPECT_NE(r.output.find("\n" + s.bus_line), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(s.controller), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\njoints:\n"), std::string::npos) << r.output;
  }
  // The joints' lines: name, protocol, bus, motor id, sign, gear ratio, zero offset and limits.
  const Exit od = run(dir, SSLBPINN_FW_BIN, {"--check-config", cfg_dir + "/fw-can-odrive.toml"});
  EXPECT_NE(od.output.find("\n  shoulder     odrive   can0         0    +1        9          0         15"),
            std::string::npos) << od.output;
  EXPECT_NE(od.output.find("\n  elbow        odrive   can0         1    -1        9"), std::string::npos) << od.output;
  // Outputs are neither created nor locked.
  const std::string outputs = dir.write("outputs.toml", "[telemetry]\ncsv = \"" + (dir / "trace.csv").string() +
                                                          "\"\n[weights]\nsave = \"" + (dir / "w.toml").string() +
                                                          "\"\n").string();
  const Exit r = run(dir, SSLBPINN_FW_BIN, {"--check-config", outputs});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("telemetry: csv " + (dir / "trace.csv").string() + " every 1 ticks"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "trace.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "w.toml"));
}

// The trajectory in the plan: its source, duration, each joint's range and peaks, the approach
// limits and, with --from, the approach from that pose; a trajectory outside a joint's limits is
// refused by the check and by a start alike, before anything moves.
TEST(ProgramUsage, CheckConfigPrintsTheTrajectoryAndTheApproachFromAPose) {
  TempDir dir;
  const std::string odrive = std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-can-odrive.toml";
  const Exit r = run(dir, SSLBPINN_FW_BIN, {"--check-config", odrive, "--from", "0.4,-0.3"});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\ntrajectory: waypoints (4), 9 s, then holds its last pose\n"), std::string::npos) << r.output;
  // The shoulder goes 0 -> 0.5 -> -0.2 (passed at -0.1 rad/s, so it dips below) -> 0 in 3 s segments.
  EXPECT_NE(r.output.find("\n  shoulder           [-0.2376, 0.5]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("within shoulder 0.5 rad/s 1 rad/s^2, elbow 0.5 rad/s 1 rad/s^2"), std::string::npos)
      << r.output;
  // 0.4 rad at rest to rest within 1 rad/s^2: sqrt(10 * 0.4 / sqrt(3)) = 1.52 s.
  EXPECT_NE(r.output.find("\n  from --from: 1.52 s, 0.4 rad at most (shoulder)\n"), std::string::npos) << r.output;

  const Exit hold = run(dir, SSLBPINN_FW_BIN, {"--check-config", dir.write("hold.toml", "").string()});
  EXPECT_NE(hold.output.find("\ntrajectory: hold, no end"), std::string::npos) << hold.output;

  // --from needs one angle per joint, and --check-config.
  const Exit few = run(dir, SSLBPINN_FW_BIN, {"--check-config", odrive, "--from", "0.4"});
  EXPECT_EQ(few.code, 2);
  EXPECT_EQ(first_line(few.output), "sslbpinn-fw: command line: --from = 0.4 (1 values); allowed: 2 comma-separated "
                                    "angles [rad], one per joint");
  const Exit alone = run(dir, SSLBPINN_FW_BIN, {"--from", "0.4,0.3"});
  EXPECT_EQ(alone.code, 2);
  EXPECT_EQ(first_line(alone.output), "sslbpinn-fw: command line: --from = 0.4,0.3; allowed: only with --check-config");

  // A waypoint beyond a joint's position_max: refused, naming the waypoint, the joint and the value.
  const std::string far = dir.write("far.toml",
                                    "[[joints]]\nname = \"a\"\nposition_max = 1.0\n[[joints]]\nname = \"b\"\n"
                                    "[trajectory]\nsource = \"waypoints\"\n"
                                    "[[trajectory.waypoints]]\nt = 0.0\nq = [0.0, 0.0]\n"
                                    "[[trajectory.waypoints]]\nt = 2.0\nq = [1.5, 0.0]\n")
                              .string();
  const Exit check = run(dir, SSLBPINN_FW_BIN, {"--check-config", far, "--duration", "1"});
  EXPECT_EQ(check.code, 2) << check.output;
  EXPECT_NE(check.output.find("trajectory.waypoints"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("waypoint 2"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("joint a"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("1.5"), std::string::npos) << check.output;
  const Exit start = run(dir, SSLBPINN_FW_BIN, {"--config", far, "--no-rt", "--quiet", "--duration", "1"});
  EXPECT_EQ(start.code, 2) << start.output;
  EXPECT_EQ(first_line(start.output), first_line(check.output));
}

// --limp: the drives at zero torque, and each joint's reading printed a few times a second (with
// the motor-side value zero_offset is set from) until the duration ends.
TEST(ProgramUsage, LimpPrintsEachJointsPositionAFewTimesASecond) {
  TempDir dir;
  const std::string cfg = dir.write("limp.toml",
                                    "[[joints]]\nname = \"hip\"\nsign = -1.0\ngear_ratio = 2.0\nzero_offset = 0.5\n"
                                    "[[joints]]\nname = \"knee\"\n[simulation]\nq0 = [0.25, -0.1]\nnoise = false\n"
                                    "[safety]\noverrun_budget = 10000\n")
                              .string();
  const Exit r = run(dir, SSLBPINN_FW_BIN, {"--config", cfg, "--limp", "--no-rt", "--duration", "1.2"});
  EXPECT_EQ(r.code, 0) << r.output;
  std::size_t lines = 0;
  for (std::size_t at = r.output.find("limp: t "); at != std::string::npos; at = r.output.find("limp: t ", at + 1)) ++lines;
  EXPECT_GE(lines, 4u) << r.output;
  EXPECT_LE(lines, 7u) << r.output;
  // At rest at q0 with no torque: hip reads 0.25 rad, the motor 0.5 + (-1) 2 0.25 = 0.
  EXPECT_NE(r.output.find("| hip q +0.2500 rad qd +0.000 rad/s (motor +0.0000)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("| knee q -0.1000 rad qd +0.000 rad/s (motor -0.1000)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("weights saved"), std::string::npos);
}

TEST(ProgramUsage, CheckConfigRefusesWhatAStartRefusesWithTheSameMessage) {
  TempDir dir;
  const std::string overloaded = dir.write("busy.toml",
                                           "[loop]\nrate = 2000.0\n[bus]\ninterface = \"vcan9\"\n"
                                           "[[joints]]\nname = \"a\"\nmotor_id = 1\ntorque_max = 10.0\nvelocity_max = 40.0\n"
                                           "[[joints]]\nname = \"b\"\nmotor_id = 2\ntorque_max = 10.0\nvelocity_max = 40.0\n")
                                     .string();
  const Exit check = run(dir, SSLBPINN_FW_BIN, {"--check-config", overloaded, "--duration", "0.01"});
  EXPECT_EQ(check.code, 2) << check.output;
  EXPECT_EQ(first_line(check.output),
            "sslbpinn-fw: " + overloaded +
                " with the command line: load of bus vcan9 = 100 % (2 drives, 4 frames (500 bits) per tick at 2000 Hz "
                "on 1000 kbit/s, worst case); allowed: at most bus.max_load = 80 %: lower loop.rate, raise "
                "bus.bitrate or spread the joints over more buses");
  // A start gives the same line before it opens anything (vcan9 does not exist).
  const Exit start = run(dir, SSLBPINN_FW_BIN, {"--config", overloaded, "--duration", "0.01", "--no-rt", "--quiet"});
  EXPECT_EQ(start.code, 2) << start.output;
  EXPECT_EQ(first_line(start.output), first_line(check.output));
  // The command line's overrides count: at 1 kHz the same file passes.
  const Exit slower = run(dir, SSLBPINN_FW_BIN, {"--check-config", overloaded, "--rate", "1000"});
  EXPECT_EQ(slower.code, 0) << slower.output;
  // Weights outside the projection's ball are refused as at a start.
  const std::string big = dir.write("big.toml", "[weights]\ninit_bound = 10.0\n").string();
  const Exit w = run(dir, SSLBPINN_FW_BIN, {"--check-config", big});
  EXPECT_EQ(w.code, 2) << w.output;
  EXPECT_NE(w.output.find("weights drawn U(-b, b) with weights.init_bound = b = 10"), std::string::npos) << w.output;
  // --config and --check-config together are a usage error.
  const Exit both = run(dir, SSLBPINN_FW_BIN, {"--config", big, "--check-config", big});
  EXPECT_EQ(both.code, 2) << both.output;
}

// Seven MIT joints on one 1 Mbit/s bus at 1 kHz: 175 %, refused by the check and by a start alike;
// split 3 + 2 + 2 over three buses the plan prints each bus's load.
TEST(ProgramUsage, SevenMitJointsAreRefusedOnOneBusAndPlannedOnThree) {
  TempDir dir;
  const auto seven = [](bool split) {
    std::string t = "[bus]\ninterface = \"vcan7\"\n";
    if (split) t += "[buses.vcan8]\nbitrate = 1e6\n[buses.vcan9]\nbitrate = 1e6\n";
    for (int j = 0; j < 7; ++j) {
      t += "[[joints]]\nname = \"j" + std::to_string(j) + "\"\nmotor_id = " + std::to_string(j + 1) +
           "\ntorque_max = 10.0\nvelocity_max = 40.0\n";
      if (split && j >= 3) t += std::string("bus = \"") + (j < 5 ? "vcan8" : "vcan9") + "\"\n";
    }
    return t;
  };
  const std::string one = dir.write("one.toml", seven(false)).string();
  const std::string refusal = "sslbpinn-fw: " + one +
                              ": load of bus vcan7 = 175 % (7 drives, 14 frames (1750 bits) per tick at 1000 Hz on "
                              "1000 kbit/s, worst case); allowed: at most bus.max_load = 80 %: lower loop.rate, raise "
                              "bus.bitrate or spread the joints over more buses";
  const Exit check = run(dir, SSLBPINN_FW_BIN, {"--check-config", one});
  EXPECT_EQ(check.code, 2) << check.output;
  EXPECT_EQ(first_line(check.output), refusal);
  const Exit start = run(dir, SSLBPINN_FW_BIN, {"--config", one, "--no-rt", "--quiet"});
  EXPECT_EQ(start.code, 2) << start.output;
  EXPECT_EQ(first_line(start.output), refusal);

  const std::string three = dir.write("three.toml", seven(true)).string();
  const Exit plan = run(dir, SSLBPINN_FW_BIN, {"--check-config", three});
  EXPECT_EQ(plan.code, 0) << plan.output;
  for (const char* line : {"\nbus vcan7: load 75.0 % (limit 80 %): 3 drives", "\nbus vcan8: load 50.0 % (limit 80 %): 2 drives",
                           "\nbus vcan9: load 50.0 % (limit 80 %): 2 drives", "controller: sslbpinn, 7 joints;",
                           "\n  j6           mit      vcan9        7"})
    EXPECT_NE(plan.output.find(line), std::string::npos) << line << "\n" << plan.output;
}
