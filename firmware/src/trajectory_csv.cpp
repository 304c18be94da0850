// SPDX-License-Identifier: Apache-2.0
// The csv trajectory source: parsing, the limit checks of every row and of the spline between
// rows, and sampling.
#include "trajectory_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>
#include <utility>

#include "cubic_spline.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "trajectory_limits.hpp"

namespace sslbpinn::firmware {
namespace {

using detail::format_reported;
using detail::format_short;

// How far the last row of a looped file may be from the first [rad].
constexpr double kLoopClosure = 1e-9;
// The longest file [s], ~32 years: beyond any run, and short enough that no spline's evaluation
// overflows (a span of 1e308 s would make s^3 d infinite where d = 0).
constexpr double kMaxDuration = 1e9;

// Appended rather than "\"" + text + "\"": GCC 12 warns falsely (-Wrestrict, PR105329) on the latter.
std::string in_quotes(std::string_view text) {
  std::string q = "\"";
  q += shorten_echo(std::string(text));
  q += '"';
  return q;
}

// Errors of one file: the key is trajectory.file, the value starts with the file as written.
class Refusal {
 public:
  Refusal(const std::string& source, const std::string& file)
      : source_(source), quoted_(in_quotes(file)) {}
  [[noreturn]] void operator()(const std::string& detail, const std::string& allowed) const {
    throw ConfigError(ConfigError::Composed{}, source_, "trajectory.file", quoted_ + " " + detail, allowed);
  }

