// SPDX-License-Identifier: Apache-2.0
// Reads and writes the [weights] table, checking every array's length and every value.
#include "sslbpinn/firmware/weights_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include <toml++/toml.h>

#include "sslbpinn/firmware/controller_toml.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "toml_reader.hpp"

namespace sslbpinn::firmware {
namespace {

// %.17g round-trips every double; a trailing ".0" keeps integral values TOML floats.
void append_double(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  if (std::isinf(v)) {
    out += v > 0 ? "inf" : "-inf";
    return;
  }
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out += buf;
  if (std::string_view(buf).find_first_of(".eE") == std::string_view::npos) out += ".0";
}

void append_array(std::string& out, const char* name, const std::vector<double>& v) {
  out += name;
  out += " = [";
  for (std::size_t i = 0; i < v.size(); ++i) {
    out += (i % 4 == 0) ? "\n  " : " ";
    append_double(out, v[i]);
    out += ",";
  }
  out += "\n]\n";
}

std::string describe(const toml::node& n) {
  if (n.is_array()) return "an array of " + std::to_string(n.as_array()->size()) + " values";
  if (n.is_table()) return "a table";
  if (const auto* f = n.as_floating_point()) return format_double(f->get());
  if (const auto* str = n.as_string()) return '"' + str->get() + '"';
  std::ostringstream s;
  n.visit([&s](const auto& v) { s << v; });
  return s.str();
}

std::vector<double> read_array(const toml::table& weights, const char* name, std::size_t count,
                               const std::string& source) {
  const std::string key = std::string("weights.") + name;
  const std::string allowed = "an array of exactly " + std::to_string(count) + " finite numbers (kappa_" +
                              name + ", theta order)";
  const toml::node* n = weights.get(name);
  if (n == nullptr) throw ConfigError(source, key, "missing", allowed);
  const toml::array* a = n->as_array();
  if (a == nullptr || a->size() != count) throw ConfigError(source, key, describe(*n), allowed);
  std::vector<double> out(count);
  for (std::size_t i = 0; i < count; ++i) {
    const toml::node& e = (*a)[i];
    double v = 0.0;
    if (const auto* f = e.as_floating_point()) {
      v = f->get();
    } else if (const auto* in = e.as_integer()) {
      v = static_cast<double>(in->get());
    } else {
      throw ConfigError(source, key + "[" + std::to_string(i) + "]", describe(e), "a finite number");
    }
    if (!std::isfinite(v))
      throw ConfigError(source, key + "[" + std::to_string(i) + "]", format_double(v), "a finite number");
    out[i] = v;
  }
  return out;
}

}  // namespace

std::string format_weights(const WeightSet& w, std::string_view comment) {
  std::string out;
  std::size_t start = 0;
  while (start < comment.size()) {
    const std::size_t end = std::min(comment.find('\n', start), comment.size());
    out += "# ";
    out += comment.substr(start, end - start);
    out += "\n";
    start = end + 1;
  }
  out += "# theta = [vec(v_0); ...; vec(v_k)] of each network, column-major (core::TanhNet order).\n";
  out += "[weights]\n";
  append_array(out, "M", w.M);
  append_array(out, "C", w.C);
  append_array(out, "F", w.F);
  if (!w.G.empty()) append_array(out, "G", w.G);
  return out;
}

void write_weights(const std::filesystem::path& file, const WeightSet& w, std::string_view comment) {
  write_file_atomically(file, format_weights(w, comment));
}

WeightSet parse_weights(std::string_view text, const std::string& source, const WeightCounts& expected) {
  const toml::table root = detail::parse_document(text, source);
  for (auto&& [k, v] : root)
    if (k.str() != "weights")
      throw ConfigError(source, std::string(k.str()), describe(v), "only the table [weights]");
  const toml::table* t = root["weights"].as_table();
  if (t == nullptr)
    throw ConfigError(source, "weights", "missing", "a table [weights] with arrays M, C, F" +
                                                         std::string(expected.G > 0 ? ", G" : ""));
  for (auto&& [k, v] : *t) {
    const std::string_view key = k.str();
    const bool known = key == "M" || key == "C" || key == "F" || (key == "G" && expected.G > 0);
    if (!known)
      throw ConfigError(source, "weights." + std::string(key), describe(v),
                        expected.G > 0 ? "the arrays M, C, F, G"
                                       : "the arrays M, C, F (G only with options.gravity_net = true)");
  }
  WeightSet w;
  w.M = read_array(*t, "M", expected.M, source);
  w.C = read_array(*t, "C", expected.C, source);
  w.F = read_array(*t, "F", expected.F, source);
  if (expected.G > 0) w.G = read_array(*t, "G", expected.G, source);
  return w;
}

WeightSet read_weights(const std::filesystem::path& file, const WeightCounts& expected) {
  return parse_weights(read_text_file(file, kMaxWeightsFileBytes), file.string(), expected);
}

void check_within_projection(const WeightSet& w, const core::ControllerOptions& controller,
                             const std::string& source) {
  struct Net {
    const char* name;
    const std::vector<double>* theta;
    double bar;
  };
  const Net nets[] = {{"M", &w.M, controller.bound_M.theta_bar},
                      {"C", &w.C, controller.bound_C.theta_bar},
                      {"F", &w.F, controller.bound_F.theta_bar},
                      {"G", &w.G, controller.gravity_net ? controller.bound_G.theta_bar : 0.0}};
  for (const Net& n : nets) {
    if (n.bar == 0.0) continue;  // no G network
    const std::string key = std::string("weights.") + n.name;
    // The norm scaled by the largest entry, so that values near 1e308 do not overflow to inf.
    double largest = 0.0;
    for (std::size_t i = 0; i < n.theta->size(); ++i) {
      const double v = (*n.theta)[i];
      if (!std::isfinite(v))
        throw ConfigError(source, key + "[" + std::to_string(i) + "]", format_double(v), "a finite number");
      largest = std::max(largest, std::abs(v));
    }
    double sum = 0.0;
    if (largest > 0.0)
      for (double v : *n.theta) sum += (v / largest) * (v / largest);
    const double norm = largest * std::sqrt(sum);
    if (!(norm <= n.bar * (1.0 + 1e-12)))
      throw ConfigError(source, key,
                        "|theta_" + std::string(n.name) + "| = " + format_double(norm) + " (norm of " +
                            std::to_string(n.theta->size()) + " values)",
                        "|theta_" + std::string(n.name) + "| <= projection.theta_bar_" + n.name + " = " +
                            format_double(n.bar) + ", the ball the controller's projection keeps the weights in");
  }
}

WeightCounts weight_counts(int joints, bool gravity_net, const NetworkShape& shape) noexcept {
  if (joints < 1 || joints > kMaxConfigJoints) return {};
  const int n = joints;
  const auto kappa = [&](int in, int out) { return static_cast<std::size_t>(network_params(shape, in, out)); };
  // The controller's nets: q -> vec(M), [q; qd] -> vec(C), qd -> F, q -> G (core/controller.hpp).
  return {kappa(n, n * n), kappa(2 * n, n * n), kappa(n, n), gravity_net ? kappa(n, n) : std::size_t{0}};
}

WeightCounts weight_counts(int joints, bool gravity_net) noexcept {
  return weight_counts(joints, gravity_net, NetworkShape{});
}

WeightSet draw_initial_weights(std::uint64_t seed, double bound, int joints, bool gravity_net) {
  return draw_initial_weights(seed, bound, joints, gravity_net, NetworkShape{});
}

WeightSet draw_initial_weights(std::uint64_t seed, double bound, int joints, bool gravity_net,
                               const NetworkShape& shape) {
  std::mt19937_64 rng(seed);
  const auto draw = [&](std::size_t n) {
    std::vector<double> v(n);
    for (double& x : v) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      x = -bound + 2.0 * bound * u;
    }
    return v;
  };
  const WeightCounts n = weight_counts(joints, true, shape);
  WeightSet w;
  w.M = draw(n.M);
  w.C = draw(n.C);
  w.F = draw(n.F);
  w.G = draw(n.G);
  if (!gravity_net) w.G.clear();
  return w;
}

}  // namespace sslbpinn::firmware
