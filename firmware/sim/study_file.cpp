// SPDX-License-Identifier: Apache-2.0
// Reading a study file and building its grid (toml++ for the file, the configuration's own parser
// for every value, so a study accepts exactly the keys and values a configuration file does).
#include "study_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "experiment.hpp"
#include "seeds.hpp"
#include "toml_reader.hpp"
#include "sslbpinn/firmware/weights_file.hpp"

namespace sslbpinn::simapp {
namespace {

namespace fs = std::filesystem;
using firmware::ConfigError;

constexpr std::size_t kMaxPoints = 100000;
constexpr std::size_t kMaxStudySeeds = 10000;  // 20000 runs a point: more than any interval needs

// The value as written (numbers in their shortest form); a string without its quotes.
std::string label_of(const toml::node& n) {
  if (const auto* s = n.as_string()) return s->get();
  if (const auto* f = n.as_floating_point()) return firmware::format_double(f->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (const toml::node& e : *a) out += (out.size() > 1 ? ", " : "") + label_of(e);
    return out + "]";
  }
  if (const auto* t = n.as_table()) {
    std::string out = "{";
    for (const auto& [k, v] : *t) out += (out.size() > 1 ? ", " : "") + std::string(k.str()) + " = " + label_of(v);
    return out + "}";
  }
  std::ostringstream os;
  n.visit([&os](const auto& v) { os << v; });
  return os.str();
}

// The configuration's own reader on a table (firmware/src/toml_reader.hpp), not a text printed from
// it: toml++ 3.3's printer is undefined for some floats in arrays (fw_config.cpp says which).
firmware::RuntimeConfig apply(const toml::table& t, const std::string& where, const firmware::RuntimeConfig& base) {
  return firmware::detail::read_config_tables(t, where, base);
}

std::optional<double> number_of(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

// FNV-1a, 64 bits: stable across builds and machines (std::hash is neither).
std::string hash_hex(std::string_view text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

struct Reader {
  std::string file;  // the study file, for messages

  [[noreturn]] void fail(const std::string& key, const std::string& value, const std::string& allowed) const {
    throw StudyError(file + ": " + key + " = " + firmware::shorten_echo(value) + "; allowed: " + allowed);
  }
  void only_keys(const toml::table& t, const std::string& where, std::initializer_list<std::string_view> keys) const {
    for (const auto& [k, v] : t) {
      if (std::find(keys.begin(), keys.end(), k.str()) != keys.end()) continue;
      std::string allowed;
      for (std::string_view a : keys) allowed += (allowed.empty() ? "" : ", ") + std::string(a);
      fail(where + std::string(k.str()), label_of(v), "the keys " + allowed + " (unknown key)");
    }
  }
};

// The table that sets dotted keys to values ({simulation = {rate = 500}}) and its text for the id.
toml::table setting(const std::vector<std::string>& keys, const std::vector<const toml::node*>& values,
                    std::string& text) {
  toml::table root;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string& key = keys[i];
    toml::table* t = &root;
    std::size_t start = 0;
    for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1) {
      toml::node& next = t->emplace<toml::table>(key.substr(start, dot - start)).first->second;
      if (!next.is_table()) break;  // a key set as a value and as a table: the configuration refuses it
      t = next.as_table();
    }
    t->insert_or_assign(key.substr(start), *values[i]);
    text += key + " = " + label_of(*values[i]) + '\n';
  }
  return root;
}

bool valid_key(const std::string& key) {
  if (key.empty() || key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) return false;
  return std::all_of(key.begin(), key.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'; });
}

constexpr const char* kPresetKey = "preset";

// The pseudo-key preset: "model" (the plant as configured) or "paper-levels" (no Coulomb friction).
firmware::RuntimeConfig apply_preset(firmware::RuntimeConfig cfg, const std::string& value, const std::string& where) {
  if (value == "paper-levels") {
    if (cfg.plant.kind != sim::ArmModelKind::two_link)
      throw StudyError(where + ": preset = \"paper-levels\" needs the paper's two-link arm (plant.model = \"two-link\"), not "
                       "plant.model = \"" + std::string(firmware::to_string(cfg.plant.kind)) + "\"");
    cfg.plant.two_link.fs1 = cfg.plant.two_link.fs2 = 0.0;
  }
  return cfg;
}

// An axis and, per value, the table its value sets (empty for the preset).
struct AxisTables {
  StudyAxis axis;
  std::vector<toml::table> tables;
};

AxisTables read_axis(const Reader& rd, const toml::table& t, std::size_t number) {
  const std::string where = "axis[" + std::to_string(number) + "].";
  rd.only_keys(t, where, {"key", "keys", "values", "name", "x"});
  StudyAxis a;
  const toml::node* key = t.get("key");
  const toml::node* keys = t.get("keys");
  if ((key == nullptr) == (keys == nullptr))
    rd.fail(where + "key", key ? label_of(*key) : "(missing)", "one of key = \"table.key\" or keys = [\"...\", ...]");
  if (key != nullptr) {
    if (!key->is_string()) rd.fail(where + "key", label_of(*key), "a string such as \"simulation.rate\"");
    a.keys.push_back(key->as_string()->get());
  } else {
    const toml::array* arr = keys->as_array();
    if (arr == nullptr || arr->empty()) rd.fail(where + "keys", label_of(*keys), "a non-empty list of strings");
    for (const toml::node& k : *arr) {
      if (!k.is_string()) rd.fail(where + "keys", label_of(*keys), "a non-empty list of strings");
      a.keys.push_back(k.as_string()->get());
    }
  }
  for (const std::string& k : a.keys) {
    if (!valid_key(k)) rd.fail(where + "key", '"' + k + '"', "a dotted configuration key such as \"gains.gamma1\"");
    if (k == kPresetKey && a.keys.size() > 1)
      rd.fail(where + "keys", '"' + k + '"', "preset alone on its axis (key = \"preset\")");
  }
  a.name = a.keys.front();
  for (std::size_t i = 1; i < a.keys.size(); ++i) a.name += "+" + a.keys[i];
  if (const toml::node* n = t.get("name")) {
    if (!n->is_string() || n->as_string()->get().empty()) rd.fail(where + "name", label_of(*n), "a non-empty string");
    a.name = n->as_string()->get();
  }
  const toml::node* values = t.get("values");
  const toml::array* vals = values ? values->as_array() : nullptr;
  if (vals == nullptr) rd.fail(where + "values", values ? label_of(*values) : "(missing)", "a list of the axis's values");
  if (vals->empty()) rd.fail("axis " + a.name + ": values", "[]", "at least one value (an empty axis has no runs)");
  std::set<std::string> seen;
  std::vector<toml::table> tables;
  for (const toml::node& v : *vals) {
    std::string label = label_of(v), text;
    if (a.keys.size() == 1 && a.keys[0] == kPresetKey) {
      if (!v.is_string() || (v.as_string()->get() != "model" && v.as_string()->get() != "paper-levels"))
        rd.fail("axis " + a.name + ": value", label, "\"model\" or \"paper-levels\"");
      text = "preset = " + label + "\n";
      tables.emplace_back();
    } else if (a.keys.size() == 1) {
      tables.push_back(setting(a.keys, {&v}, text));
    } else {
      const toml::array* tuple = v.as_array();
      if (tuple == nullptr || tuple->size() != a.keys.size())
        rd.fail("axis " + a.name + ": value", label,
                "a list of " + std::to_string(a.keys.size()) + " values, one per key of keys");
      std::vector<const toml::node*> parts;
      for (const toml::node& e : *tuple) parts.push_back(&e);
      tables.push_back(setting(a.keys, parts, text));
    }
    if (!seen.insert(label).second) rd.fail("axis " + a.name + ": value", label, "each value once");
    a.labels.push_back(label);
    a.texts.push_back(text);
    const std::optional<double> x = a.keys.size() == 1 ? number_of(v) : std::nullopt;
    a.x.push_back(x ? *x : static_cast<double>(a.x.size()));
  }
  if (const toml::node* xs = t.get("x")) {
    const toml::array* arr = xs->as_array();
    if (arr == nullptr || arr->size() != vals->size())
      rd.fail("axis " + a.name + ": x", label_of(*xs), "a list of " + std::to_string(vals->size()) + " numbers, one per value");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::optional<double> x = number_of(*arr->get(i));
      if (!x) rd.fail("axis " + a.name + ": x", label_of(*xs), "numbers");
      a.x[i] = *x;
    }
  }
  return {std::move(a), std::move(tables)};
}

}  // namespace

std::string Study::describe(const StudyPoint& p) const {
  std::string out;
  for (std::size_t a = 0; a < axes.size(); ++a)
    out += (a ? ", " : "") + axes[a].name + " = " + axes[a].labels[p.values[a]];
  return out.empty() ? "the base configuration" : out;
}

void check_initial_weights(const firmware::RuntimeConfig& config, const std::vector<std::uint64_t>& seeds,
                           const std::string& source) {
  // Each entry of U(-b, b) is at most b: b sqrt(kappa) inside every ball means no draw can leave it.
  const auto& cc = config.controller;
  const firmware::WeightCounts n =
      firmware::weight_counts(config.plant.joints(), cc.gravity_net, cc.network);
  const double b = config.simulation.weight_init_bound;
  const auto inside = [&](std::size_t count, double bar) {
    return count == 0 || b * std::sqrt(static_cast<double>(count)) < bar;
  };
  if (inside(n.M, cc.bound_M.theta_bar) && inside(n.C, cc.bound_C.theta_bar) && inside(n.F, cc.bound_F.theta_bar) &&
      inside(n.G, cc.bound_G.theta_bar))
    return;
  for (std::uint64_t seed : seeds)
    firmware::check_within_projection(
        firmware::draw_initial_weights(seed, config.simulation.weight_init_bound, config.plant.joints(),
                                       config.controller.gravity_net, config.controller.network),
        config.controller,
        source + ": weights drawn U(-b, b) with weights.init_bound = b = " +
            firmware::format_double(config.simulation.weight_init_bound) + ", seed " + std::to_string(seed));
}

Study load_study(const fs::path& file) {
  std::string text;
  try {
    text = firmware::read_text_file(file);
  } catch (const ConfigError& e) {
    throw StudyError(e.what());
  }
  return parse_study(text, file);
}

Study parse_study(std::string_view text, const fs::path& file) {
  Study s;
  s.file = file;
  const std::string name = file.string();
  const Reader rd{name};
  toml::table doc;
  try {
    doc = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ": syntax error at line " << e.source().begin.line << ", column " << e.source().begin.column << ": "
       << e.description();
    throw StudyError(os.str());
  }
  rd.only_keys(doc, "", {"title", "base", "seeds", "methods", "diverged_e", "config", "axis", "plot"});

  s.title = file.stem().string();
  if (const toml::node* n = doc.get("title")) {
    if (!n->is_string()) rd.fail("title", label_of(*n), "a string");
    s.title = n->as_string()->get();
  }

  if (const toml::node* n = doc.get("diverged_e")) {
    const std::optional<double> v = number_of(*n);
    if (!v || !(*v > 0.0) || *v > 1e6) rd.fail("diverged_e", label_of(*n), "a number in (0, 1e6] rad");
    s.diverged_e = *v;
  }

  // The base configuration, then [config] on top of it: the text of both goes into every point's id.
  firmware::RuntimeConfig base;
  std::string id_text;
  try {
    if (const toml::node* n = doc.get("base")) {
      if (!n->is_string()) rd.fail("base", label_of(*n), "a configuration file, relative to the study file");
      fs::path p = n->as_string()->get();
      if (p.is_relative()) p = file.parent_path() / p;
      const std::string base_text = firmware::read_text_file(p);
      base = firmware::read_config(base_text, p.string());
      id_text += base_text;
    }
    id_text += '\x1f';
    if (const toml::node* n = doc.get("config")) {
      if (!n->is_table()) rd.fail("config", label_of(*n), "a table of configuration keys ([config.simulation] ...)");
      base = apply(*n->as_table(), name + " [config]", base);
      id_text += label_of(*n);
    }
  } catch (const ConfigError& e) {
    throw StudyError(e.what());
  }

  const toml::node* seeds = doc.get("seeds");
  if (seeds == nullptr) {
    s.seeds = parse_seeds("10");
  } else if (const auto* i = seeds->as_integer(); i != nullptr) {
    if (i->get() < 1 || i->get() > static_cast<std::int64_t>(kMaxStudySeeds))
      rd.fail("seeds", label_of(*seeds), "an integer N in [1, " + std::to_string(kMaxStudySeeds) +
                                             "] (seeds 0..N-1) or a list such as \"0-9\"");
    s.seeds = parse_seeds(std::to_string(i->get()));
  } else if (const auto* str = seeds->as_string(); str != nullptr) {
    try {
      s.seeds = parse_seeds(str->get());
    } catch (const std::invalid_argument& e) {
      throw StudyError(name + ": seeds: " + e.what());
    }
  } else {
    rd.fail("seeds", label_of(*seeds), "an integer N (seeds 0..N-1) or a string such as \"0-9\" or \"0,3,7-9\"");
  }
  if (s.seeds.size() > kMaxStudySeeds)
    rd.fail("seeds", label_of(*seeds), "at most " + std::to_string(kMaxStudySeeds) + " seeds");

  if (const toml::node* n = doc.get("methods")) {
    const toml::array* arr = n->as_array();
    bool ok = arr != nullptr && !arr->empty();
    bool ss = false, bl = false;
    if (ok)
      for (const toml::node& m : *arr) {
        const std::string v = m.is_string() ? m.as_string()->get() : "";
        if (v == "sslbpinn" && !ss) ss = true;
        else if (v == "baseline" && !bl) bl = true;
        else ok = false;
      }
    if (!ok) rd.fail("methods", label_of(*n), "a list of \"sslbpinn\" and/or \"baseline\", each once");
    if (ss) s.methods.push_back(core::Method::sslbpinn);
    if (bl) s.methods.push_back(core::Method::baseline);
  } else {
    s.methods = {core::Method::sslbpinn, core::Method::baseline};
  }

  std::vector<std::vector<toml::table>> axis_tables;
  if (const toml::node* n = doc.get("axis")) {
    const toml::array* arr = n->as_array();
    if (arr == nullptr || !arr->is_array_of_tables()) rd.fail("axis", label_of(*n), "[[axis]] tables");
    std::map<std::string, std::string> key_owner;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      AxisTables at = read_axis(rd, *arr->get(i)->as_table(), i + 1);
      StudyAxis& a = at.axis;
      for (const std::string& k : a.keys)
        if (const auto [it, fresh] = key_owner.emplace(k, a.name); !fresh)
          rd.fail("axis " + a.name + ": key", '"' + k + '"', "each key on one axis only (axis " + it->second + " has it)");
      for (const StudyAxis& b : s.axes)
        if (b.name == a.name) rd.fail("axis " + a.name + ": name", '"' + a.name + '"', "a name of its own");
      // Each value on its own, on the base: unknown keys, wrong types and integer ranges are named here.
      for (std::size_t v = 0; v < at.tables.size(); ++v) {
        const std::string where = name + ": axis " + a.name + " = " + a.labels[v];
        try {
          if (a.keys[0] != kPresetKey) (void)apply(at.tables[v], where, base);
        } catch (const ConfigError& e) {
          throw StudyError(e.what());
        }
      }
      s.axes.push_back(std::move(at.axis));
      axis_tables.push_back(std::move(at.tables));
    }
  }