 private:
  const std::string& source_;
  std::string quoted_;
};

std::string_view trim(std::string_view s) noexcept {
  const auto space = [](char c) { return c == ' ' || c == '\t'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const std::size_t comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}


enum class NumberStatus { ok, not_a_number, out_of_range };

// A decimal number as std::from_chars reads it, with an optional leading '+'.
NumberStatus parse_number(std::string_view f, double& v) noexcept {
  if (f.size() > 1 && f[0] == '+' && f[1] != '-') f.remove_prefix(1);
  if (f.empty()) return NumberStatus::not_a_number;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
  if (end != f.data() + f.size()) return NumberStatus::not_a_number;
  if (ec == std::errc::result_out_of_range) return NumberStatus::out_of_range;
  return ec == std::errc{} ? NumberStatus::ok : NumberStatus::not_a_number;
}

// Reads one value of a row or refuses it: "line 7: t = ..." or "line 7, joint elbow: q = ...".
double read_value(std::string_view field, const std::string& where, const char* name, const char* allowed,
                  const Refusal& refuse) {
  double v = 0.0;
  switch (parse_number(field, v)) {
    case NumberStatus::not_a_number:
      refuse(where + ": " + name + " = " + in_quotes(field) + " is not a number", allowed);
    case NumberStatus::out_of_range:
      refuse(where + ": " + name + " = " + in_quotes(field) + " is out of range", allowed);
    case NumberStatus::ok:
      break;
  }
  if (!std::isfinite(v)) refuse(where + ": " + name + " = " + format_double(v), allowed);
  return v;
}

std::string header_allowed(std::span<const JointLimitsView> limits) {
  std::string names;
  for (const JointLimitsView& l : limits) names += (names.empty() ? "" : ", ") + l.name;
  return "a header of t, then every joint's name once in any order: " + names;
}

std::string line_text(int line) { return "line " + std::to_string(line); }

// The spline through the rows of a file, sampled with a binary search of its knots.
class CsvTrajectory final : public Trajectory {
 public:
  CsvTrajectory(int joints, std::vector<double> knots, std::vector<CubicPiece> pieces, bool loop,
                const JointValues& last) noexcept
      : Trajectory(joints),
        knots_(std::move(knots)),
        pieces_(std::move(pieces)),
        loop_(loop),
        end_(knots_.back()),
        last_(last) {}

  void sample(double t, Setpoint& out) noexcept override {
    const int n = joints();
    if (!(t > 0.0)) t = 0.0;
    if (loop_) {
      t = std::fmod(t, end_);
      if (!std::isfinite(t)) t = 0.0;
    } else if (t >= end_) {
      for (int j = 0; j < n; ++j) {
        const auto u = static_cast<std::size_t>(j);
        out.q[u] = last_[u];
        out.qd[u] = 0.0;
        out.qdd[u] = 0.0;
      }
      return;
    }
    const std::size_t k = find_interval(knots_, t);
    const double s = t - knots_[k];
    const CubicPiece* piece = &pieces_[k * static_cast<std::size_t>(n)];
    for (int j = 0; j < n; ++j) {
      const auto u = static_cast<std::size_t>(j);
      const CubicDerivatives d = evaluate(piece[u], s);
      out.q[u] = d.q;
      out.qd[u] = d.qd;
      out.qdd[u] = d.qdd;
    }
  }
  [[nodiscard]] double duration() const noexcept override { return loop_ ? kNever : end_; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "csv"; }

 private:
  std::vector<double> knots_;       // [s] from the first row; the period's end for a loop
  std::vector<CubicPiece> pieces_;  // interval k, joint j at k * joints + j
  bool loop_;
  double end_;
  JointValues last_;
};

}  // namespace

CsvRows parse_trajectory_csv(std::string_view text, std::span<const JointLimitsView> limits,
                             const std::string& source, const std::string& file) {
  const Refusal refuse(source, file);
  const std::size_t joints = limits.size();
  const std::string allowed_header = header_allowed(limits);
  const std::string allowed_rows = allowed_header + ", and at least two rows";
  CsvRows rows;
  rows.q.resize(joints);
  std::vector<std::size_t> column_of(joints, 0);  // the column of each joint
  bool have_header = false;
  int header_line = 0;
  int line_number = 0;
  for (std::size_t pos = 0; pos < text.size();) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string_view content = trim(line);
    if (content.empty() || content.front() == '#') continue;
    const std::vector<std::string_view> fields = split_fields(line);
    const std::string where = line_text(line_number);
    if (!have_header) {
      if (fields[0] != "t") refuse(where + ": the first column is " + in_quotes(fields[0]), allowed_header);
      std::vector<std::size_t> seen(joints, 0);
      for (std::size_t c = 1; c < fields.size(); ++c) {
        const auto it = std::find_if(limits.begin(), limits.end(),
                                     [&](const JointLimitsView& l) { return l.name == fields[c]; });
        const std::string column = "column " + std::to_string(c + 1) + " " + in_quotes(fields[c]);
        if (it == limits.end()) refuse(where + ": " + column + " is not a joint", allowed_header);
        const auto j = static_cast<std::size_t>(it - limits.begin());
        if (seen[j] != 0)
          refuse(where + ": " + column + " repeats column " + std::to_string(seen[j] + 1), allowed_header);
        seen[j] = c;
      }
      for (std::size_t j = 0; j < joints; ++j)
        if (seen[j] == 0) refuse(where + ": no column for joint " + limits[j].name, allowed_header);
      column_of = seen;
      have_header = true;
      header_line = line_number;
      continue;
    }
    if (fields.size() != joints + 1)
      refuse(where + " has " + std::to_string(fields.size()) + " columns",
             std::to_string(joints + 1) + " columns, as the header (line " + std::to_string(header_line) + ")");
    const double t = read_value(fields[0], where, "t", "a finite time [s]", refuse);
    if (!rows.t.empty() && !(t > rows.t.back()))
      refuse(where + ": t = " + format_double(t) + " s, not after t = " + format_double(rows.t.back()) + " s at " +
                 line_text(rows.line.back()),
             "strictly increasing times");
    rows.t.push_back(t);
    rows.line.push_back(line_number);
    for (std::size_t j = 0; j < joints; ++j)
      rows.q[j].push_back(read_value(fields[column_of[j]], where + ", joint " + limits[j].name, "q",
                                     "a finite position [rad]", refuse));
  }
  if (!have_header) refuse("has no header", allowed_rows);
  if (rows.t.size() < 2)
    refuse("has " + std::to_string(rows.t.size()) + (rows.t.size() == 1 ? " data row" : " data rows"), allowed_rows);
  return rows;
}

std::unique_ptr<Trajectory> make_csv_trajectory(const CsvRows& rows, AfterEnd after_end,
                                                std::span<const JointLimitsView> limits, const std::string& source,
                                                const std::string& file) {
  const Refusal refuse(source, file);
  const std::size_t joints = limits.size(), count = rows.t.size();
  const bool loop = after_end == AfterEnd::loop;
  for (std::size_t i = 0; i < count; ++i) {
    for (std::size_t j = 0; j < joints; ++j) {
      const double q = rows.q[j][i];
      if (!detail::position_within(limits[j], q))
        refuse(line_text(rows.line[i]) + ", joint " + limits[j].name + ": q = " + format_double(q) + " rad",
               detail::position_allowed(limits[j]));
    }
  }
  if (loop) {
    for (std::size_t j = 0; j < joints; ++j) {
      const double first = rows.q[j].front(), last = rows.q[j].back();
      if (!(std::abs(last - first) <= kLoopClosure))
        refuse(line_text(rows.line.back()) + ", joint " + limits[j].name + ": q = " + format_double(last) +
                   " rad, not the first row's " + format_double(first) + " rad (" + line_text(rows.line.front()) +
                   ")",
               "the last row equal to the first within 1e-9 rad (after_end = \"loop\")");
    }
  }
  // The spline's variable: time from the first row.
  std::vector<double> tau(count);
  for (std::size_t i = 0; i < count; ++i) tau[i] = rows.t[i] - rows.t[0];
  if (!(tau.back() <= kMaxDuration))
    refuse(line_text(rows.line.back()) + ": t = " + format_double(rows.t.back()) + " s, " +
               format_short(tau.back()) + " s after the first row's t = " + format_double(rows.t[0]) + " s",
           "at most " + format_short(kMaxDuration) + " s from the first row to the last");
  std::vector<double> knots = loop ? tau : rest_to_rest_knots(tau);
  const std::size_t intervals = knots.size() - 1;
  // The rows around knot interval k: the free knots split the first and the last row interval.
  const auto row_of_interval = [&](std::size_t k) {
    if (loop) return k;
    return std::min(k == 0 ? 0 : k - 1, count - 2);
  };
  const auto between = [&](std::size_t k) {
    const std::size_t r = row_of_interval(k);
    return "between lines " + std::to_string(rows.line[r]) + " and " + std::to_string(rows.line[r + 1]);
  };
  for (std::size_t k = 0; k < intervals; ++k) {
    if (!(knots[k + 1] > knots[k]))
      refuse(between(k) + ": t = " + format_double(rows.t[row_of_interval(k)]) + " and " +
                 format_double(rows.t[row_of_interval(k) + 1]) + " s are too close to interpolate between",
             "times that differ after subtracting the first row's t = " + format_double(rows.t[0]) + " s");
  }
  std::vector<CubicPiece> pieces(intervals * joints);
  for (std::size_t j = 0; j < joints; ++j) {
    const std::vector<CubicPiece> p = loop ? periodic_pieces(knots, rows.q[j]) : rest_to_rest_pieces(knots, rows.q[j]);
    const JointLimitsView& l = limits[j];
    for (std::size_t k = 0; k < intervals; ++k) {
      pieces[k * joints + j] = p[k];
      const Extremes e = extremes(p[k], knots[k + 1] - knots[k]);
      // Composed only for a refusal: a file may have many thousands of intervals.
      const auto at = [&] { return between(k) + ", joint " + l.name + ": "; };
      const CubicPiece& c = p[k];
      const CubicDerivatives end = evaluate(c, knots[k + 1] - knots[k]);
      if (!(std::isfinite(c.a) && std::isfinite(c.b) && std::isfinite(c.c) && std::isfinite(c.d) &&
            std::isfinite(end.q) && std::isfinite(end.qd) && std::isfinite(end.qdd)))
        refuse(at() + "the spline is not finite (rows too close in time)", "rows whose spline is finite");
      const auto t_of = [&](double s) { return " at t = " + format_short(rows.t[0] + knots[k] + s) + " s"; };
      if (!detail::position_within(l, e.q_max))
        refuse(at() + "q reaches " + format_reported(e.q_max, l.position_min, l.position_max) + " rad" + t_of(e.s_q_max),
               detail::position_allowed(l));
      if (!detail::position_within(l, e.q_min))
        refuse(at() + "q reaches " + format_reported(e.q_min, l.position_min, l.position_max) + " rad" + t_of(e.s_q_min),
               detail::position_allowed(l));
      if (!detail::velocity_within(l, e.qd_max))
        refuse(at() + "qd reaches " + format_reported(e.qd_max, -l.velocity_max, l.velocity_max) + " rad/s" +
                   t_of(e.s_qd_max),
               detail::velocity_allowed(l));
      if (!detail::velocity_within(l, e.qd_min))
        refuse(at() + "qd reaches " + format_reported(e.qd_min, -l.velocity_max, l.velocity_max) + " rad/s" +
                   t_of(e.s_qd_min),
               detail::velocity_allowed(l));
    }
  }
  JointValues last{};
  for (std::size_t j = 0; j < joints; ++j) last[j] = rows.q[j].back();
  return std::make_unique<CsvTrajectory>(static_cast<int>(joints), std::move(knots), std::move(pieces), loop, last);
}

}  // namespace sslbpinn::firmware
