// SPDX-License-Identifier: Apache-2.0
#include "study_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <ostream>

#include "sslbpinn/firmware/output_file.hpp"

namespace sslbpinn::simapp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) { return std::isfinite(v) ? firmware::format_double(v) : std::string(); }

std::string fixed(double v, int decimals, bool sign = false) {
  if (!std::isfinite(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, sign ? "%+.*f" : "%.*f", decimals, v);
  return buf;
}

std::string pad(std::string s, std::size_t w) {
  if (s.size() < w) s.append(w - s.size(), ' ');
  return s + ' ';
}

}  // namespace

std::vector<PointStatistics> study_statistics(const Study& s, const std::vector<StudyRow>& rows) {
  std::map<std::tuple<std::size_t, int, std::uint64_t>, const Metrics*> by_run;
  for (const StudyRow& r : rows) by_run[{r.run.point, static_cast<int>(r.run.method), r.run.seed}] = &r.metrics;
  const auto has = [&](core::Method m) { return std::find(s.methods.begin(), s.methods.end(), m) != s.methods.end(); };
  const bool both = has(core::Method::sslbpinn) && has(core::Method::baseline);
  const auto diverged = [&](const Metrics& m) {
    return !(m[Rms::e] <= s.diverged_e) ||
           std::any_of(m.rms.begin(), m.rms.end(), [](double v) { return !std::isfinite(v); });
  };
  std::vector<PointStatistics> out;
  for (const StudyPoint& p : s.points) {
    PointStatistics ps;
    ps.point = p.index;
    // The seeds whose runs count: every method's run present and not diverged.
    std::vector<std::pair<const Metrics*, const Metrics*>> pairs;  // baseline, sslbpinn (null if not run)
    for (std::uint64_t seed : s.seeds) {
      const Metrics* run[2] = {nullptr, nullptr};
      bool ok = true;
      for (const core::Method m : s.methods) {
        const auto it = by_run.find({p.index, static_cast<int>(m), seed});
        const int slot = m == core::Method::baseline ? 0 : 1;
        if (it == by_run.end()) {
          ok = false;
          continue;
        }
        run[slot] = it->second;
        if (diverged(*it->second)) {
          ++(slot == 0 ? ps.diverged_baseline : ps.diverged_sslbpinn);
          ok = false;
        }
      }
      if (ok) pairs.emplace_back(run[0], run[1]);
    }
    for (std::size_t i = 0; i < kRmsCount; ++i) {
      std::vector<double> b, a;
      for (const auto& [bl, ss] : pairs) {
        if (bl != nullptr) b.push_back(bl->rms[i]);
        if (ss != nullptr) a.push_back(ss->rms[i]);
      }
      PairedComparison& c = ps.metric[i];
      if (both) {
        c = compare_paired(b, a);
      } else {
        c.n = pairs.size();
        c.baseline = t_interval(b);
        c.sslbpinn = t_interval(a);
        c.improvement_of_means = c.wilcoxon_p = c.sign_p = kNaN;
        c.improvement = c.difference = MeanInterval{0, kNaN, kNaN, kNaN, kNaN};
      }
    }
    out.push_back(ps);
  }
  return out;
}

