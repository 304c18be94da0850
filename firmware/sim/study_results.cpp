// SPDX-License-Identifier: Apache-2.0
// The results CSV: fields quoted where they hold a comma or a quote (RFC 4180), numbers in the
// shortest text that reads back as the same double.
#include "study_results.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>

#include "sslbpinn/firmware/output_file.hpp"

namespace sslbpinn::simapp {
namespace {

namespace fs = std::filesystem;

// The metric columns and how each is read from and into the run's metrics.
struct MetricColumn {
  std::string name;
  bool integer;
  double Metrics::*real;
  long Metrics::*count;
  int rms = -1;  // index into Metrics::rms
  int net = -1;  // index into Metrics::max_theta_norm_net
};

const std::vector<MetricColumn>& metric_columns() {
  static const std::vector<MetricColumn> columns = [] {
    std::vector<MetricColumn> c;
    for (std::size_t i = 0; i < kRmsCount; ++i)
      c.push_back({"rms_" + std::string(kRmsInfo[i].name), false, nullptr, nullptr, static_cast<int>(i), -1});
    c.push_back({"projection_hits", true, nullptr, &Metrics::projection_hits});
    c.push_back({"projection_clips", true, nullptr, &Metrics::projection_clips});
    c.push_back({"loop_not_contracting", true, nullptr, &Metrics::loop_not_contracting});
    c.push_back({"max_theta_norm", false, &Metrics::max_theta_norm, nullptr});
    const char* nets = "MCFG";
    for (int n = 0; n < 4; ++n)
      c.push_back({std::string("max_theta_norm_") + nets[n], false, nullptr, nullptr, -1, n});
    c.push_back({"ticks", true, nullptr, &Metrics::ticks});
    c.push_back({"approach_ticks", true, nullptr, &Metrics::approach_ticks});
    return c;
  }();
  return columns;
}

// Splits one line (without its '\n'); false for an unterminated quote.
bool split_fields(const std::string& line, std::vector<std::string>& out) {
  out.assign(1, std::string());
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return !quoted;
}

}  // namespace

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out(1, '"');
  for (char c : text) {
    out += c;
    if (c == '"') out += '"';
  }
  out += '"';
  return out;
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += csv_field(fields[i]);
  }
  line += '\n';
  return line;
}

std::string results_header(const Study& s) {
  std::vector<std::string> f = {"point", "seed", "method"};
  for (const StudyAxis& a : s.axes) f.push_back(a.name);
  for (const MetricColumn& c : metric_columns()) f.push_back(c.name);
  return csv_line(f);
}

std::string row_text(const Study& s, const StudyRow& row) {
  const StudyPoint& p = s.points.at(row.run.point);
  std::vector<std::string> f = {p.id, std::to_string(row.run.seed), std::string(firmware::to_string(row.run.method))};
  for (std::size_t a = 0; a < s.axes.size(); ++a) f.push_back(s.axes[a].labels[p.values[a]]);
  const Metrics& m = row.metrics;
  for (const MetricColumn& c : metric_columns()) {
    if (c.count != nullptr) f.push_back(std::to_string(m.*c.count));
    else if (c.real != nullptr) f.push_back(firmware::format_double(m.*c.real));
    else if (c.rms >= 0) f.push_back(firmware::format_double(m.rms[static_cast<std::size_t>(c.rms)]));
    else f.push_back(firmware::format_double(m.max_theta_norm_net[static_cast<std::size_t>(c.net)]));
  }
  return csv_line(f);
}

ResultsRead read_results(const fs::path& file, const Study& s) {
  ResultsRead r;
  std::error_code ec;
  if (!fs::exists(file, ec)) return r;
  std::string text;
  try {
    text = firmware::read_text_file(file, std::size_t{1} << 30);
  } catch (const firmware::ConfigError& e) {
    throw StudyError(e.what());
  }
  return parse_results(text, file.string(), s);
}

