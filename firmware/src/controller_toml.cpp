// SPDX-License-Identifier: Apache-2.0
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
#include <limits>
#include <span>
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
constexpr ValueRange kLinkMassRange{0.0, 1e4, true, "kg"};
constexpr ValueRange kLinkLengthRange{0.0, 100.0, true, "m"};
constexpr ValueRange kLinkInertiaRange{0.0, 1e4, true, "kg m^2"};
constexpr ValueRange kApproachVelocityRange{0.0, 100.0, true, "rad/s"};
constexpr ValueRange kApproachAccelerationRange{0.0, 1000.0, true, "rad/s^2"};
constexpr ValueRange kStreamTimeoutRange{0.0, 10.0, true, "s"};
constexpr ValueRange kStreamDelayRange{0.0, 1.0, false, "s"};

constexpr const char* kTwoLinkKeys[] = {"p1", "p2", "p3", "fd1", "fd2", "fs1", "fs2", "g1", "g2"};
constexpr const char* kPlanarKeys[] = {"links", "mass", "length", "com", "inertia", "viscous", "coulomb"};

// [plant]: the model, then its own keys; a key of the other model is an error that says so.
void read_plant(const toml::table* t, const std::string& source, sim::ArmModelConfig& out) {
  TableReader r(t, "plant", source);
  r.choice("model", out.kind, {{"two-link", sim::ArmModelKind::two_link}, {"planar", sim::ArmModelKind::planar}});
  const bool planar = out.kind == sim::ArmModelKind::planar;
  const std::span<const char* const> others = planar ? std::span<const char* const>(kTwoLinkKeys)
                                                     : std::span<const char* const>(kPlanarKeys);
  for (const char* k : others)
    if (r.has(k))
      throw ConfigError(source, std::string("plant.") + k, node_text(*t->get(k)),
                        std::string("only with plant.model = ") + (planar ? "\"two-link\"" : "\"planar\"") +
                            " (plant.model is " + (planar ? "\"planar\"" : "\"two-link\"") + ")");
  if (!planar) {
    sim::TwoLinkParameters& p = out.two_link;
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
    return;
  }
  int links = 0;
  r.integer("links", links, 1, kMaxConfigJoints);
  if (links == 0)
    throw ConfigError(source, "plant.links", "missing",
                      "an integer in [1, " + std::to_string(kMaxConfigJoints) + "] (plant.model = \"planar\")");
  std::vector<double> lists[6];
  const char* const names[6] = {"mass", "length", "com", "inertia", "viscous", "coulomb"};
  for (std::size_t i = 0; i < 6; ++i) {
    r.number_list(names[i], lists[i], kMaxConfigJoints);
    const bool optional = i >= 4;  // friction defaults to none
    if (lists[i].empty() && optional) lists[i].assign(static_cast<std::size_t>(links), 0.0);
    if (lists[i].size() != static_cast<std::size_t>(links))
      throw ConfigError(source, std::string("plant.") + names[i],
                        lists[i].empty() ? std::string("missing") : std::to_string(lists[i].size()) + " values",
                        "an array of plant.links = " + std::to_string(links) + " numbers, one per link");
  }
  r.reject_unknown();
  out.links.assign(static_cast<std::size_t>(links), sim::PlanarLink{});
  for (std::size_t j = 0; j < out.links.size(); ++j)
    out.links[j] = {lists[0][j], lists[1][j], lists[2][j], lists[3][j], lists[4][j], lists[5][j]};
}

// A per-joint list: empty (the default) or one entry per joint.
void check_count(const std::vector<double>& v, int joints, const std::string& source, const char* key) {
  if (v.empty() || v.size() == static_cast<std::size_t>(joints)) return;
  std::string shown = "[";
  for (double x : v) shown += (shown.size() > 1 ? ", " : "") + format_double(x);
  throw ConfigError(source, key, shown + "] (" + std::to_string(v.size()) + " values)",
                    "an array of " + std::to_string(joints) + " numbers, one per joint");
}


// A per-joint number list that may also be written as one number for every joint.
void number_or_list(TableReader& r, const toml::table* t, const char* key, std::vector<double>& out) {
  if (t != nullptr) {
    if (const toml::node* n = t->get(key); n != nullptr && (n->is_floating_point() || n->is_integer())) {
      double v = 0.0;
      r.number(key, v);
      out.assign(1, v);
      return;
    }
  }
  r.number_list(key, out, kMaxConfigJoints);
}

