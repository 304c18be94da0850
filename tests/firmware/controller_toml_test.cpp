// SPDX-License-Identifier: Apache-2.0
// The TOML configuration: defaults, overrides, and errors that name the key, value and range.
#include "sslbpinn/firmware/controller_toml.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace {

using namespace sslbpinn;
using firmware::ConfigError;
using firmware::parse_config;
using firmware::RuntimeConfig;

// The error's message for a config text (fails the test if it parses).
std::string error_of(const std::string& text) {
  try {
    (void)parse_config(text, "bad.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return {};
}

void expect_contains(const std::string& msg, std::initializer_list<const char*> parts) {
  for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

TEST(ControllerToml, PaperFileEqualsTheBuiltInDefaults) {
  const RuntimeConfig c = firmware::load_config(SSLBPINN_PAPER_TOML);
  const RuntimeConfig d;
  const auto& g = c.controller.gains;
  const auto& h = d.controller.gains;
  EXPECT_EQ(g.alpha, h.alpha);
  EXPECT_EQ(g.k1, h.k1);
  EXPECT_EQ(g.k2, h.k2);
  EXPECT_EQ(g.k3, h.k3);
  EXPECT_EQ(g.k4, h.k4);
  EXPECT_EQ(g.gamma_M, h.gamma_M);
  EXPECT_EQ(g.gamma_C, h.gamma_C);
  EXPECT_EQ(g.gamma_F, h.gamma_F);
  EXPECT_EQ(g.gamma_G, h.gamma_G);
  EXPECT_EQ(g.gamma1, h.gamma1);
  EXPECT_EQ(g.gamma2, h.gamma2);
  EXPECT_EQ(g.gamma3, h.gamma3);
  EXPECT_EQ(g.gamma4, h.gamma4);
  EXPECT_EQ(firmware::controller_config<2>(c.controller).gains.xi, firmware::controller_config<2>(d.controller).gains.xi);
  EXPECT_EQ(c.controller.bound_M.theta_bar, d.controller.bound_M.theta_bar);
  EXPECT_EQ(c.controller.bound_G.theta_bar, d.controller.bound_G.theta_bar);
  EXPECT_EQ(c.controller.bound_C.margin, d.controller.bound_C.margin);
  EXPECT_EQ(c.controller.algebraic_loop, d.controller.algebraic_loop);
  EXPECT_EQ(c.controller.fixed_point_iterations, d.controller.fixed_point_iterations);
  EXPECT_EQ(c.controller.scalar_terms, d.controller.scalar_terms);
  EXPECT_EQ(c.controller.sign, d.controller.sign);
  EXPECT_EQ(c.controller.sign_epsilon, d.controller.sign_epsilon);
  EXPECT_EQ(c.controller.regressor_norm, d.controller.regressor_norm);
  EXPECT_EQ(c.controller.gravity_net, d.controller.gravity_net);
  EXPECT_EQ(c.controller.shadow_prediction_error, d.controller.shadow_prediction_error);
  EXPECT_EQ(c.controller.prediction_error_feedback, d.controller.prediction_error_feedback);
  EXPECT_EQ(c.controller.monitor_loop_gain, d.controller.monitor_loop_gain);
  EXPECT_EQ(c.controller.sigma_modification, d.controller.sigma_modification);
  EXPECT_EQ(c.controller.sigma_modification, 0.0);  // the paper's laws
  EXPECT_EQ(c.plant.two_link.p1, d.plant.two_link.p1);
  EXPECT_EQ(c.plant.two_link.p2, d.plant.two_link.p2);
  EXPECT_EQ(c.plant.two_link.p3, d.plant.two_link.p3);
  EXPECT_EQ(c.plant.two_link.fd1, d.plant.two_link.fd1);
  EXPECT_EQ(c.plant.two_link.fd2, d.plant.two_link.fd2);
  EXPECT_EQ(c.plant.two_link.fs1, d.plant.two_link.fs1);
  EXPECT_EQ(c.plant.two_link.fs2, d.plant.two_link.fs2);
  EXPECT_EQ(c.plant.two_link.g1, d.plant.two_link.g1);
  EXPECT_EQ(c.plant.two_link.g2, d.plant.two_link.g2);
  EXPECT_EQ(c.simulation.duration, d.simulation.duration);
  EXPECT_EQ(c.simulation.rate, d.simulation.rate);
  EXPECT_EQ(c.simulation.noise, d.simulation.noise);
  EXPECT_EQ(c.simulation.snr_db, d.simulation.snr_db);
  EXPECT_EQ(c.simulation.plant_substeps, d.simulation.plant_substeps);
  EXPECT_EQ(firmware::initial_q<2>(c.simulation), firmware::initial_q<2>(d.simulation));
  EXPECT_EQ(firmware::initial_qd<2>(c.simulation), firmware::initial_qd<2>(d.simulation));
  EXPECT_EQ(c.trajectory.literal_typo, d.trajectory.literal_typo);
  EXPECT_EQ(c.simulation.qdd_average_window, d.simulation.qdd_average_window);
  EXPECT_EQ(c.simulation.weight_init_bound, d.simulation.weight_init_bound);
}

TEST(ControllerToml, KeysOverrideOnlyWhatTheyName) {
  const RuntimeConfig c = parse_config(R"(
[gains]
k1 = 20          # an integer is read as a number
xi = [0.5, 0.25]
[projection]
theta_bar_C = 12.5
margin = 0.1
[options]
algebraic_loop = "exact_solve"
sign = "smooth"
gravity_net = true
[plant]
fs1 = 0
p1 = 4.0
[simulation]
rate = 500
plant_substeps = 4
noise = false
q0 = [0.1, 0.2]
)",
                                       "ok.toml");
  EXPECT_EQ(c.controller.gains.k1, 20.0);
  EXPECT_EQ(c.controller.gains.alpha, 3.8);
  EXPECT_EQ(c.controller.xi[0], 0.5);
  EXPECT_EQ(c.controller.xi[1], 0.25);
  EXPECT_EQ(c.controller.bound_C.theta_bar, 12.5);
  EXPECT_EQ(c.controller.bound_M.theta_bar, 50.0);
  EXPECT_EQ(c.controller.bound_F.margin, 0.1);
  EXPECT_EQ(c.controller.algebraic_loop, core::AlgebraicLoop::exact_solve);
  EXPECT_EQ(c.controller.sign, core::SignFunction::smooth);
  EXPECT_TRUE(c.controller.gravity_net);
  EXPECT_EQ(c.plant.two_link.fs1, 0.0);
  EXPECT_EQ(c.plant.two_link.fs2, 2.35);
  EXPECT_EQ(c.plant.two_link.p1, 4.0);
  EXPECT_EQ(c.simulation.rate, 500.0);
  EXPECT_EQ(c.simulation.plant_substeps, 4);
  EXPECT_FALSE(c.simulation.noise);
  EXPECT_EQ(c.simulation.q0[1], 0.2);
  EXPECT_EQ(c.simulation.duration, 50.0);
}

TEST(ControllerToml, UnknownKeyNamesItAndTheKnownKeys) {
  const std::string m = error_of("[gains]\nalpah = 3.8\n");
  expect_contains(m, {"bad.toml", "gains.alpah", "3.8", "alpha", "gamma_M", "xi"});
}

TEST(ControllerToml, UnknownTableIsRejected) {
  expect_contains(error_of("[gain]\nalpha = 3.8\n"), {"bad.toml", "gain", "[gains]", "[simulation]"});
  expect_contains(error_of("alpha = 3.8\n"), {"alpha", "3.8", "[gains]"});
}

TEST(ControllerToml, NegativeGainNamesKeyValueAndRange) {
  expect_contains(error_of("[gains]\nk1 = -1.5\n"), {"bad.toml", "gains.k1", "-1.5", "a number in (0, 1e6]"});
  expect_contains(error_of("[gains]\ngamma_C = -2\n"), {"gains.gamma_C", "-2", "a number in [0, 1e6]"});
  expect_contains(error_of("[projection]\ntheta_bar_F = 0\n"), {"projection.theta_bar_F", "0", "a number in (0, 1e6]"});
  expect_contains(error_of("[projection]\nmargin = 1.0\n"), {"projection.margin", "1", "(0, 1)"});
  expect_contains(error_of("[options]\nsigma_modification = -0.001\n"),
                  {"options.sigma_modification", "-0.001", "a number in [0, 1e3] (0 = the paper's laws)"});
  EXPECT_EQ(parse_config("[options]\nsigma_modification = 0.001\n", "ok.toml").controller.sigma_modification, 0.001);
}

TEST(ControllerToml, NanAndInfinityAreRejected) {
  expect_contains(error_of("[gains]\nalpha = nan\n"), {"gains.alpha", "nan", "a number in (0, 1e6]"});
  expect_contains(error_of("[plant]\nfd1 = inf\n"), {"plant.fd1", "inf", "a number in [0, 10000] [N m s/rad]"});
  expect_contains(error_of("[simulation]\nduration = nan\n"), {"simulation.duration", "nan", "a number in (0, 1e7] [s]"});
  expect_contains(error_of("[gains]\nxi = [0.4, nan]\n"), {"gains.xi", "nan", "numbers in (0, 1e3]"});
}

TEST(ControllerToml, WrongTypeNamesTheExpectedType) {
  expect_contains(error_of("[gains]\nk1 = \"big\"\n"), {"gains.k1", "\"big\"", "a number"});
  expect_contains(error_of("[options]\ngravity_net = 1\n"), {"options.gravity_net", "1", "true or false"});
  expect_contains(error_of("[options]\nsign = \"fast\"\n"), {"options.sign", "\"fast\"", "\"exact\"", "\"smooth\""});
  expect_contains(error_of("[simulation]\nplant_substeps = 1.5\n"),
                  {"simulation.plant_substeps", "1.5", "an integer in [1, 1000]"});
  expect_contains(error_of("[simulation]\nplant_substeps = 0\n"), {"simulation.plant_substeps", "0", "[1, 1000]"});
  expect_contains(error_of("[gains]\nxi = [0.4, 0.4, 0.4]\n"),
                  {"gains.xi", "[0.4, 0.4, 0.4] (3 values)", "an array of 2 numbers, one per joint"});
  expect_contains(error_of("[gains]\nxi = 0.4\n"), {"gains.xi", "0.4", "an array of 1 to 8 numbers (one per joint)"});
  expect_contains(error_of("[gains]\nalpha = [1.0]\n"), {"gains.alpha", "a number"});
}

TEST(ControllerToml, PlantMustGiveAPositiveDefiniteInertia) {
  // p2 (p1 - p2) = 0.196 * 3.277 = 0.642: p3 = 0.9 makes det M < 0 at q2 = 0.
  expect_contains(error_of("[plant]\np3 = 0.9\n"), {"plant.p3", "0.9", "p3^2 < p2 (p1 - p2)", "positive definite"});
  expect_contains(error_of("[plant]\np2 = -0.1\n"), {"plant.p2", "-0.1", "a number in (0, 10000] [kg m^2]"});
  expect_contains(error_of("[plant]\nfs2 = -1\n"), {"plant.fs2", "-1", "a number in [0, 10000] [N m]"});
  EXPECT_NO_THROW((void)parse_config("[plant]\np3 = 0.8\n", "ok.toml"));
}

TEST(ControllerToml, SimulationRanges) {
  expect_contains(error_of("[simulation]\nrate = -1000\n"), {"simulation.rate", "-1000", "(0, 1e6]"});
  expect_contains(error_of("[simulation]\nduration = 0.0001\n"), {"simulation.duration", "1e-04", "[1, 1e9] ticks"});
  expect_contains(error_of("[simulation]\nqdd_average_window = 0\n"), {"simulation.qdd_average_window", "0", "a number in (0, 10] [s]"});
  expect_contains(error_of("[simulation]\nq0 = [0.1]\n"), {"simulation.q0", "[0.1]", "an array of 2 numbers"});
}

TEST(ControllerToml, UnreadableFileAndSyntaxErrorNameTheFile) {
  try {
    (void)firmware::load_config("/nonexistent/dir/config.toml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"/nonexistent/dir/config.toml", "does not exist", "a readable file"});
    EXPECT_EQ(e.file(), "/nonexistent/dir/config.toml");
  }
  expect_contains(error_of("[gains]\nalpha = = 3\n"), {"bad.toml", "line 2", "TOML"});
}

TEST(ControllerToml, ErrorCarriesItsParts) {
  try {
    (void)parse_config("[gains]\nk4 = -0.3\n", "x.toml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "x.toml");
    EXPECT_EQ(e.key(), "gains.k4");
    EXPECT_EQ(e.value(), "-0.3");
    EXPECT_EQ(e.allowed(), "a number in [0, 1e6]");
    EXPECT_STREQ(e.what(), "x.toml: gains.k4 = -0.3; allowed: a number in [0, 1e6]");
  }
}

TEST(ControllerToml, FilesOverTheLimitAreRefusedWithoutReadingThemWhole) {
  sslbpinn::test::TempDir dir;
  const std::string limit = std::to_string(firmware::kMaxConfigFileBytes) + " bytes";
  EXPECT_EQ(firmware::kMaxConfigFileBytes, 4u << 20);
  // Exactly at the limit is read; one byte more is not.
  const auto at = dir.write("at.toml", std::string(1000, '#'));
  EXPECT_EQ(firmware::read_text_file(at, 1000).size(), 1000u);
  try {
    (void)firmware::read_text_file(at, 999);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"at.toml", "holds more than 999 bytes", "at most 999 bytes"});
  }
  // /dev/zero has no end: refused after limit + 1 bytes (it used to grow without bound).
  try {
    (void)firmware::load_config("/dev/zero");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"/dev/zero", ("holds more than " + limit).c_str()});
  }
  // A FIFO whose writer never stops.
  const auto fifo = dir / "endless.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);  // the reader leaves first: EPIPE ends the loop
    std::FILE* f = std::fopen(fifo.c_str(), "w");
    const std::string line = "# more\n";
    while (f != nullptr && std::fwrite(line.data(), 1, line.size(), f) == line.size()) {
    }
    if (f != nullptr) std::fclose(f);
  });
  try {
    (void)firmware::load_config(fifo);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"endless.toml", ("holds more than " + limit).c_str()});
  }
  writer.join();
  // A regular file over the limit is refused by its size.
  {
    std::ofstream big(dir / "big.toml");
    big << std::string(firmware::kMaxConfigFileBytes + 1, '#');
  }
  expect_contains([&] {
    try {
      (void)firmware::load_config(dir / "big.toml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  }(), {"big.toml", "holds more than"});
}

TEST(ControllerToml, LongValuesAreShortenedInTheMessage) {
  // A 10 MB string value (inside a 4 MiB-limited file it would be 3 MB; the parser takes text).
  const std::string huge(10'000'000, 'v');
  const std::string msg = error_of("[options]\nsign = \"" + huge + "\"\n");
  EXPECT_LT(msg.size(), 400u) << msg.substr(0, 400);
  expect_contains(msg, {"bad.toml", "options.sign = \"vvvv", "... (10000002 bytes)", "\"exact\""});
  // A long key and a long array likewise.
  const std::string key(5000, 'k');
  const std::string key_msg = error_of("[gains]\n" + key + " = 1\n");
  EXPECT_LT(key_msg.size(), 400u);
  expect_contains(key_msg, {"gains.kkk", "... (5006 bytes)"});
  std::string values;
  for (int i = 0; i < 100000; ++i) values += (i ? ", " : "") + std::string("1.5");
  const std::string arr_msg = error_of("[gains]\nxi = [" + values + "]\n");
  EXPECT_LT(arr_msg.size(), 300u);
  expect_contains(arr_msg, {"gains.xi = [1.5, 1.5", "(100000 values)]", "an array of 1 to 8 numbers"});
  // Short values are whole; a cut never splits a UTF-8 character.
  EXPECT_EQ(firmware::shorten_echo("-0.3"), "-0.3");
  const std::string euro = firmware::shorten_echo(std::string(118, 'a') + "\xE2\x82\xAC" + std::string(100, 'b'));
  EXPECT_EQ(euro, std::string(118, 'a') + "... (221 bytes)");
  EXPECT_EQ(firmware::shorten_echo(std::string(300, 'c')), std::string(120, 'c') + "... (300 bytes)");
  EXPECT_EQ(firmware::shorten_echo(std::string(200, 'c')), std::string(200, 'c'));
  // File names are paths: cut only beyond PATH_MAX.
  const std::string path = "/" + std::string(300, 'p') + ".toml";
  EXPECT_EQ(ConfigError(path, "gains.k1", "-1", "a finite number >= 0").file(), path);
  // A limit below the part kept: cut at the limit (not read past a short text's end).
  EXPECT_EQ(firmware::shorten_echo(std::string(60, 'x'), 50), std::string(50, 'x') + "... (60 bytes)");
  EXPECT_EQ(ConfigError(std::string(5000, 'p'), "", "x", "y").file().size(), 120u + std::string("... (5000 bytes)").size());
  const std::string utf8 = firmware::shorten_echo(std::string(119, 'a') + "\xC3\xA9" + std::string(100, 'b'));
  EXPECT_EQ(utf8, std::string(119, 'a') + "... (221 bytes)");
}

// One name per idea: options.sign_function (a joint's sign is its direction) and weights.init_bound
// (sslbpinn-fw's key); the former names are read as deprecated aliases, never both at once.
TEST(ControllerToml, NewNamesAndTheirDeprecatedAliases) {
  const firmware::RuntimeConfig a =
      firmware::parse_config("[options]\nsign_function = \"smooth\"\n[weights]\ninit_bound = 0.25\n", "new.toml");
  EXPECT_EQ(a.controller.sign, core::SignFunction::smooth);
  EXPECT_EQ(a.simulation.weight_init_bound, 0.25);
  const firmware::RuntimeConfig b =
      firmware::parse_config("[options]\nsign = \"smooth\"\n[simulation]\nweight_init_bound = 0.25\n", "old.toml");
  EXPECT_EQ(b.controller.sign, core::SignFunction::smooth);
  EXPECT_EQ(b.simulation.weight_init_bound, 0.25);
  expect_contains(error_of("[options]\nsign = \"exact\"\nsign_function = \"smooth\"\n"),
                  {"options.sign", "options.sign_function alone"});
  expect_contains(error_of("[simulation]\nweight_init_bound = 1.0\n[weights]\ninit_bound = 2.0\n"),
                  {"simulation.weight_init_bound", "weights.init_bound alone"});
  expect_contains(error_of("[weights]\nseed = 3\n"), {"weights.seed", "the keys of [weights]: init_bound"});
  expect_contains(error_of("[weights]\ninit_bound = -1.0\n"), {"weights.init_bound", "-1"});
}

// [trajectory]: every key read into its field; the table's own checks (the per-source ones against
// the joints are make_trajectory's, tested with it).
TEST(ControllerToml, TrajectoryTableKeys) {
  const RuntimeConfig c = parse_config(R"(
[trajectory]
source = "waypoints"
approach = true
approach_velocity = 0.8
approach_acceleration = [2.0, 3.0]
after_end = "loop"
centre = [0.1, 0.2]
amplitudes = [[0.1, 0.05], []]
frequencies = [[0.5, 2.0], []]
phases = [[0.0, 1.0], []]
udp = "127.0.0.1:9000"
stream_timeout = 0.5
stream_delay = 0.05
[[trajectory.waypoints]]
t = 0.0
q = [0.0, 0.0]
[[trajectory.waypoints]]
t = 1.5
q = [0.3, -0.2]
qd = [0.1, 0.0]
)", "dir/traj.toml");
  const firmware::TrajectoryConfig& t = c.trajectory;
  EXPECT_EQ(t.source, firmware::TrajectorySource::waypoints);
  ASSERT_TRUE(t.approach.has_value());
  EXPECT_TRUE(*t.approach);
  EXPECT_EQ(t.approach_velocity, std::vector<double>{0.8});
  EXPECT_EQ(t.approach_acceleration, (std::vector<double>{2.0, 3.0}));
  firmware::JointValues v{}, a{};
  firmware::approach_limits(t, 2, v, a);
  EXPECT_EQ(v[1], 0.8);
  EXPECT_EQ(a[1], 3.0);
  EXPECT_EQ(t.after_end, firmware::AfterEnd::loop);
  EXPECT_EQ(t.centre, (std::vector<double>{0.1, 0.2}));
  ASSERT_EQ(t.amplitudes.size(), 2u);
  EXPECT_EQ(t.amplitudes[0], (std::vector<double>{0.1, 0.05}));
  EXPECT_TRUE(t.frequencies[1].empty());
  EXPECT_EQ(t.phases[0][1], 1.0);
  EXPECT_EQ(t.udp, "127.0.0.1:9000");
  EXPECT_EQ(t.stream_timeout, 0.5);
  EXPECT_EQ(t.stream_delay, 0.05);
  ASSERT_EQ(t.waypoints.size(), 2u);
  EXPECT_EQ(t.waypoints[1].t, 1.5);
  EXPECT_EQ(t.waypoints[1].q, (std::vector<double>{0.3, -0.2}));
  EXPECT_EQ(t.waypoints[1].qd, (std::vector<double>{0.1, 0.0}));
  EXPECT_TRUE(t.waypoints[0].qd.empty());
  // A relative file is found beside the configuration.
  EXPECT_EQ(parse_config("[trajectory]\nsource = \"csv\"\nfile = \"p.csv\"\n", "dir/traj.toml").trajectory.base_dir,
            std::filesystem::path("dir"));
  // Defaults: the paper's trajectory, the approach unset (each program decides), 0.5 rad/s, 1 rad/s^2.
  const RuntimeConfig d = parse_config("", "empty.toml");
  EXPECT_EQ(d.trajectory.source, firmware::TrajectorySource::paper);
  EXPECT_FALSE(d.trajectory.approach.has_value());
  firmware::approach_limits(d.trajectory, 2, v, a);
  EXPECT_EQ(v[0], 0.5);
  EXPECT_EQ(a[0], 1.0);
}

TEST(ControllerToml, TrajectoryTableRefusals) {
  expect_contains(error_of("[trajectory]\nsource = \"spline\"\n"),
                  {"trajectory.source = \"spline\"", "\"paper\", \"hold\", \"waypoints\", \"csv\", \"multisine\", \"stream\""});
  expect_contains(error_of("[trajectory]\nfiel = \"a.csv\"\n"), {"trajectory.fiel", "the keys of [trajectory]:", "file"});
  expect_contains(error_of("[trajectory]\nsource = \"csv\"\n"), {"trajectory.file = missing"});
  expect_contains(error_of("[trajectory]\napproach_velocity = [0.5, 0.5, 0.5]\n"),
                  {"trajectory.approach_velocity", "(3 values)", "an array of 2 numbers, one per joint"});
  expect_contains(error_of("[trajectory]\napproach_acceleration = 0.0\n"),
                  {"trajectory.approach_acceleration = 0", "(0, 1000]"});
  expect_contains(error_of("[trajectory]\nstream_timeout = 20.0\n"), {"trajectory.stream_timeout = 20", "(0, 10]"});
  expect_contains(error_of("[trajectory]\nstream_delay = -0.1\n"), {"trajectory.stream_delay = -0.1", "[0, 1]"});
  expect_contains(error_of("[trajectory]\namplitudes = [0.1, 0.2]\n"), {"trajectory.amplitudes", "arrays of"});
  expect_contains(error_of("[[trajectory.waypoints]]\nq = [0.0, 0.0]\n"), {"trajectory.waypoints[1].t = missing"});
  expect_contains(error_of("[[trajectory.waypoints]]\nt = 1.0\nqdd = [0.0, 0.0]\n"), {"trajectory.waypoints[1].qdd"});
  expect_contains(error_of("[trajectory]\napproach = 1\n"), {"trajectory.approach = 1", "true or false"});
  // simulation.literal_typo is the deprecated name of trajectory.literal_typo.
  EXPECT_TRUE(parse_config("[simulation]\nliteral_typo = true\n", "old.toml").trajectory.literal_typo);
  EXPECT_TRUE(parse_config("[trajectory]\nliteral_typo = true\n", "new.toml").trajectory.literal_typo);
  expect_contains(error_of("[simulation]\nliteral_typo = true\n[trajectory]\nliteral_typo = false\n"),
                  {"simulation.literal_typo", "trajectory.literal_typo alone"});
}

}  // namespace

namespace {

TEST(ControllerToml, NetworkShapeIsReadAndChecked) {
  if (!firmware::kOtherShapesBuilt) {
    // A build of the paper's shape alone refuses the others, naming the key and the option.
    expect_contains(error_of("[network]\nwidth = 16\n"), {"network.width = 16", "SSLBPINN_NETWORK_SHAPES"});
    expect_contains(error_of("[network]\nbias = \"inside\"\n"), {"network.bias = \"inside\""});
    EXPECT_NO_THROW((void)parse_config("[network]\nwidth = 7\nbias = \"appended\"\n", "net.toml"));
    return;
  }
  const RuntimeConfig c = parse_config("[network]\nbias = \"inside\"\nwidth = 16\n", "net.toml");
  EXPECT_EQ(c.controller.network.bias, core::BiasNode::inside);
  EXPECT_EQ(c.controller.network.width, 16);
  EXPECT_EQ(RuntimeConfig{}.controller.network, firmware::NetworkShape{});
  expect_contains(error_of("[network]\nwidth = 8\n"), {"network.width = 8", "7, 16 or 32"});
  expect_contains(error_of("[network]\nbias = \"middle\"\n"), {"network.bias", "middle", "appended", "inside"});
  expect_contains(error_of("[network]\nlayers = 4\n"), {"network.layers = 4", "the keys of [network]: bias, width"});
  // Shapes other than the paper's are compiled for two joints: a three-link arm refuses them.
  const std::string three = "[plant]\nmodel = \"planar\"\nlinks = 3\nmass = [1, 1, 1]\nlength = [0.5, 0.5, 0.5]\n"
                            "com = [0.25, 0.25, 0.25]\ninertia = [0.02, 0.02, 0.02]\n";
  EXPECT_NO_THROW((void)parse_config(three, "three.toml"));
  expect_contains(error_of(three + "[network]\nwidth = 32\n"), {"network.width = 32", "with 3 joints", "2 joints"});
  expect_contains(error_of(three + "[network]\nbias = \"inside\"\n"), {"network.bias = \"inside\"", "with 3 joints"});
}

TEST(ControllerToml, WeightCountsFollowTheShape) {
  // The inside reading at width 7 (docs/math.md): kappa 147 / 161 / 133 for two joints.
  const firmware::WeightCounts inside = firmware::weight_counts(2, false, {core::BiasNode::inside, 7});
  EXPECT_EQ(inside.M, 147U);
  EXPECT_EQ(inside.C, 161U);
  EXPECT_EQ(inside.F, 133U);
  EXPECT_EQ(inside.G, 0U);
  // Width 16, appended: (2 + 1) 16 + 2 (17 16) + 17 4 = 660 for M; (4 + 1) 16 + 544 + 68 = 692 for C.
  const firmware::WeightCounts wide = firmware::weight_counts(2, true, {core::BiasNode::appended, 16});
  EXPECT_EQ(wide.M, 660U);
  EXPECT_EQ(wide.C, 692U);
  EXPECT_EQ(wide.F, 626U);
  EXPECT_EQ(wide.G, 626U);
  // The paper's shape: the two forms agree.
  const firmware::WeightCounts paper = firmware::weight_counts(2, false);
  EXPECT_EQ(paper.M, 165U);
  EXPECT_EQ(firmware::weight_counts(2, false, firmware::NetworkShape{}).C, paper.C);
  EXPECT_EQ(firmware::draw_initial_weights(3, 1.0, 2, false, {core::BiasNode::inside, 32}).C.size(),
            firmware::weight_counts(2, false, {core::BiasNode::inside, 32}).C);
}

}  // namespace
