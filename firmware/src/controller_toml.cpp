// Parses the [gains], [projection], [options], [plant] and [simulation] tables (see the header).
#include "sslbpinn/firmware/controller_toml.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "toml_reader.hpp"

namespace sslbpinn::firmware {
namespace {

using detail::node_text;
using detail::TableReader;

[[noreturn]] void bad(const std::string& file, const std::string& key, double v, const std::string& allowed) {
  throw ConfigError(file, key, format_double(v), allowed);
}

// The plant's parameters: beyond any arm, small enough that M, C, F, G stay finite.
constexpr ValueRange kInertiaRange{0.0, 1e4, true, "kg m^2"};
constexpr ValueRange kCouplingRange{0.0, 1e4, false, "kg m^2"};
constexpr ValueRange kViscousRange{0.0, 1e4, false, "N m s/rad"};
constexpr ValueRange kCoulombRange{0.0, 1e4, false, "N m"};
constexpr ValueRange kGravityRange{-1e4, 1e4, false, "N m"};
constexpr ValueRange kAverageWindowRange{0.0, 10.0, true, "s"};

}  // namespace

std::string_view to_string(core::Method m) noexcept {
  return m == core::Method::sslbpinn ? "sslbpinn" : "baseline";
}
std::string_view to_string(core::AlgebraicLoop v) noexcept {
  switch (v) {
    case core::AlgebraicLoop::previous_tick: return "previous_tick";
    case core::AlgebraicLoop::fixed_point: return "fixed_point";
    case core::AlgebraicLoop::exact_solve: return "exact_solve";
  }
  return "?";
}
std::string_view to_string(core::ScalarTerms v) noexcept {
  return v == core::ScalarTerms::ones_vector ? "ones_vector" : "scalar";
}
std::string_view to_string(core::SignFunction v) noexcept {
  return v == core::SignFunction::exact ? "exact" : "smooth";
}
std::string_view to_string(core::RegressorNorm v) noexcept {
  return v == core::RegressorNorm::induced_2 ? "induced_2" : "frobenius";
}

std::string read_text_file(const std::filesystem::path& file, std::size_t max_bytes) {
  const auto refuse = [&](const std::string& why) { throw ConfigError(file.string(), "", why, "a readable file"); };
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    if (errno == ENOENT) refuse("does not exist");
    refuse(std::string("cannot be opened (") + std::strerror(errno) + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  const std::string limit = std::to_string(max_bytes) + " bytes";
  const auto too_big = [&] {
    throw ConfigError(file.string(), "", "holds more than " + limit, "a file of at most " + limit);
  };
  struct stat st {};
  if (::fstat(fd, &st) == 0) {
    if (S_ISDIR(st.st_mode)) refuse("is a directory");
    if (S_ISREG(st.st_mode) && static_cast<std::uintmax_t>(st.st_size) > max_bytes) too_big();
  }
  // Devices and FIFOs have no size: read up to one byte past the limit.
  std::string text;
  char buf[64 * 1024];
  for (;;) {
    const ssize_t n = ::read(fd, buf, std::min(sizeof buf, max_bytes + 1 - text.size()));
    if (n < 0) {
      if (errno == EINTR) continue;
      refuse(std::string("read error (") + std::strerror(errno) + ")");
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > max_bytes) too_big();
  }
  return text;
}

RuntimeConfig read_config(std::string_view text, const std::string& source, const RuntimeConfig& base) {
  return detail::read_config_tables(detail::parse_document(text, source), source, base);
}

RuntimeConfig parse_config(std::string_view text, const std::string& source, const RuntimeConfig& base) {
  RuntimeConfig c = read_config(text, source, base);
  validate(c, source);
  return c;
}

RuntimeConfig detail::read_config_tables(const toml::table& root, const std::string& source,
                                         const RuntimeConfig& base) {
  static const char* const kTables[] = {"gains", "projection", "options", "plant", "simulation"};
  for (auto&& [k, v] : root) {
    bool known = false;
    for (const char* t : kTables) known = known || k.str() == t;
    if (!known || !v.is_table())
      throw ConfigError(source, std::string(k.str()), node_text(v),
                        "the tables [gains], [projection], [options], [plant], [simulation]");
  }

  RuntimeConfig c = base;
  {
    core::Gains<2>& g = c.controller.gains;
    TableReader r(root["gains"].as_table(), "gains", source);
    r.number("alpha", g.alpha);
    r.number("k1", g.k1);
    r.number("k2", g.k2);
    r.number("k3", g.k3);
    r.number("k4", g.k4);
    r.number("gamma_M", g.gamma_M);
    r.number("gamma_C", g.gamma_C);
    r.number("gamma_F", g.gamma_F);
    r.number("gamma_G", g.gamma_G);
    r.number("gamma1", g.gamma1);
    r.number("gamma2", g.gamma2);
    r.number("gamma3", g.gamma3);
    r.number("gamma4", g.gamma4);
    r.numbers<2>("xi", g.xi);
    r.reject_unknown();
  }
  {
    core::ControllerConfig<2>& cc = c.controller;
    TableReader r(root["projection"].as_table(), "projection", source);
    r.number("theta_bar_M", cc.bound_M.theta_bar);
    r.number("theta_bar_C", cc.bound_C.theta_bar);
    r.number("theta_bar_F", cc.bound_F.theta_bar);
    r.number("theta_bar_G", cc.bound_G.theta_bar);
    double margin = cc.bound_M.margin;
    r.number("margin", margin);
    for (core::ProjectionBound* b : {&cc.bound_M, &cc.bound_C, &cc.bound_F, &cc.bound_G}) b->margin = margin;
    r.reject_unknown();
  }
  {
    core::ControllerConfig<2>& cc = c.controller;
    TableReader r(root["options"].as_table(), "options", source);
    r.choice("algebraic_loop", cc.algebraic_loop,
             {{"previous_tick", core::AlgebraicLoop::previous_tick},
              {"fixed_point", core::AlgebraicLoop::fixed_point},
              {"exact_solve", core::AlgebraicLoop::exact_solve}});
    r.integer("fixed_point_iterations", cc.fixed_point_iterations, 1, 100);
    r.choice("scalar_terms", cc.scalar_terms,
             {{"ones_vector", core::ScalarTerms::ones_vector}, {"scalar", core::ScalarTerms::scalar}});
    r.choice("sign", cc.sign, {{"exact", core::SignFunction::exact}, {"smooth", core::SignFunction::smooth}});
    r.number("sign_epsilon", cc.sign_epsilon);
    r.choice("regressor_norm", cc.regressor_norm,
             {{"induced_2", core::RegressorNorm::induced_2}, {"frobenius", core::RegressorNorm::frobenius}});
    r.boolean("gravity_net", cc.gravity_net);
    r.boolean("shadow_prediction_error", cc.shadow_prediction_error);
    r.boolean("prediction_error_feedback", cc.prediction_error_feedback);
    r.boolean("monitor_loop_gain", cc.monitor_loop_gain);
    r.number("sigma_modification", cc.sigma_modification);
    r.reject_unknown();
  }
  {
    sim::TwoLinkParameters& p = c.plant;
    TableReader r(root["plant"].as_table(), "plant", source);
    r.number("p1", p.p1);
    r.number("p2", p.p2);
    r.number("p3", p.p3);
    r.number("fd1", p.fd1);
    r.number("fd2", p.fd2);
    r.number("fs1", p.fs1);
    r.number("fs2", p.fs2);
    r.number("g1", p.g1);
    r.number("g2", p.g2);
    r.reject_unknown();
  }
  {
    SimulationOptions& s = c.simulation;
    TableReader r(root["simulation"].as_table(), "simulation", source);
    r.number("duration", s.duration);
    r.number("rate", s.rate);
    r.boolean("noise", s.noise);
    r.number("snr_db", s.snr_db);
    r.integer("plant_substeps", s.plant_substeps, 1, 1000);
    r.numbers<2>("q0", s.q0);
    r.numbers<2>("qd0", s.qd0);
    r.boolean("literal_typo", s.literal_typo);
    r.number("qdd_average_window", s.qdd_average_window);
    r.number("weight_init_bound", s.weight_init_bound);
    r.reject_unknown();
  }
  return c;
}

RuntimeConfig read_config_file(const std::filesystem::path& file, const RuntimeConfig& base) {
  return read_config(read_text_file(file), file.string(), base);
}

RuntimeConfig load_config(const std::filesystem::path& file, const RuntimeConfig& base) {
  return parse_config(read_text_file(file), file.string(), base);
}

void validate(const RuntimeConfig& c, const std::string& source) {
  if (const core::ConfigIssue issue = core::validate(c.controller))
    bad(source, issue.field, issue.value, issue.allowed);

  const sim::TwoLinkParameters& p = c.plant;
  check_range(kInertiaRange, p.p1, source, "plant.p1");
  check_range(kInertiaRange, p.p2, source, "plant.p2");
  check_range(kCouplingRange, p.p3, source, "plant.p3");
  // det M(q) = p1 p2 - p2^2 - p3^2 cos^2 q2: positive for every q iff p3^2 < p2 (p1 - p2).
  if (!(p.p3 * p.p3 < p.p2 * (p.p1 - p.p2)))
    bad(source, "plant.p3", p.p3,
        "p3^2 < p2 (p1 - p2) = " + format_double(p.p2 * (p.p1 - p.p2)) + " (M(q) positive definite)");
  check_range(kViscousRange, p.fd1, source, "plant.fd1");
  check_range(kViscousRange, p.fd2, source, "plant.fd2");
  check_range(kCoulombRange, p.fs1, source, "plant.fs1");
  check_range(kCoulombRange, p.fs2, source, "plant.fs2");
  check_range(kGravityRange, p.g1, source, "plant.g1");
  check_range(kGravityRange, p.g2, source, "plant.g2");

  const SimulationOptions& s = c.simulation;
  check_range(kSimDurationRange, s.duration, source, "simulation.duration");
  check_range(kSimRateRange, s.rate, source, "simulation.rate");
  if (!(s.duration * s.rate >= 1.0 && s.duration * s.rate <= 1e9))
    bad(source, "simulation.duration", s.duration,
        "duration * rate in [1, 1e9] ticks (rate " + format_double(s.rate) + " Hz)");
  check_range(kSnrDbRange, s.snr_db, source, "simulation.snr_db");
  if (s.plant_substeps < 1 || s.plant_substeps > 1000)
    bad(source, "simulation.plant_substeps", s.plant_substeps, "an integer in [1, 1000]");
  for (double v : s.q0) check_range(kAngleRange, v, source, "simulation.q0");
  for (double v : s.qd0) check_range(kAngularVelocityRange, v, source, "simulation.qd0");
  check_range(kAverageWindowRange, s.qdd_average_window, source, "simulation.qdd_average_window");
  check_range(kWeightInitBoundRange, s.weight_init_bound, source, "simulation.weight_init_bound");
}

}  // namespace sslbpinn::firmware