  std::size_t total = 1;
  for (const StudyAxis& a : s.axes) {
    total *= a.labels.size();
    if (total > kMaxPoints)
      throw StudyError(name + ": the grid has more than " + std::to_string(kMaxPoints) + " points; allowed: at most " +
                       std::to_string(kMaxPoints));
  }
  // The initial weights depend on few keys: each distinct set is checked once over the seeds.
  std::set<std::string> weights_checked;
  std::vector<std::size_t> odometer(s.axes.size(), 0);
  for (std::size_t p = 0; p < total; ++p) {
    StudyPoint pt;
    pt.index = p;
    pt.values = odometer;
    const std::string where = name + " at " + s.describe(pt);
    std::string point_text = id_text;
    firmware::RuntimeConfig cfg = base;
    try {
      for (std::size_t a = 0; a < s.axes.size(); ++a) {
        const StudyAxis& ax = s.axes[a];
        const std::size_t v = odometer[a];
        point_text += '\x1f' + ax.texts[v];
        cfg = ax.keys[0] == kPresetKey ? apply_preset(cfg, ax.labels[v], where) : apply(axis_tables[a][v], where, cfg);
      }
      firmware::validate(cfg, where);
      check_trajectory(cfg, where);
      const auto& cc = cfg.controller;
      const std::string weights_key = firmware::format_double(cfg.simulation.weight_init_bound) + "/" +
                                      std::to_string(cfg.plant.joints()) + "/" + std::to_string(cc.gravity_net) + "/" +
                                      std::to_string(static_cast<int>(cc.network.bias)) + "/" +
                                      std::to_string(cc.network.width) + "/" +
                                      firmware::format_double(cc.bound_M.theta_bar) + "/" +
                                      firmware::format_double(cc.bound_C.theta_bar) + "/" +
                                      firmware::format_double(cc.bound_F.theta_bar) + "/" +
                                      firmware::format_double(cc.bound_G.theta_bar);
      if (weights_checked.insert(weights_key).second) check_initial_weights(cfg, s.seeds, where);
    } catch (const ConfigError& e) {
      throw StudyError(e.what());
    }
    pt.id = hash_hex(point_text);
    pt.config = std::move(cfg);
    s.points.push_back(std::move(pt));
    for (std::size_t a = s.axes.size(); a-- > 0;) {
      if (++odometer[a] < s.axes[a].labels.size()) break;
      odometer[a] = 0;
    }
  }
  std::map<std::string, std::size_t> by_id;
  for (const StudyPoint& p : s.points)
    if (const auto [it, fresh] = by_id.emplace(p.id, p.index); !fresh)
      throw StudyError(name + ": " + s.describe(s.points[it->second]) + " and " + s.describe(p) +
                       " are the same configuration text; allowed: points that differ");