// An array of per-joint number lists (multisine): one list (possibly empty) per joint.
std::vector<std::vector<double>> list_of_lists(const toml::node& n, const char* key, const std::string& source) {
  const std::string allowed = "an array of 1 to " + std::to_string(kMaxConfigJoints) +
                              " arrays of at most 64 numbers (one per joint, e.g. [[0.2, 0.1], [0.3]])";
  const toml::array* a = n.as_array();
  if (a == nullptr || a->empty() || a->size() > static_cast<std::size_t>(kMaxConfigJoints))
    throw ConfigError(source, std::string("trajectory.") + key, node_text(n), allowed);
  std::vector<std::vector<double>> out;
  for (const toml::node& row : *a) {
    const toml::array* ra = row.as_array();
    if (ra == nullptr || ra->size() > 64) throw ConfigError(source, std::string("trajectory.") + key, node_text(n), allowed);
    std::vector<double> v;
    for (const toml::node& e : *ra) {
      const std::optional<double> x = detail::number_of(e);
      if (!x) throw ConfigError(source, std::string("trajectory.") + key, node_text(n), allowed);
      v.push_back(*x);
    }
    out.push_back(std::move(v));
  }
  return out;
}

// [trajectory] (trajectory_config.hpp). Per-source checks against the joints (counts, limits,
// times) are make_trajectory's, at load.
void read_trajectory(const toml::table* t, const std::string& source, TrajectoryConfig& out) {
  TableReader r(t, "trajectory", source);
  r.choice("source", out.source,
           {{"paper", TrajectorySource::paper},
            {"hold", TrajectorySource::hold},
            {"waypoints", TrajectorySource::waypoints},
            {"csv", TrajectorySource::csv},
            {"multisine", TrajectorySource::multisine},
            {"stream", TrajectorySource::stream}});
  r.boolean("literal_typo", out.literal_typo);
  if (r.has("approach")) {
    bool approach = true;
    r.boolean("approach", approach);
    out.approach = approach;
  } else {
    (void)r.node("approach");  // listed among the known keys
  }
  number_or_list(r, t, "approach_velocity", out.approach_velocity);
  number_or_list(r, t, "approach_acceleration", out.approach_acceleration);
  if (r.has("file")) out.base_dir = std::filesystem::path(source).parent_path();  // relative to the configuration
  r.text("file", out.file);
  r.choice("after_end", out.after_end, {{"hold", AfterEnd::hold}, {"loop", AfterEnd::loop}});
  r.number_list("centre", out.centre, kMaxConfigJoints);
  if (const toml::node* n = r.node("amplitudes")) out.amplitudes = list_of_lists(*n, "amplitudes", source);
  if (const toml::node* n = r.node("frequencies")) out.frequencies = list_of_lists(*n, "frequencies", source);
  if (const toml::node* n = r.node("phases")) out.phases = list_of_lists(*n, "phases", source);
  r.text("udp", out.udp);
  r.number("stream_timeout", out.stream_timeout);
  r.number("stream_delay", out.stream_delay);
  if (const toml::node* n = r.node("waypoints")) {
    const toml::array* a = n->as_array();
    const std::string allowed = "an array of 1 to 10000 tables {t = seconds, q = [one per joint], qd = [optional]}";
    if (a == nullptr || a->empty() || a->size() > 10000 || !a->is_array_of_tables())
      throw ConfigError(source, "trajectory.waypoints", node_text(*n), allowed);
    out.waypoints.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string name = "trajectory.waypoints[" + std::to_string(i + 1) + "]";
      Waypoint w;
      w.t = std::numeric_limits<double>::quiet_NaN();
      TableReader wr((*a)[i].as_table(), name, source);
      wr.number("t", w.t);
      wr.number_list("q", w.q, kMaxConfigJoints);
      wr.number_list("qd", w.qd, kMaxConfigJoints);
      wr.reject_unknown();
      if (std::isnan(w.t)) throw ConfigError(source, name + ".t", "missing", "the arrival time [s] from the trajectory's start");
      if (w.q.empty()) throw ConfigError(source, name + ".q", "missing", "one position [rad] per joint");
      out.waypoints.push_back(std::move(w));
    }
  }
  r.reject_unknown();
}
}  // namespace

std::string_view to_string(sim::ArmModelKind k) noexcept {
  return k == sim::ArmModelKind::two_link ? "two-link" : "planar";
}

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

std::string_view to_string(TrajectorySource v) noexcept {
  switch (v) {
    case TrajectorySource::paper: return "paper";
    case TrajectorySource::hold: return "hold";
    case TrajectorySource::waypoints: return "waypoints";
    case TrajectorySource::csv: return "csv";
    case TrajectorySource::multisine: return "multisine";
    case TrajectorySource::stream: return "stream";
  }
  return "?";
}