ResultsRead parse_results(const std::string& text, const std::string& name, const Study& s) {
  ResultsRead r;
  const std::size_t last_newline = text.rfind('\n');
  const std::size_t complete = last_newline == std::string::npos ? 0 : last_newline + 1;
  r.partial_row = complete < text.size();
  r.complete_bytes = complete;
  if (complete == 0) return r;  // nothing, or a header cut short: the file starts again

  std::map<std::string, std::size_t> point_of;
  for (const StudyPoint& p : s.points) point_of.emplace(p.id, p.index);
  const std::string header = results_header(s);
  std::set<std::tuple<std::size_t, std::uint64_t, int>> seen;
  const std::set<std::uint64_t> seeds(s.seeds.begin(), s.seeds.end());
  const auto& columns = metric_columns();
  const std::size_t n_fields = 3 + s.axes.size() + columns.size();
  std::size_t pos = 0, line_no = 0;
  std::vector<std::string> f;
  while (pos < complete) {
    const std::size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::string where = name + ", line " + std::to_string(line_no);
    if (line_no == 1) {
      if (line + '\n' != header)
        throw StudyError(where + ": the header " + firmware::shorten_echo(line) +
                         " is not this study's; allowed: " + firmware::shorten_echo(header.substr(0, header.size() - 1)) +
                         " (results of another study: use another --out directory)");
      continue;
    }
    if (!split_fields(line, f) || f.size() != n_fields)
      throw StudyError(where + ": a malformed row (" + std::to_string(f.size()) + " fields); allowed: " +
                       std::to_string(n_fields) + " fields as in the header");
    const auto point = point_of.find(f[0]);
    if (point == point_of.end())
      throw StudyError(where + ": point " + firmware::shorten_echo(f[0]) +
                       " is not a point of this study (its configuration or the study file changed); allowed: the "
                       "study's own results, or another --out directory");
    StudyRow row;
    row.run.point = point->second;
    char* e = nullptr;
    errno = 0;
    const unsigned long long seed = std::strtoull(f[1].c_str(), &e, 10);
    if (f[1].empty() || *e != '\0' || errno != 0 || !seeds.contains(seed))
      throw StudyError(where + ": seed " + firmware::shorten_echo(f[1]) + " is not one of the study's seeds");
    row.run.seed = seed;
    if (f[2] == "sslbpinn") row.run.method = core::Method::sslbpinn;
    else if (f[2] == "baseline") row.run.method = core::Method::baseline;
    else throw StudyError(where + ": method " + firmware::shorten_echo(f[2]) + "; allowed: sslbpinn or baseline");
    if (std::find(s.methods.begin(), s.methods.end(), row.run.method) == s.methods.end())
      throw StudyError(where + ": method " + f[2] + " is not one of the study's methods");
    const StudyPoint& p = s.points[row.run.point];
    for (std::size_t a = 0; a < s.axes.size(); ++a)
      if (f[3 + a] != s.axes[a].labels[p.values[a]])
        throw StudyError(where + ": " + s.axes[a].name + " = " + firmware::shorten_echo(f[3 + a]) + " but point " +
                         p.id + " has " + s.axes[a].labels[p.values[a]]);
    if (!seen.emplace(row.run.point, row.run.seed, static_cast<int>(row.run.method)).second)
      throw StudyError(where + ": the run " + f[0] + " seed " + f[1] + " " + f[2] + " is here twice");
    row.metrics.joints = p.config.plant.joints();
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string& v = f[3 + s.axes.size() + c];
      const MetricColumn& col = columns[c];
      errno = 0;
      if (col.integer) {
        const long x = std::strtol(v.c_str(), &e, 10);
        if (v.empty() || *e != '\0' || errno != 0)
          throw StudyError(where + ": " + col.name + " = " + firmware::shorten_echo(v) + "; allowed: an integer");
        row.metrics.*col.count = x;
      } else {
        const double x = std::strtod(v.c_str(), &e);
        if (v.empty() || *e != '\0')
          throw StudyError(where + ": " + col.name + " = " + firmware::shorten_echo(v) + "; allowed: a number");
        if (col.real != nullptr) row.metrics.*col.real = x;
        else if (col.rms >= 0) row.metrics.rms[static_cast<std::size_t>(col.rms)] = x;
        else row.metrics.max_theta_norm_net[static_cast<std::size_t>(col.net)] = x;
      }
    }
    r.rows.push_back(row);
  }
  return r;
}

std::vector<StudyRow> in_order(std::vector<StudyRow> rows, const std::vector<StudyRun>& order) {
  std::map<std::tuple<std::size_t, std::uint64_t, int>, std::size_t> rank;
  for (std::size_t i = 0; i < order.size(); ++i)
    rank.emplace(std::tuple(order[i].point, order[i].seed, static_cast<int>(order[i].method)), i);
  const auto key = [&](const StudyRow& r) {
    return rank.at(std::tuple(r.run.point, r.run.seed, static_cast<int>(r.run.method)));
  };
  std::sort(rows.begin(), rows.end(), [&](const StudyRow& a, const StudyRow& b) { return key(a) < key(b); });
  return rows;
}

void write_results(const fs::path& file, const Study& s, const std::vector<StudyRow>& rows) {
  std::string text = results_header(s);
  for (const StudyRow& r : rows) text += row_text(s, r);
  try {
    firmware::write_file_atomically(file, text);
  } catch (const firmware::ConfigError& e) {
    throw StudyError(e.what());
  }
}

ResultsAppender::ResultsAppender(const fs::path& file, const Study& s, std::size_t keep_bytes) : file_(file) {
  fd_ = ::open(file.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw StudyError(file.string() + ": cannot open for appending (" + std::strerror(errno) + ")");
  if (::ftruncate(fd_, static_cast<off_t>(keep_bytes)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0) {
    const int err = errno;
    ::close(fd_);
    throw StudyError(file.string() + ": cannot cut to its complete rows (" + std::strerror(err) + ")");
  }
  if (keep_bytes == 0) append(results_header(s));
}

ResultsAppender::~ResultsAppender() {
  if (fd_ >= 0) ::close(fd_);
}

void ResultsAppender::append(const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw StudyError(file_.string() + ": cannot append a row (" + std::strerror(n < 0 ? errno : EIO) +
                       "); the rows before it are kept and a new start resumes from them");
    done += static_cast<std::size_t>(n);
  }
  if (::fdatasync(fd_) != 0)
    throw StudyError(file_.string() + ": cannot sync a row (" + std::strerror(errno) + ")");
}

}  // namespace sslbpinn::simapp