void write_statistics_csv(const std::filesystem::path& file, const Study& s, const std::vector<PointStatistics>& st) {
  std::vector<std::string> header = {"point"};
  for (const StudyAxis& a : s.axes) {
    header.push_back(a.name);
    header.push_back(a.name + ":x");
  }
  header.insert(header.end(), {"metric", "n", "diverged_baseline", "diverged_sslbpinn"});
  for (const std::string m : {"baseline", "sslbpinn"})
    for (const char* part : {"_mean", "_sd", "_ci_low", "_ci_high"}) header.push_back(m + part);
  header.insert(header.end(), {"improvement_of_means", "improvement_mean", "improvement_sd", "improvement_ci_low",
                               "improvement_ci_high", "difference_mean", "difference_ci_low", "difference_ci_high",
                               "better", "worse", "wilcoxon_p", "sign_p"});
  std::string text = csv_line(header);
  for (const PointStatistics& ps : st) {
    const StudyPoint& p = s.points[ps.point];
    for (std::size_t i = 0; i < kRmsCount; ++i) {
      const PairedComparison& c = ps.metric[i];
      std::vector<std::string> f = {p.id};
      for (std::size_t a = 0; a < s.axes.size(); ++a) {
        f.push_back(s.axes[a].labels[p.values[a]]);
        f.push_back(num(s.axes[a].x[p.values[a]]));
      }
      f.push_back(std::string(kRmsInfo[i].name));
      f.push_back(std::to_string(c.n));
      f.push_back(std::to_string(ps.diverged_baseline));
      f.push_back(std::to_string(ps.diverged_sslbpinn));
      for (const MeanInterval* m : {&c.baseline, &c.sslbpinn})
        for (double v : {m->mean, m->sd, m->low, m->high}) f.push_back(num(v));
      for (double v : {c.improvement_of_means, c.improvement.mean, c.improvement.sd, c.improvement.low,
                       c.improvement.high, c.difference.mean, c.difference.low, c.difference.high})
        f.push_back(num(v));
      f.push_back(std::to_string(c.better));
      f.push_back(std::to_string(c.worse));
      f.push_back(num(c.wilcoxon_p));
      f.push_back(num(c.sign_p));
      text += csv_line(f);
    }
  }
  try {
    firmware::write_file_atomically(file, text);
  } catch (const firmware::ConfigError& e) {
    throw StudyError(e.what());
  }
}

void print_study_table(std::ostream& out, const Study& s, const std::vector<PointStatistics>& st) {
  std::vector<std::size_t> metrics;
  for (const std::string& name : s.plot.metrics)
    for (std::size_t i = 0; i < kRmsCount; ++i)
      if (kRmsInfo[i].name == name) metrics.push_back(i);
  out << s.title << ": " << s.points.size() << " point(s) x " << s.seeds.size() << " seed(s) x " << s.methods.size()
      << " method(s)\n"
      << "impr.% = (baseline - SS-LbPINN) / baseline: of the means over seeds, and per seed with its 95 % t "
         "interval;\nbetter = seeds in which SS-LbPINN has the smaller value; p: Wilcoxon signed-rank and sign test "
         "(two-sided);\na run diverged if its RMS |e| exceeds " << firmware::format_double(s.diverged_e)
      << " rad or a metric is not finite\n\n";
  const std::size_t w0 = 22, w1 = 10, w2 = 27, w3 = 8, w4 = 9;
  out << pad("metric", w0) << pad("impr.%", w1) << pad("per seed [95% CI]", w2) << pad("better", w3)
      << pad("p (W)", w4) << "p (sign)\n";
  for (const PointStatistics& ps : st) {
    out << s.describe(s.points[ps.point]);
    if (ps.diverged_baseline + ps.diverged_sslbpinn > 0)
      out << "  (diverged: baseline " << ps.diverged_baseline << ", SS-LbPINN " << ps.diverged_sslbpinn
          << " of " << s.seeds.size() << " seeds; their pairs left out)";
    out << '\n';
    for (std::size_t i : metrics) {
      const PairedComparison& c = ps.metric[i];
      const std::string interval = fixed(c.improvement.mean, 2, true) + " [" + fixed(c.improvement.low, 2, true) +
                                   ", " + fixed(c.improvement.high, 2, true) + "]";
      out << "  " << pad(std::string(kRmsInfo[i].label), w0 - 2) << pad(fixed(c.improvement_of_means, 2, true), w1)
          << pad(interval, w2) << pad(std::to_string(c.better) + "/" + std::to_string(c.n), w3)
          << pad(p_value_text(c.wilcoxon_p), w4) << p_value_text(c.sign_p) << '\n';
    }
  }
}

}  // namespace sslbpinn::simapp