std::string_view to_string(AfterEnd v) noexcept { return v == AfterEnd::hold ? "hold" : "loop"; }
std::string_view to_string(core::BiasNode v) noexcept { return v == core::BiasNode::appended ? "appended" : "inside"; }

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
  static const char* const kTables[] = {"gains",      "projection", "options", "network",
                                        "plant",      "simulation", "trajectory", "weights"};
  for (auto&& [k, v] : root) {
    bool known = false;
    for (const char* t : kTables) known = known || k.str() == t;
    if (!known || !v.is_table())
      throw ConfigError(source, std::string(k.str()), node_text(v),
                        "the tables [gains], [projection], [options], [network], [plant], [simulation], [trajectory], "
                        "[weights]");
  }

  RuntimeConfig c = base;
  {
    core::ScalarGains& g = c.controller.gains;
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
    r.number_list("xi", c.controller.xi, kMaxConfigJoints);
    r.reject_unknown();
  }
  {
    ControllerSettings& cc = c.controller;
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
    ControllerSettings& cc = c.controller;
    TableReader r(root["options"].as_table(), "options", source);
    r.choice("algebraic_loop", cc.algebraic_loop,
             {{"previous_tick", core::AlgebraicLoop::previous_tick},
              {"fixed_point", core::AlgebraicLoop::fixed_point},
              {"exact_solve", core::AlgebraicLoop::exact_solve}});
    r.integer("fixed_point_iterations", cc.fixed_point_iterations, 1, 100);
    r.choice("scalar_terms", cc.scalar_terms,
             {{"ones_vector", core::ScalarTerms::ones_vector}, {"scalar", core::ScalarTerms::scalar}});
    // options.sign is the deprecated name of options.sign_function (a joint's sign is its direction).
    const char* sign_key = r.has("sign") && !r.has("sign_function") ? "sign" : "sign_function";
    if (r.has("sign") && r.has("sign_function"))
      throw ConfigError(source, "options.sign", detail::node_text(*root["options"].as_table()->get("sign")),
                        "options.sign_function alone (options.sign is its deprecated name)");
    r.choice(sign_key, cc.sign, {{"exact", core::SignFunction::exact}, {"smooth", core::SignFunction::smooth}});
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
    NetworkShape& n = c.controller.network;
    TableReader r(root["network"].as_table(), "network", source);
    r.choice("bias", n.bias, {{"appended", core::BiasNode::appended}, {"inside", core::BiasNode::inside}});
    r.integer("width", n.width, 2, 1000);
    r.reject_unknown();
  }
  read_plant(root["plant"].as_table(), source, c.plant);
  {
    SimulationOptions& s = c.simulation;
    TableReader r(root["simulation"].as_table(), "simulation", source);
    r.number("duration", s.duration);
    r.number("rate", s.rate);
    r.boolean("noise", s.noise);
    r.number("snr_db", s.snr_db);
    r.integer("plant_substeps", s.plant_substeps, 1, 1000);
    r.number_list("q0", s.q0, kMaxConfigJoints);
    r.number_list("qd0", s.qd0, kMaxConfigJoints);
    // Deprecated name of trajectory.literal_typo.
    if (r.has("literal_typo") && root["trajectory"].as_table() != nullptr &&
        root["trajectory"].as_table()->get("literal_typo") != nullptr)
      throw ConfigError(source, "simulation.literal_typo",
                        detail::node_text(*root["simulation"].as_table()->get("literal_typo")),
                        "trajectory.literal_typo alone (simulation.literal_typo is its deprecated name)");
    r.boolean("literal_typo", c.trajectory.literal_typo);
    r.number("qdd_average_window", s.qdd_average_window);
    // Deprecated name of weights.init_bound, the key sslbpinn-fw has.
    if (r.has("weight_init_bound") && root["weights"].as_table() != nullptr &&
        root["weights"].as_table()->get("init_bound") != nullptr)
      throw ConfigError(source, "simulation.weight_init_bound",
                        detail::node_text(*root["simulation"].as_table()->get("weight_init_bound")),
                        "weights.init_bound alone (simulation.weight_init_bound is its deprecated name)");
    r.number("weight_init_bound", s.weight_init_bound);
    r.reject_unknown();
  }
  read_trajectory(root["trajectory"].as_table(), source, c.trajectory);
  {
    TableReader r(root["weights"].as_table(), "weights", source);
    r.number("init_bound", c.simulation.weight_init_bound);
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

void validate_plant(const sim::ArmModelConfig& plant, const std::string& source) {
  if (plant.kind == sim::ArmModelKind::planar) {
    for (std::size_t j = 0; j < plant.links.size(); ++j) {
      const sim::PlanarLink& l = plant.links[j];
      const auto key = [&](const char* k) { return "plant." + std::string(k) + "[" + std::to_string(j) + "]"; };
      check_range(kLinkMassRange, l.mass, source, key("mass"));
      check_range(kLinkLengthRange, l.length, source, key("length"));
      if (!(l.com >= 0.0 && l.com <= l.length))
        bad(source, key("com"), l.com, "a number in [0, length = " + format_double(l.length) + "] [m]");
      // With every inertia positive M(q) is positive definite for every q.
      check_range(kLinkInertiaRange, l.inertia, source, key("inertia"));
      check_range(kViscousRange, l.viscous, source, key("viscous"));
      check_range(kCoulombRange, l.coulomb, source, key("coulomb"));
    }
    return;
  }
  const sim::TwoLinkParameters& p = plant.two_link;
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
}

void validate(const RuntimeConfig& c, const std::string& source) { validate(c, source, c.plant.joints()); }

void validate(const RuntimeConfig& c, const std::string& source, int joints) {
  if (const core::ConfigIssue issue = core::validate(c.controller, c.controller.gains))
    bad(source, issue.field, issue.value, issue.allowed);
  check_count(c.controller.xi, joints, source, "gains.xi");
  for (double xi : c.controller.xi)
    if (const core::ConfigIssue issue = core::validate_xi(xi)) bad(source, issue.field, issue.value, issue.allowed);
  const NetworkShape& net = c.controller.network;
  if (!width_compiled(net.width)) bad(source, "network.width", net.width, "7, 16 or 32 (the widths compiled)");
  if (!shape_compiled(net, joints)) {
    const bool width_differs = net.width != NetworkShape{}.width;
    throw ConfigError(
        source, width_differs ? "network.width" : "network.bias",
        width_differs ? std::to_string(net.width) : '"' + std::string(to_string(net.bias)) + '"',
        kOtherShapesBuilt
            ? "with " + std::to_string(joints) + " joints only the paper's shape (width 7, bias \"appended\"); widths "
              "7, 16, 32 with bias \"appended\" or \"inside\" are compiled for " + std::to_string(kShapedJoints) + " joints"
            : std::string("the paper's shape (width 7, bias \"appended\"): this build has no other "
                          "(-DSSLBPINN_NETWORK_SHAPES=ON compiles them)"));
  }
  validate_plant(c.plant, source);

  const SimulationOptions& s = c.simulation;
  check_range(kSimDurationRange, s.duration, source, "simulation.duration");
  check_range(kSimRateRange, s.rate, source, "simulation.rate");
  if (!(s.duration * s.rate >= 1.0 && s.duration * s.rate <= 1e9))
    bad(source, "simulation.duration", s.duration,
        "duration * rate in [1, 1e9] ticks (rate " + format_double(s.rate) + " Hz)");
  check_range(kSnrDbRange, s.snr_db, source, "simulation.snr_db");
  if (s.plant_substeps < 1 || s.plant_substeps > 1000)
    bad(source, "simulation.plant_substeps", s.plant_substeps, "an integer in [1, 1000]");
  check_count(s.q0, joints, source, "simulation.q0");
  check_count(s.qd0, joints, source, "simulation.qd0");
  for (double v : s.q0) check_range(kAngleRange, v, source, "simulation.q0");
  for (double v : s.qd0) check_range(kAngularVelocityRange, v, source, "simulation.qd0");
  check_range(kAverageWindowRange, s.qdd_average_window, source, "simulation.qdd_average_window");
  check_range(kWeightInitBoundRange, s.weight_init_bound, source, "weights.init_bound");

  const TrajectoryConfig& t = c.trajectory;
  // One number for every joint, or one per joint.
  if (t.approach_velocity.size() > 1) check_count(t.approach_velocity, joints, source, "trajectory.approach_velocity");
  for (double v : t.approach_velocity) check_range(kApproachVelocityRange, v, source, "trajectory.approach_velocity");
  if (t.approach_acceleration.size() > 1)
    check_count(t.approach_acceleration, joints, source, "trajectory.approach_acceleration");
  for (double v : t.approach_acceleration)
    check_range(kApproachAccelerationRange, v, source, "trajectory.approach_acceleration");
  check_range(kStreamTimeoutRange, t.stream_timeout, source, "trajectory.stream_timeout");
  check_range(kStreamDelayRange, t.stream_delay, source, "trajectory.stream_delay");
  if (t.source == TrajectorySource::csv && t.file.empty())
    throw ConfigError(source, "trajectory.file", "missing", "the CSV file of t, q_1 .. q_N rows (source = \"csv\")");
}

}  // namespace sslbpinn::firmware
