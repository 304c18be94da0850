// SPDX-License-Identifier: Apache-2.0
// The printed table, the summary JSON and the CSV files.
#include "report.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <ostream>

#include <nlohmann/json.hpp>

#include "seeds.hpp"
#include "statistics.hpp"
#include "sslbpinn/firmware/output_file.hpp"
#include "sslbpinn/firmware/tick_csv.hpp"
#include "sslbpinn/version.hpp"

namespace sslbpinn::simapp {
namespace {

using nlohmann::json;

std::string method_name(core::Method m) { return std::string(firmware::to_string(m)); }

// Outputs are written whole and renamed into place: a failed write leaves the previous file.
using firmware::AtomicFile;

// The paper's Table 1 and text (Section 5), for our rows; nullopt where it gives none.
struct PaperRow {
  std::optional<double> baseline, sslbpinn;
  int decimals = 3;  // as printed in the paper
};
PaperRow paper_value(Rms r) {
  switch (r) {
    case Rms::ftilde: return {3.781, 3.030};
    case Rms::M: return {1.271, 1.209};
    case Rms::C: return {6.469, 5.060};
    case Rms::F: return {6.187, 6.032};
    case Rms::Etilde: return {std::nullopt, 0.0048, 4};
    case Rms::e: return {0.0194, 0.0195, 4};
    case Rms::tau: return {7.350, 7.345};
    default: return {};
  }
}

std::vector<const RunResult*> runs_of(const Summary& s, core::Method m) {
  std::vector<const RunResult*> out;
  for (const RunResult& r : s.runs)
    if (r.method == m) out.push_back(&r);
  return out;
}

std::vector<double> column(const std::vector<const RunResult*>& runs, Rms r, bool per_entry) {
  std::vector<double> v;
  for (const RunResult* x : runs) v.push_back(per_entry ? x->metrics.per_entry(r) : x->metrics[r]);
  return v;
}

template <typename F>
std::vector<double> column_of(const std::vector<const RunResult*>& runs, F f) {
  std::vector<double> v;
  for (const RunResult* x : runs) v.push_back(f(x->metrics));
  return v;
}

// The two methods compared over the seeds both ran (statistics.hpp).
PairedComparison paired(const Summary& s, Rms r) {
  std::vector<double> b, a;
  const auto ss = runs_of(s, core::Method::sslbpinn), bl = runs_of(s, core::Method::baseline);
  for (const RunResult* x : ss)
    for (const RunResult* y : bl)
      if (x->seed == y->seed) {
        a.push_back(x->metrics[r]);
        b.push_back(y->metrics[r]);
      }
  return compare_paired(b, a);
}

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json metrics_json(const Metrics& m) {
  json j;
  json pe;
  for (std::size_t i = 0; i < kRmsCount; ++i) {
    const std::string key = "rms_" + std::string(kRmsInfo[i].name);
    j[key] = number(m.rms[i]);
    pe[key] = number(m.per_entry(static_cast<Rms>(i)));
  }
  j["per_entry"] = pe;
  j["projection_hits"] = m.projection_hits;
  j["projection_clips"] = m.projection_clips;
  j["max_theta_norm"] = m.max_theta_norm;
  j["max_theta_norm_M"] = m.max_theta_norm_net[0];
  j["max_theta_norm_C"] = m.max_theta_norm_net[1];
  j["max_theta_norm_F"] = m.max_theta_norm_net[2];
  j["max_theta_norm_G"] = m.max_theta_norm_net[3];
  j["loop_not_contracting"] = m.loop_not_contracting;
  j["ticks"] = m.ticks;
  if (m.approach_ticks > 0) j["approach_ticks_left_out"] = m.approach_ticks;
  return j;
}

// Mean and sd across seeds of every numeric metric.
std::pair<json, json> across_seeds(const std::vector<const RunResult*>& runs) {
  json mean, sd, pe_mean, pe_sd;
  for (std::size_t i = 0; i < kRmsCount; ++i) {
    const std::string key = "rms_" + std::string(kRmsInfo[i].name);
    const Stats a = stats(column(runs, static_cast<Rms>(i), false));
    const Stats b = stats(column(runs, static_cast<Rms>(i), true));
    mean[key] = number(a.mean);
    sd[key] = number(a.sd);
    pe_mean[key] = number(b.mean);
    pe_sd[key] = number(b.sd);
  }
  mean["per_entry"] = pe_mean;
  sd["per_entry"] = pe_sd;
  const std::pair<const char*, double (*)(const Metrics&)> others[] = {
      {"projection_hits", [](const Metrics& m) { return static_cast<double>(m.projection_hits); }},
      {"projection_clips", [](const Metrics& m) { return static_cast<double>(m.projection_clips); }},
      {"max_theta_norm", [](const Metrics& m) { return m.max_theta_norm; }},
      {"loop_not_contracting", [](const Metrics& m) { return static_cast<double>(m.loop_not_contracting); }},
  };
  for (const auto& [key, f] : others) {
    const Stats st = stats(column_of(runs, f));
    mean[key] = number(st.mean);
    sd[key] = number(st.sd);
  }
  return {mean, sd};
}

json settings_json(const Summary& s) {
  const firmware::RuntimeConfig& c = s.config;
  const core::ScalarGains& g = c.controller.gains;
  const firmware::SimulationOptions& so = c.simulation;
  const int n = c.plant.joints();
  const auto list = [n](const std::vector<double>& v, const std::function<double(int)>& fallback) {
    json a = json::array();
    for (int i = 0; i < n; ++i) a.push_back(v.empty() ? fallback(i) : v[static_cast<std::size_t>(i)]);
    return a;
  };
  const firmware::ControllerSettings& cc = c.controller;
  const auto xi = [](int) { return core::Gains<1>::kDefaultXi; };
  const auto q0 = [n](int i) { return n == 2 ? (i == 0 ? 0.4 : -0.3) : 0.0; };
  const auto zero = [](int) { return 0.0; };
  json j;
  for (core::Method m : s.methods) j["methods"].push_back(method_name(m));
  j["seeds"] = s.seeds;
  j["preset"] = s.preset;
  j["config_file"] = s.config_file.empty() ? json(nullptr) : json(s.config_file);
  j["weights_in"] = s.weights_in.empty() ? json(nullptr) : json(s.weights_in);
  j["initial_weights"] = s.weights_in.empty() ? "U(-b, b) from std::mt19937_64(seed), order M, C, F, G"
                                              : "from weights_in (the seed drives only the noise)";
  j["gains"] = {{"alpha", g.alpha},     {"k1", g.k1},         {"k2", g.k2},         {"k3", g.k3},
                {"k4", g.k4},           {"gamma_M", g.gamma_M}, {"gamma_C", g.gamma_C}, {"gamma_F", g.gamma_F},
                {"gamma_G", g.gamma_G}, {"gamma1", g.gamma1}, {"gamma2", g.gamma2}, {"gamma3", g.gamma3},
                {"gamma4", g.gamma4},   {"xi", list(cc.xi, xi)}};
  j["projection"] = {{"theta_bar_M", cc.bound_M.theta_bar}, {"theta_bar_C", cc.bound_C.theta_bar},
                     {"theta_bar_F", cc.bound_F.theta_bar}, {"theta_bar_G", cc.bound_G.theta_bar},
                     {"margin", cc.bound_M.margin}};
  j["options"] = {{"algebraic_loop", firmware::to_string(cc.algebraic_loop)},
                  {"fixed_point_iterations", cc.fixed_point_iterations},
                  {"scalar_terms", firmware::to_string(cc.scalar_terms)},
                  {"sign", firmware::to_string(cc.sign)},
                  {"sign_epsilon", cc.sign_epsilon},
                  {"regressor_norm", firmware::to_string(cc.regressor_norm)},
                  {"gravity_net", cc.gravity_net},
                  {"shadow_prediction_error", cc.shadow_prediction_error},
                  {"prediction_error_feedback", cc.prediction_error_feedback},
                  {"monitor_loop_gain", cc.monitor_loop_gain},
                  {"sigma_modification", cc.sigma_modification}};
  j["network"] = {{"bias", firmware::to_string(cc.network.bias)},
                  {"width", cc.network.width},
                  {"hidden_layers", firmware::kNetworkHiddenLayers}};
  if (c.plant.kind == sim::ArmModelKind::two_link) {
    const sim::TwoLinkParameters& p = c.plant.two_link;
    j["plant"] = {{"p1", p.p1},   {"p2", p.p2},   {"p3", p.p3}, {"fd1", p.fd1}, {"fd2", p.fd2},
                  {"fs1", p.fs1}, {"fs2", p.fs2}, {"g1", p.g1}, {"g2", p.g2}};
  } else {
    json links = json::array();
    for (const sim::PlanarLink& l : c.plant.links)
      links.push_back({{"mass", l.mass}, {"length", l.length}, {"com", l.com}, {"inertia", l.inertia},
                       {"viscous", l.viscous}, {"coulomb", l.coulomb}});
    j["plant"] = {{"model", "planar"}, {"links", links}};
  }
  j["simulation"] = {{"duration", so.duration},
                     {"rate", so.rate},
                     {"noise", so.noise},
                     {"snr_db", so.noise ? json(so.snr_db) : json(nullptr)},
                     {"plant_substeps", so.plant_substeps},
                     {"q0", list(so.q0, q0)},
                     {"qd0", list(so.qd0, zero)},
                     {"literal_typo", c.trajectory.literal_typo},
                     {"qdd_average_window", so.qdd_average_window},
                     {"weight_init_bound", so.weight_init_bound}};
  // Only where it differs from the paper's set-up, so every paper-set-up summary stays as it was.
  const firmware::TrajectoryConfig& tr = c.trajectory;
  const bool approach = tr.approach.value_or(tr.source != firmware::TrajectorySource::paper);
  if (tr.source != firmware::TrajectorySource::paper || approach)
    j["trajectory"] = {{"source", firmware::to_string(tr.source)},
                       {"file", tr.file.empty() ? json(nullptr) : json(tr.file)},
                       {"approach", approach},
                       {"metrics", approach ? "the approach to the trajectory's start is left out (approach_ticks_left_out)"
                                            : "every tick"}};
  j["wall_seconds"] = s.wall_seconds;
  j["threads"] = s.threads;
  return j;
}

// %.<digits>g, or %.<digits>f with fixed; "-" for NaN.
std::string fmt(int digits, double v, bool fixed = false) {
  if (!std::isfinite(v)) return std::isnan(v) ? "-" : "inf";
  char buf[64];
  if (fixed) {
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  } else {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  }
  return buf;
}

std::string mean_sd(const Stats& st) {
  std::string out = fmt(4, st.mean);
  if (st.n >= 2) out += " +- " + fmt(2, st.sd);
  return out;
}

std::string pad(const std::string& s, std::size_t w) { return s.size() >= w ? s + " " : s + std::string(w - s.size(), ' '); }

}  // namespace

bool names_directory(const std::filesystem::path& base) {
  std::error_code ec;
  return !base.empty() && (!base.has_filename() || std::filesystem::is_directory(base, ec));
}

std::filesystem::path run_path(const std::filesystem::path& base, core::Method method, std::uint64_t seed,
                               bool single_run, std::string_view extension_in_directory) {
  const std::string run = method_name(method) + "_seed" + std::to_string(seed);
  if (names_directory(base)) return base / (run + std::string(extension_in_directory));
  if (single_run) return base;
  std::filesystem::path out = base.parent_path();
  out /= base.stem().string() + "_" + run + base.extension().string();
  return out;
}

firmware::CsvLayout trace_layout(const firmware::RuntimeConfig& config) {
  firmware::CsvLayout l;
  for (const firmware::JointConfig& j : loop_config(config).joints) l.joint_names.push_back(j.name);
  l.gravity_net = config.controller.gravity_net;
  l.truth = true;
  return l;
}

void write_trace_csv(const std::filesystem::path& file, const RunResult& run, const firmware::CsvLayout& layout) {
  AtomicFile out(file);
  out.write(firmware::csv_header(layout));
  char buf[firmware::kMaxCsvRowBytes];
  for (const firmware::TickRecord& r : run.trace) out.write(std::string(buf, firmware::format_csv_row(r, layout, buf, sizeof buf)));
  out.commit();
}

void write_plot_csv(const std::filesystem::path& file, const std::vector<RunResult>& runs) {
  AtomicFile out(file);
  std::string line = "method,seed,t";
  for (const RmsInfo& i : kRmsInfo) line += ',' + std::string(i.name);
  out.write(line + ",theta_M,theta_C,theta_F,theta_G\n");
  char buf[32];
  std::uint64_t first = std::numeric_limits<std::uint64_t>::max();
  for (const RunResult& r : runs) first = std::min(first, r.seed);
  for (const RunResult& r : runs)
    if (r.seed == first)
      for (const PlotRow& p : r.plot) {
      line = method_name(r.method) + ',' + std::to_string(r.seed);
      std::snprintf(buf, sizeof buf, ",%.6g", p.t);
      line += buf;
      for (double v : p.norms) {
        std::snprintf(buf, sizeof buf, ",%.6g", v);
        line += buf;
      }
      for (double v : p.theta) {
        std::snprintf(buf, sizeof buf, ",%.6g", v);
        line += buf;
      }
      out.write(line + '\n');
      }
  out.commit();
}

void write_seed_band_csv(const std::filesystem::path& file, const std::vector<RunResult>& runs) {
  const Rms columns[] = {Rms::M, Rms::C, Rms::F, Rms::ftilde_avg};
  std::map<std::uint64_t, const RunResult*> baseline, sslbpinn;
  for (const RunResult& r : runs) (r.method == core::Method::baseline ? baseline : sslbpinn)[r.seed] = &r;
  std::vector<std::pair<const RunResult*, const RunResult*>> pairs;
  for (const auto& [seed, b] : baseline)
    if (const auto it = sslbpinn.find(seed); it != sslbpinn.end() && it->second->plot.size() == b->plot.size())
      pairs.emplace_back(b, it->second);
  AtomicFile out(file);
  std::string line = "t,seeds";
  for (Rms c : columns) line += "," + std::string(info(c).name) + "_mean," + std::string(info(c).name) + "_sd";
  out.write(line + "\n");
  if (pairs.empty()) {
    out.commit();
    return;
  }
  char buf[48];
  std::vector<double> d(pairs.size());
  for (std::size_t k = 0; k < pairs.front().first->plot.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.6g,%zu", pairs.front().first->plot[k].t, pairs.size());
    line = buf;
    for (Rms c : columns) {
      const auto i = static_cast<std::size_t>(c);
      for (std::size_t s = 0; s < pairs.size(); ++s)
        d[s] = pairs[s].first->plot[k].norms[i] - pairs[s].second->plot[k].norms[i];
      const Stats st = stats(d);
      std::snprintf(buf, sizeof buf, ",%.6g,%.6g", st.mean, pairs.size() > 1 ? st.sd : 0.0);
      line += buf;
    }
    out.write(line + '\n');
  }
  out.commit();
}

void write_summary_json(const std::filesystem::path& file, const Summary& s) {
  json j;
  j["version"] = std::string(kVersion);
  j["settings"] = settings_json(s);
  json units;
  for (const RmsInfo& i : kRmsInfo) units["rms_" + std::string(i.name)] = i.unit;
  j["units"] = units;
  j["notes"] = {
      {"rms", "RMS over the run of the norm (Frobenius for M, C); per_entry = RMS / sqrt(#entries)"},
      {"rms_ftilde", "f~ with the plant's instantaneous qdd at the tick's state and tau"},
      {"rms_ftilde_avg", "f~ with qdd averaged over the trailing qdd_average_window"},
      {"rms_ftilde_des", "f~ with the desired qdd_d"},
      {"rms_Etilde", "the baseline integrates Ehat without feeding it back (shadow_prediction_error)"},
      {"improvement_percent", "(baseline - sslbpinn) / baseline * 100 of the across-seed means"},
      {"improvement_percent_per_seed", "the same per seed: mean, sd and the 95 % t interval of the mean"},
      {"paired_seeds", "seeds in which sslbpinn is better (smaller) or worse; two-sided p of the Wilcoxon "
                       "signed-rank test on the differences and of the sign test"}};
  std::map<core::Method, json> means;
  for (core::Method m : s.methods) {
    const auto runs = runs_of(s, m);
    json jr = json::array();
    for (const RunResult* r : runs) {
      json one = metrics_json(r->metrics);
      one["seed"] = r->seed;
      one["wall_seconds"] = r->wall_seconds;
      jr.push_back(one);
    }
    const auto [mean, sd] = across_seeds(runs);
    j[method_name(m)] = {{"runs", jr}, {"mean", mean}, {"sd", sd}};
    means[m] = mean;
  }
  if (means.size() == 2) {
    json imp, per_seed_mean, per_seed_sd, ci_low, ci_high, better, worse, wilcoxon, sign;
    for (std::size_t i = 0; i < kRmsCount; ++i) {
      const std::string key = "rms_" + std::string(kRmsInfo[i].name);
      const json& b = means[core::Method::baseline][key];
      const json& a = means[core::Method::sslbpinn][key];
      imp[key] = (b.is_number() && a.is_number()) ? number(improvement_percent(b.get<double>(), a.get<double>()))
                                                  : json(nullptr);
      const PairedComparison c = paired(s, static_cast<Rms>(i));
      per_seed_mean[key] = number(c.improvement.mean);
      per_seed_sd[key] = number(c.improvement.sd);
      ci_low[key] = number(c.improvement.low);
      ci_high[key] = number(c.improvement.high);
      better[key] = c.better;
      worse[key] = c.worse;
      wilcoxon[key] = number(c.wilcoxon_p);
      sign[key] = number(c.sign_p);
    }
    j["improvement_percent"] = imp;
    j["improvement_percent_per_seed"] = {{"mean", per_seed_mean}, {"sd", per_seed_sd}, {"ci95_low", ci_low},
                                         {"ci95_high", ci_high}};
    j["paired_seeds"] = {{"better", better}, {"worse", worse}, {"wilcoxon_p", wilcoxon}, {"sign_p", sign}};
  }
  json paper;
  for (std::size_t i = 0; i < kRmsCount; ++i) {
    const PaperRow p = paper_value(static_cast<Rms>(i));
    if (!p.baseline && !p.sslbpinn) continue;
    const std::string key = "rms_" + std::string(kRmsInfo[i].name);
    paper["baseline"][key] = p.baseline ? json(*p.baseline) : json(nullptr);
    paper["sslbpinn"][key] = p.sslbpinn ? json(*p.sslbpinn) : json(nullptr);
  }
  j["paper"] = paper;
  firmware::write_file_atomically(file, j.dump(2) + '\n');
}

void print_table(std::ostream& out, const Summary& s) {
  const firmware::SimulationOptions& so = s.config.simulation;
  const bool pe = s.per_entry_table;
  const auto ss = runs_of(s, core::Method::sslbpinn), bl = runs_of(s, core::Method::baseline);
  const bool both = !ss.empty() && !bl.empty();
  const std::string arm = s.config.plant.kind == sim::ArmModelKind::two_link
                              ? std::string("two-link")
                              : "planar " + std::to_string(s.config.plant.joints()) + "-link";
  out << "SS-LbPINN " << arm << " simulation: " << s.seeds.size() << " seed(s) " << format_seeds(s.seeds) << ", "
      << so.duration << " s at " << so.rate << " Hz, RK4 x" << so.plant_substeps << ", "
      << (so.noise ? fmt(6, so.snr_db) + " dB SNR noise" : std::string("no noise")) << ", plant "
      << (s.preset == "paper-levels" ? "without Coulomb friction (paper-levels)" : "as stated (model)")
      << (s.weights_in.empty() ? "" : ", initial weights from " + s.weights_in)
      << (s.config.controller.network == firmware::NetworkShape{}
              ? std::string()
              : ", networks of width " + std::to_string(s.config.controller.network.width) + " (bias " +
                    std::string(firmware::to_string(s.config.controller.network.bias)) + ")")
      << "\n";
  const firmware::TrajectoryConfig& tr = s.config.trajectory;
  if (tr.source != firmware::TrajectorySource::paper || tr.approach.value_or(false)) {
    long approach_ticks = 0;
    for (const RunResult& r : s.runs) approach_ticks = std::max(approach_ticks, r.metrics.approach_ticks);
    out << "trajectory: " << firmware::to_string(tr.source) << (tr.file.empty() ? "" : " (" + tr.file + ")")
        << "; the approach to its start (" << fmt(3, static_cast<double>(approach_ticks) / so.rate)
        << " s at most) is left out of the metrics\n";
  }
  out << "RMS over the run of " << (pe ? "all entries (per entry)" : "the norm") << "; ours: mean +- sd over seeds; "
      << "impr. = (baseline - SS-LbPINN) / baseline in %,\nof the means and per seed (mean and 95 % t interval); "
      << "better: seeds in which SS-LbPINN is lower;\np: two-sided, Wilcoxon signed-rank (W) and sign test "
         "on the paired seeds\n\n";

  const std::size_t w0 = 23, w1 = 10, w2 = 10, w3 = 21;
  out << pad("", w0) << pad("", w1) << pad("paper (1 draw)", 3 * w2) << "  ours\n";
  out << pad("metric", w0) << pad("unit", w1) << pad("baseline", w2) << pad("SS-LbPINN", w2) << pad("impr.%", w2)
      << "  " << pad("baseline", w3) << pad("SS-LbPINN", w3) << pad("impr.%", 8) << pad("per seed [95% CI]", 22)
      << pad("better", 8) << pad("p (W)", 8) << "p (sign)\n";
  out << std::string(w0 + w1 + 3 * w2 + 2 + 2 * w3 + 8 + 23 + 9 + 9 + 8, '-') << '\n';
  const Rms order[] = {Rms::ftilde, Rms::ftilde_avg, Rms::ftilde_des, Rms::M, Rms::C, Rms::F,
                       Rms::Etilde, Rms::e, Rms::tau, Rms::skew};
  for (Rms r : order) {
    const RmsInfo& ri = info(r);
    const PaperRow p = paper_value(r);
    std::string line = pad(std::string(ri.label), w0) + pad(std::string(ri.unit), w1);
    line += pad(p.baseline ? fmt(p.decimals, *p.baseline, true) : "-", w2);
    line += pad(p.sslbpinn ? fmt(p.decimals, *p.sslbpinn, true) : "-", w2);
    line += pad(p.baseline && p.sslbpinn ? fmt(2, improvement_percent(*p.baseline, *p.sslbpinn), true) : "-", w2);
    const Stats b = stats(column(bl, r, pe)), a = stats(column(ss, r, pe));
    line += "  " + pad(bl.empty() ? "-" : mean_sd(b), w3) + pad(ss.empty() ? "-" : mean_sd(a), w3);
    if (both) {
      line += pad(fmt(2, improvement_percent(b.mean, a.mean), true), 8);
      const PairedComparison c = paired(s, r);
      std::string per_seed = fmt(2, c.improvement.mean, true);
      if (c.n >= 2) per_seed += " [" + fmt(2, c.improvement.low, true) + ", " + fmt(2, c.improvement.high, true) + "]";
      line += pad(per_seed, 22) + pad(std::to_string(c.better) + "/" + std::to_string(c.n), 8) +
              pad(p_value_text(c.wilcoxon_p), 8) + p_value_text(c.sign_p);
    }
    out << line << '\n';
  }
  out << '\n';
  const auto count_line = [&](const char* label, auto f) {
    std::string line = pad(label, w0 + w1 + 3 * w2);
    line += "  " + pad(bl.empty() ? "-" : mean_sd(stats(column_of(bl, f))), w3);
    line += pad(ss.empty() ? "-" : mean_sd(stats(column_of(ss, f))), w3);
    out << line << '\n';
  };
  count_line("projection hits (ticks x nets)", [](const Metrics& m) { return static_cast<double>(m.projection_hits); });
  count_line("projection clips", [](const Metrics& m) { return static_cast<double>(m.projection_clips); });
  count_line("max |theta_i| over the run", [](const Metrics& m) { return m.max_theta_norm; });
  count_line("algebraic loop not contracting", [](const Metrics& m) { return static_cast<double>(m.loop_not_contracting); });
  out << "\nThe paper's f~ row is placed at the plant-qdd row (it does not say which qdd); the paper's\n"
         "|Etilde| row has no baseline value; ours for the baseline is its shadow filter (not fed back).\n";
  char buf[96];
  std::snprintf(buf, sizeof buf, "Wall time %.2f s for %zu runs on %u threads.\n", s.wall_seconds, s.runs.size(),
                s.threads);
  out << buf;
}

}  // namespace sslbpinn::simapp
