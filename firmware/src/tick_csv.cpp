// SPDX-License-Identifier: Apache-2.0
// The per-tick CSV columns and rows (see tick_csv.hpp).
#include "sslbpinn/firmware/tick_csv.hpp"

#include <cmath>
#include <cstdio>

namespace sslbpinn::firmware {
namespace {

constexpr const char* kJointColumns[] = {"q_", "qd_", "q_d_", "e_", "r_", "tau_"};
constexpr Rms kTruthColumns[] = {Rms::ftilde, Rms::ftilde_avg, Rms::ftilde_des, Rms::M, Rms::C, Rms::F};


}  // namespace

std::vector<std::string> csv_columns(const CsvLayout& l) {
  std::vector<std::string> c = {"t"};
  for (const char* base : kJointColumns)
    for (const std::string& name : l.joint_names) c.push_back(base + name);
  for (const char* n : {"theta_M", "theta_C", "theta_F"}) c.emplace_back(n);
  if (l.gravity_net) c.emplace_back("theta_G");
  c.emplace_back("e");
  c.emplace_back("tau");
  if (l.truth) {
    c.emplace_back("e_true");
    for (Rms r : kTruthColumns) c.emplace_back(info(r).name);
  }
  c.emplace_back("Etilde");
  c.emplace_back("skew");
  c.emplace_back("approach");
  return c;
}

std::string csv_header(const CsvLayout& l) {
  std::string h;
  for (const std::string& c : csv_columns(l)) h += (h.empty() ? "" : ",") + c;
  return h + "\n";
}

std::size_t format_csv_row(const TickRecord& r, const CsvLayout& l, char* buf, std::size_t size) noexcept {
  std::size_t n = 0;
  bool fits = true;
  const auto put = [&](double v) {
    if (!fits) return;
    const int w = std::snprintf(buf + n, size - n, "%.9g,", v);
    if (w < 0 || static_cast<std::size_t>(w) >= size - n) {
      fits = false;
      return;
    }
    n += static_cast<std::size_t>(w);
  };
  const int joints = r.joints;
  put(r.t);
  for (const JointValues* a : {&r.q, &r.qd, &r.q_d, &r.e, &r.r, &r.tau})
    for (int j = 0; j < joints; ++j) put((*a)[static_cast<std::size_t>(j)]);
  for (std::size_t i = 0; i < (l.gravity_net ? 4u : 3u); ++i) put(r.theta[i]);
  put(joint_norm(r.e, joints));
  put(joint_norm(r.tau, joints));
  if (l.truth) {
    const auto truth = [&](Rms k) { return r.has_truth ? r.truth[static_cast<std::size_t>(k)] : std::nan(""); };
    put(truth(Rms::e));
    for (Rms k : kTruthColumns) put(truth(k));
  }
  put(r.etilde);
  put(r.skew);
  put(r.approach ? 1.0 : 0.0);
  if (!fits || n == 0) return 0;
  buf[n - 1] = '\n';
  return n;
}

}  // namespace sslbpinn::firmware
