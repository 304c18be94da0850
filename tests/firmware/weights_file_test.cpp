// SPDX-License-Identifier: Apache-2.0
// Weight files: exact round trip, and errors naming the file, key, value and expected count.
#include "sslbpinn/firmware/weights_file.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "sslbpinn/core/projection.hpp"

#include "temp_dir.hpp"

namespace {

using namespace sslbpinn;
using firmware::ConfigError;
using firmware::WeightCounts;
using firmware::WeightSet;

const WeightCounts kCounts{165, 179, 149, 0};

std::vector<double> random_values(std::size_t n, std::mt19937_64& rng) {
  // Random bit patterns of finite doubles over the whole exponent range, plus awkward values.
  std::vector<double> v(n);
  for (double& x : v) {
    do {
      x = std::bit_cast<double>(rng());
    } while (!std::isfinite(x));
  }
  const double special[] = {0.0, -0.0, 1.0, -1.0, 0.1, 1e300, 5e-324, std::numeric_limits<double>::max(),
                            std::numeric_limits<double>::min(), -2.2250738585072009e-308, 1.0 / 3.0, 123456789.0};
  for (std::size_t i = 0; i < std::size(special) && i < n; ++i) v[i] = special[i];
  return v;
}

void expect_bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i])) << "index " << i << ": " << a[i];
}

std::string error_of(const std::string& text, const WeightCounts& counts = kCounts) {
  try {
    (void)firmware::parse_weights(text, "w.toml", counts);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text.substr(0, 200);
  return {};
}

void expect_contains(const std::string& msg, std::initializer_list<const char*> parts) {
  for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

std::string array(const char* name, std::size_t n, double v = 0.5) {
  std::string s = std::string(name) + " = [";
  for (std::size_t i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(v);
  return s + "]\n";
}

TEST(WeightsFile, RoundTripIsBitwiseExact) {
  sslbpinn::test::TempDir dir;
  std::mt19937_64 rng(42);
  for (int rep = 0; rep < 20; ++rep) {
    WeightSet w{random_values(165, rng), random_values(179, rng), random_values(149, rng), {}};
    const auto file = dir / "w.toml";
    firmware::write_weights(file, w, "test weights\nsecond line");
    const WeightSet r = firmware::read_weights(file, kCounts);
    expect_bitwise_equal(w.M, r.M);
    expect_bitwise_equal(w.C, r.C);
    expect_bitwise_equal(w.F, r.F);
    EXPECT_TRUE(r.G.empty());
  }
}

TEST(WeightsFile, GravityNetworkArrayRoundTrips) {
  std::mt19937_64 rng(7);
  WeightSet w{random_values(165, rng), random_values(179, rng), random_values(149, rng), random_values(149, rng)};
  const std::string text = firmware::format_weights(w);
  const WeightSet r = firmware::parse_weights(text, "g.toml", {165, 179, 149, 149});
  expect_bitwise_equal(w.G, r.G);
  expect_contains(error_of(text), {"w.toml", "weights.G", "options.gravity_net"});
}

TEST(WeightsFile, TextIsCommentedTomlWithFloats) {
  const WeightSet w{{1.0, -0.0, 0.25}, {2.0}, {1e-300}, {}};
  const std::string t = firmware::format_weights(w, "from seed 3");
  EXPECT_EQ(t.rfind("# from seed 3\n", 0), 0u);
  expect_contains(t, {"[weights]", "M = [", "1.0,", "-0.0,", "0.25,", "2.0,", "e-300,"});
  const WeightSet r = firmware::parse_weights(t, "t.toml", {3, 1, 1, 0});
  expect_bitwise_equal(w.M, r.M);
}

TEST(WeightsFile, WrongLengthNamesTheExpectedCount) {
  const std::string m = error_of("[weights]\n" + array("M", 164) + array("C", 179) + array("F", 149));
  expect_contains(m, {"w.toml", "weights.M", "164 values", "exactly 165"});
  expect_contains(error_of("[weights]\n" + array("M", 165) + array("C", 179) + array("F", 150)),
                  {"weights.F", "150 values", "exactly 149"});
}

TEST(WeightsFile, MissingTableOrArrayIsNamed) {
  expect_contains(error_of("# nothing\n"), {"w.toml", "weights", "missing", "[weights]"});
  expect_contains(error_of("[weights]\n" + array("M", 165) + array("F", 149)), {"weights.C", "missing", "exactly 179"});
  expect_contains(error_of("[weight]\n" + array("M", 165)), {"weight", "only the table [weights]"});
  expect_contains(error_of("[weights]\n" + array("M", 165) + array("C", 179) + array("F", 149) + array("X", 2)),
                  {"weights.X", "the arrays M, C, F"});
}

TEST(WeightsFile, BadValuesAreNamedByIndex) {
  std::string m = "M = [";
  for (int i = 0; i < 165; ++i) m += (i ? ", " : "") + std::string(i == 7 ? "\"x\"" : "0.1");
  m += "]\n";
  expect_contains(error_of("[weights]\n" + m + array("C", 179) + array("F", 149)), {"weights.M[7]", "x", "a finite number"});
  std::string c = "C = [nan";
  for (int i = 1; i < 179; ++i) c += ", 0.1";
  c += "]\n";
  expect_contains(error_of("[weights]\n" + array("M", 165) + c + array("F", 149)), {"weights.C[0]", "nan", "finite"});
  expect_contains(error_of("[weights]\nM = 3\n" + array("C", 179) + array("F", 149)), {"weights.M", "3", "exactly 165"});
}

TEST(WeightsFile, UnreadableFileIsNamed) {
  try {
    (void)firmware::read_weights("/nonexistent/w.toml", kCounts);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"/nonexistent/w.toml", "does not exist", "a readable file"});
  }
  sslbpinn::test::TempDir dir;
  try {
    (void)firmware::read_weights(dir.path(), kCounts);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {dir.path().string().c_str(), "is a directory"});
  }
  try {
    firmware::write_weights("/nonexistent/dir/w.toml", WeightSet{});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"/nonexistent/dir/w.toml", "cannot be opened for writing"});
  }
}