  s.plot.x = s.axes.empty() ? std::string() : s.axes.front().name;
  s.plot.metrics = {"ftilde", "M", "C", "F"};
  if (const toml::node* n = doc.get("plot")) {
    const toml::table* t = n->as_table();
    if (t == nullptr) rd.fail("plot", label_of(*n), "a table");
    rd.only_keys(*t, "plot.", {"x", "log_x", "metrics"});
    if (const toml::node* x = t->get("x")) {
      const bool ok = x->is_string() && std::any_of(s.axes.begin(), s.axes.end(),
                                                     [&](const StudyAxis& a) { return a.name == x->as_string()->get(); });
      std::string names;
      for (const StudyAxis& a : s.axes) names += (names.empty() ? "" : ", ") + a.name;
      if (!ok) rd.fail("plot.x", label_of(*x), "the name of an axis (" + names + ")");
      s.plot.x = x->as_string()->get();
    }
    if (const toml::node* lx = t->get("log_x")) {
      if (!lx->is_boolean()) rd.fail("plot.log_x", label_of(*lx), "true or false");
      s.plot.log_x = lx->as_boolean()->get();
    }
    if (const toml::node* m = t->get("metrics")) {
      const toml::array* arr = m->as_array();
      std::string names;
      for (const firmware::RmsInfo& ri : firmware::kRmsInfo) names += (names.empty() ? "" : ", ") + std::string(ri.name);
      if (arr == nullptr || arr->empty()) rd.fail("plot.metrics", label_of(*m), "a non-empty list of " + names);
      s.plot.metrics.clear();
      for (const toml::node& e : *arr) {
        const bool ok = e.is_string() && std::any_of(firmware::kRmsInfo.begin(), firmware::kRmsInfo.end(),
                                                     [&](const firmware::RmsInfo& ri) { return ri.name == e.as_string()->get(); });
        if (!ok) rd.fail("plot.metrics", label_of(e), names);
        s.plot.metrics.push_back(e.as_string()->get());
      }
    }
  }
  return s;
}

std::vector<StudyRun> study_runs(const Study& s) {
  std::vector<StudyRun> runs;
  for (const StudyPoint& p : s.points)
    for (std::uint64_t seed : s.seeds)
      for (core::Method m : s.methods) runs.push_back({p.index, seed, m});
  return runs;
}

std::vector<StudyRun> shard_runs(const Study& s, unsigned shard, unsigned shards) {
  std::vector<StudyRun> all = study_runs(s), out;
  for (std::size_t i = shard - 1; i < all.size(); i += shards) out.push_back(all[i]);
  return out;
}

}  // namespace sslbpinn::simapp
