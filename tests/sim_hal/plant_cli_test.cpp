// SPDX-License-Identifier: Apache-2.0
// sslbpinn-plant run as a process with the flags for N joints, mixed protocols and several buses:
// a bad combination stops with exit code 2 and one line naming the flag, the value and what is
// allowed; a good one gets as far as opening the buses, which do not exist here (exit code 1).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace {

struct Exit {
  int code = -1;
  std::string output;  // stdout and stderr
};

Exit run(const std::vector<std::string>& args) {
  std::vector<std::string> argv{SSLBPINN_PLANT_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  int fds[2];
  Exit r;
  if (pipe(fds) != 0) return r;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  pid_t pid = 0;
  const bool spawned = posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) r.output.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  if (spawned && waitpid(pid, &status, 0) == pid && WIFEXITED(status)) r.code = WEXITSTATUS(status);
  return r;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

std::vector<std::string> on_buses(int buses, std::vector<std::string> args) {
  for (int b = buses - 1; b >= 0; --b) args.insert(args.begin(), {"--bus", "can:sslbpinn_nx" + std::to_string(b)});
  return args;
}

const std::string kTwoLinks = "2,0.5,0.25,0.05,1,0;1,0.4,0.2,0.02,0.5,0.1";
const std::string kThreeLinks = kTwoLinks + ";0.5,0.3,0.15,0.01,0.2,0";

TEST(PlantCli, BadJointBusAndModelFlagsExitWithCodeTwo) {
  struct Case {
    std::vector<std::string> args;
    std::string line;
  };
  const std::vector<Case> cases{
      {on_buses(1, {"--joint", "mit:0:1", "--joint", "mit:0:1"}),
       "sslbpinn-plant: motor id 1 of joints 0 and 1 on bus 0: allowed once per bus"},
      {on_buses(1, {"--joint", "mit:0:1", "--joint", "odrive:0:0"}),
       "sslbpinn-plant: motor id 1 of joint 0 (MIT) on bus 0: allowed outside 0..31, the CAN IDs of node 0 of joint 1 "
       "(ODrive)"},
      {on_buses(1, {"--joint", "mit:1:1", "--joint", "mit:0:2"}),
       "sslbpinn-plant: bus 1 of joint 0: allowed 0..0 (bus count 1)"},
      {on_buses(1, {"--joint", "can:0:1", "--joint", "mit:0:2"}),
       "sslbpinn-plant: --joint 'can:0:1': allowed: PROTOCOL:BUS:ID with PROTOCOL mit or odrive, BUS a --bus index "
       "from 0, ID the MIT motor id (1..255) or ODrive node id (0..63)"},
      {on_buses(1, {"--joint", "mit:0:1:2", "--joint", "mit:0:2"}),
       "sslbpinn-plant: --joint 'mit:0:1:2': allowed: PROTOCOL:BUS:ID with PROTOCOL mit or odrive, BUS a --bus index "
       "from 0, ID the MIT motor id (1..255) or ODrive node id (0..63)"},
      {on_buses(1, {"--joint", "odrive:0:64", "--joint", "mit:0:2"}),
       "sslbpinn-plant: node id 64 of joint 0: allowed 0..63"},
      {on_buses(1, {"--joint", "mit:0:1", "--protocol", "odrive"}), "--joint excludes --protocol"},
      {on_buses(1, {"--joint", "mit:0:1", "--motor-ids", "1,2"}), "--joint excludes --motor-ids"},
      {on_buses(1, {"--joint", "mit:0:1", "mit:0:2"}), "The following argument was not expected: mit:0:2"},
      {on_buses(1, {"--joint", "mit:0:1", "--joint", "mit:0:2", "--joint", "mit:0:3"}),
       "sslbpinn-plant: --joint: 3 joints; allowed: 2 for the two-link arm, 1..8 with --planar-links"},
      {on_buses(1, {"--joint", "mit:0:1", "--joint", "mit:0:2", "--joint", "mit:0:3", "--joint", "mit:0:4",
                    "--joint", "mit:0:5", "--joint", "mit:0:6", "--joint", "mit:0:7", "--joint", "mit:0:8",
                    "--joint", "mit:0:9"}),
       "--joint: At Most 8 required but received 9"},
      {on_buses(1, {"--q0", "0.1,0.2,0.3"}), "--q0: At Most 2 required but received 3"},
      {on_buses(1, {"--joint", "mit:0:1", "--joint", "mit:0:2", "--joint", "mit:0:3", "--planar-links", kThreeLinks,
                    "--q0", "0.1,0.2"}),
       "--q0: At least 3 required but received 2"},
      {on_buses(1, {"--planar-links", kThreeLinks}),
       "sslbpinn-plant: --planar-links: 3 links for 2 joints; allowed: one link per joint"},
      {on_buses(1, {"--planar-links", "2,0.5,0.25,0.05,1;1,0.4,0.2,0.02,0.5,0.1"}),
       "sslbpinn-plant: --planar-links: link 0 '2,0.5,0.25,0.05,1' has 5 values; allowed: links separated by ';', "
       "each 6 numbers m,l,com,I,viscous,coulomb"},
      {on_buses(1, {"--planar-links", "2,0.5,0.25,0.05,1,0;1,0.4,0.2,x,0.5,0.1"}),
       "sslbpinn-plant: --planar-links: link 1 '1,0.4,0.2,x,0.5,0.1': 'x' is not a number; allowed: links separated "
       "by ';', each 6 numbers m,l,com,I,viscous,coulomb"},
      {on_buses(1, {"--planar-links", kTwoLinks + ";"}),
       "sslbpinn-plant: --planar-links: link 2 is empty; allowed: links separated by ';', each 6 numbers "
       "m,l,com,I,viscous,coulomb"},
      {on_buses(1, {"--planar-links", "2,0.5,0.25,0.05,1,0;1,0.4,0.5,0.02,0.5,0.1"}),
       "sslbpinn-plant: model: planar link 1 com 0.5: allowed [0, 0.4] m (the link's length)"},
      {on_buses(1, {"--planar-links", ""}), "--planar-links: \"\"; allowed: one or more links"},
      {on_buses(2, {"--host-id", "1,2,3"}),
       "sslbpinn-plant: --host-id: 3 ids for 2 buses; allowed: one for every bus or one per --bus"},
      {on_buses(2, {"--joint", "mit:0:1", "--joint", "mit:1:5", "--host-id", "0,5"}),
       "sslbpinn-plant: motor id 5 of joint 1: allowed 1..255 and != host id 5"},
      {on_buses(1, {"--error-frame-at-s", "1", "--error-frame-bus", "1"}),
       "sslbpinn-plant: error frame bus 1: allowed 0..0 (bus count 1)"},
      {on_buses(1, {"--error-frame-bus", "8"}), "--error-frame-bus: 8; allowed: an integer in [0, 7]"},
      {on_buses(1, {"--drive-fault-at-s", "1", "--drive-fault-code", "1", "--reply-dlc8", "--drive-fault-joint", "2"}),
       "sslbpinn-plant: drive fault joint 2: allowed 0..1"},
      {on_buses(1, {"--bus", "vcan1"}),
       "sslbpinn-plant: --bus 'vcan1': allowed: can:IFACE with IFACE 1 to 15 characters (e.g. can:vcan0)"},
  };
  for (const Case& c : cases) {
    std::string all;
    for (const std::string& a : c.args) all += "'" + a + "' ";
    SCOPED_TRACE(all);
    const Exit r = run(c.args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_EQ(first_line(r.output), c.line);
  }
}

// Valid: three planar joints, MIT on bus 0 and an ODrive axis on bus 1 sharing motor id 1, a
// host id per bus, q0 per joint. Every check passes and the first bus is opened.
TEST(PlantCli, ValidMixedPlanarPlantOnTwoBusesReachesTheBus) {
  const Exit r = run(on_buses(2, {"--joint", "mit:0:1", "--joint", "mit:0:2", "--joint", "odrive:1:1",
                                  "--planar-links", kThreeLinks, "--q0=-0.1,0.2,0.3", "--host-id", "0,5",
                                  "--error-frame-at-s", "1", "--error-frame-bus", "1", "--drive-fault-at-s", "1",
                                  "--drive-fault-joint", "2", "--drive-fault-code", "4096", "--duration", "0"}));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_EQ(r.output.rfind("sslbpinn-plant: --bus can:sslbpinn_nx0: ", 0), 0U) << r.output;
}

}  // namespace