TEST(WeightsFile, FilesOverTheLimitAreRefused) {
  // The limit leaves room for networks far larger than today's (about 11 KB for 493 values).
  EXPECT_EQ(firmware::kMaxWeightsFileBytes, 16u << 20);
  sslbpinn::test::TempDir dir;
  const auto file = dir / "w.toml";
  firmware::write_weights(file, WeightSet{std::vector<double>(165, 0.1), std::vector<double>(179, 0.2),
                                          std::vector<double>(149, 0.3), {}});
  EXPECT_LT(std::filesystem::file_size(file), 20'000u);
  EXPECT_NO_THROW((void)firmware::read_weights(file, kCounts));
  try {
    (void)firmware::read_weights("/dev/zero", kCounts);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    expect_contains(e.what(), {"/dev/zero", "holds more than 16777216 bytes"});
  }
}

// What the check says about a weight set (empty when it passes).
std::string projection_error(const WeightSet& w, const core::ControllerConfig<2>& c = {}) {
  try {
    firmware::check_within_projection(w, c, "w.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return {};
}

// The projection keeps each network's |theta| <= theta_bar (50 by default): initial weights
// outside that ball are refused with the network, the norm and the bound.
TEST(WeightsFile, WeightsOutsideTheProjectionBallAreRefused) {
  // 165 values of 4: |theta_M| = 4 sqrt(165) = 51.38 > 50; 3.8 sqrt(165) = 48.81 passes.
  WeightSet w{std::vector<double>(165, 4.0), std::vector<double>(179, 0.1), std::vector<double>(149, 0.1), {}};
  expect_contains(projection_error(w), {"w.toml", "weights.M", "|theta_M| = 51.38", "norm of 165 values",
                                        "projection.theta_bar_M = 50"});
  w.M.assign(165, 3.8);
  EXPECT_EQ(projection_error(w), "");

  // One huge entry: the norm is computed without overflowing.
  w.C[17] = 1e308;
  expect_contains(projection_error(w), {"weights.C", "|theta_C| = 1e+308", "projection.theta_bar_C = 50"});
  w.C[17] = std::numeric_limits<double>::quiet_NaN();
  expect_contains(projection_error(w), {"weights.C[17]", "nan", "a finite number"});
  w.C.assign(179, 1.0);  // |theta_C| = sqrt(179) = 13.38
  core::ControllerConfig<2> c;
  c.bound_C.theta_bar = 10.0;
  expect_contains(projection_error(w, c), {"weights.C", "|theta_C| = 13.3", "projection.theta_bar_C = 10"});
  c.bound_C.theta_bar = 13.4;
  EXPECT_EQ(projection_error(w, c), "");

  // G counts only with gravity_net.
  w.C.assign(179, 0.1);
  w.G.assign(149, 10.0);
  EXPECT_EQ(projection_error(w), "");
  c = {};
  c.gravity_net = true;
  expect_contains(projection_error(w, c), {"weights.G", "projection.theta_bar_G = 50"});
}

// Weights the controller itself pulled back onto the ball (and saved) are read back without error.
TEST(WeightsFile, WeightsOnTheBallAfterTheControllersClipPass) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int rep = 0; rep < 100; ++rep) {
    WeightSet w{std::vector<double>(165), std::vector<double>(179, 0.0), std::vector<double>(149, 0.0), {}};
    for (double& x : w.M) x = u(rng);
    Eigen::Map<Eigen::VectorXd> theta(w.M.data(), 165);
    ASSERT_TRUE(core::clip_to_ball(theta, core::ProjectionBound{}));
    EXPECT_EQ(projection_error(firmware::parse_weights(firmware::format_weights(w), "w.toml", kCounts)), "") << rep;
    theta *= 1.0 + 1e-9;  // clearly outside
    EXPECT_NE(projection_error(w), "") << rep;
  }
}

}  // namespace
