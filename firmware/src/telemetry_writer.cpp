// Telemetry thread: CSV rows with the sslbpinn-sim columns, transitions and the status line (see telemetry_writer.hpp).
#include "sslbpinn/firmware/telemetry_writer.hpp"

#include <chrono>
#include <cmath>
#include <deque>

#include "sslbpinn/core/types.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace sslbpinn::firmware {

std::vector<std::string> fw_csv_columns(bool gravity_net) {
  std::vector<std::string> c = {"t",  "q1", "q2", "qd1", "qd2", "q_d1", "q_d2", "e1", "e2",
                                "r1", "r2", "tau1", "tau2", "theta_M", "theta_C", "theta_F"};
  if (gravity_net) c.emplace_back("theta_G");
  for (const char* n : {"e", "tau", "ftilde", "ftilde_avg", "ftilde_des", "M", "C", "F", "Etilde", "skew"})
    c.emplace_back(n);
  return c;
}

struct TelemetryWriter::Impl {
  FwConfig cfg;
  ControlLoop* loop;
  std::FILE* log;
  std::FILE* csv = nullptr;
  sim::TwoLinkArm arm;
  std::size_t window;  // ticks in the trailing qdd average
  std::deque<core::Vec<2>> qdd_window;
  core::Vec<2> qdd_sum = core::Vec<2>::Zero();
  bool have_prev = false;
  TickRecord prev{}, last{};
  double e_sum_sq = 0.0;
  std::uint64_t e_count = 0;
  std::uint64_t records = 0;
  std::vector<Transition> transitions;
  // Status-line window.
  std::array<std::uint64_t, LatencyHistogram::kBins> bins_before{};
  std::uint64_t ticks_before = 0;
  std::chrono::steady_clock::time_point last_status = std::chrono::steady_clock::now();

  Impl(const FwConfig& c, ControlLoop& l, std::FILE* lg)
      : cfg(c), loop(&l), log(lg), arm(c.runtime.plant),
        window(static_cast<std::size_t>(std::max(1.0, std::round(c.runtime.simulation.qdd_average_window * c.loop.rate)))) {}

  void row(const TickRecord& r) {
    // qdd by backward difference of the measured qd (the firmware has no plant acceleration).
    core::Vec<2> qdd = core::Vec<2>::Constant(std::nan(""));
    if (have_prev && prev.tick + 1 == r.tick && r.dt > 0.0)
      qdd << (r.qd[0] - prev.qd[0]) / r.dt, (r.qd[1] - prev.qd[1]) / r.dt;
    if (std::isfinite(qdd(0)) && std::isfinite(qdd(1))) {
      qdd_window.push_back(qdd);
      qdd_sum += qdd;
      if (qdd_window.size() > window) {
        qdd_sum -= qdd_window.front();
        qdd_window.pop_front();
      }
    }
    const core::Vec<2> qdd_avg = qdd_window.empty() ? qdd : core::Vec<2>(qdd_sum / static_cast<double>(qdd_window.size()));
    const core::Vec<2> q(r.q[0], r.q[1]), qd(r.qd[0], r.qd[1]), qdd_d(r.qdd_d[0], r.qdd_d[1]);
    const core::Mat<2> dM = arm.M(q) - Eigen::Map<const core::Mat<2>>(r.phi_M.data());
    const core::Mat<2> dC = arm.C(q, qd) - Eigen::Map<const core::Mat<2>>(r.phi_C.data());
    const core::Vec<2> dF = arm.F(qd) - core::Vec<2>(r.phi_F[0], r.phi_F[1]);
    core::Vec<2> rest = dC * qd + dF;
    if (cfg.runtime.controller.gravity_net) rest += arm.G(q) - core::Vec<2>(r.phi_G[0], r.phi_G[1]);
    const double e = std::hypot(r.e[0], r.e[1]);
    if (r.stepped) {
      e_sum_sq += e * e;
      ++e_count;
    }
    if (csv == nullptr || (r.tick % cfg.telemetry.decimation) != 0) return;
    char buf[1024];
    int n = 0;
    const auto put = [&](double v) { n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "%.9g,", v); };
    put(r.t);
    for (const auto* a : {&r.q, &r.qd, &r.q_d, &r.e, &r.r, &r.tau}) {
      put((*a)[0]);
      put((*a)[1]);
    }
    for (std::size_t i = 0; i < (cfg.runtime.controller.gravity_net ? 4u : 3u); ++i) put(r.theta[i]);
    put(e);
    put(std::hypot(r.tau[0], r.tau[1]));
    put((dM * qdd + rest).norm());
    put((dM * qdd_avg + rest).norm());
    put((dM * qdd_d + rest).norm());
    put(dM.norm());
    put(dC.norm());
    put(dF.norm());
    put(r.etilde);
    put(r.skew);
    buf[n - 1] = '\n';
    std::fwrite(buf, 1, static_cast<std::size_t>(n), csv);
  }
};

TelemetryWriter::TelemetryWriter(const FwConfig& config, ControlLoop& loop, std::FILE* log)
    : impl_(std::make_unique<Impl>(config, loop, log)) {
  if (!config.telemetry.csv.empty()) {
    impl_->csv = std::fopen(config.telemetry.csv.c_str(), "w");
    if (impl_->csv == nullptr)
      throw ConfigError("", "telemetry.csv", config.telemetry.csv, "a file that can be written");
    const std::vector<std::string> cols = fw_csv_columns(config.runtime.controller.gravity_net);
    for (std::size_t i = 0; i < cols.size(); ++i) std::fprintf(impl_->csv, "%s%s", i ? "," : "", cols[i].c_str());
    std::fputc('\n', impl_->csv);
  }
}

TelemetryWriter::~TelemetryWriter() { stop(); }

void TelemetryWriter::start() { thread_ = std::thread([this] { loop_thread(); }); }

void TelemetryWriter::stop() {
  if (thread_.joinable()) {
    quit_ = true;
    thread_.join();
  }
  while (drain()) {
  }
  if (impl_->csv != nullptr) {
    std::fclose(impl_->csv);
    impl_->csv = nullptr;
  }
}

double TelemetryWriter::rms_tracking_error() const noexcept {
  return impl_->e_count == 0 ? std::nan("") : std::sqrt(impl_->e_sum_sq / static_cast<double>(impl_->e_count));
}

const std::vector<Transition>& TelemetryWriter::transitions() const noexcept { return impl_->transitions; }

bool TelemetryWriter::drain() {
  Impl& m = *impl_;
  bool any = false;
  Transition tr;
  while (m.loop->events().pop(tr)) {
    any = true;
    m.transitions.push_back(tr);
    if (m.log != nullptr)
      std::fprintf(m.log, "supervisor: tick %lld: %s -> %s (%s): %.*s\n", static_cast<long long>(tr.tick),
                   to_string(tr.from).data(), to_string(tr.to).data(), to_string(tr.reason).data(),
                   static_cast<int>(tr.text().size()), tr.text().data());
  }
  TickRecord r;
  while (m.loop->ticks().pop(r)) {
    any = true;
    m.row(r);
    m.prev = r;
    m.have_prev = true;
    m.last = r;
    ++m.records;
    if (m.csv != nullptr && r.tick % m.cfg.telemetry.decimation == 0) rows_.fetch_add(1);
  }
  return any;
}

void TelemetryWriter::status_line() {
  Impl& m = *impl_;
  const auto now = std::chrono::steady_clock::now();
  const double secs = std::chrono::duration<double>(now - m.last_status).count();
  if (secs < 1.0) return;
  m.last_status = now;
  LoopStats& s = m.loop->stats();
  std::array<std::uint64_t, LatencyHistogram::kBins> bins{};
  for (std::size_t i = 0; i < bins.size(); ++i) bins[i] = s.wakeup.bin(i);
  const Percentiles w = window_percentiles(bins, m.bins_before);
  m.bins_before = bins;
  const std::uint64_t ticks = s.ticks.load();
  const double rate = static_cast<double>(ticks - m.ticks_before) / secs;
  m.ticks_before = ticks;
  if (m.log != nullptr && m.cfg.telemetry.status)
    std::fprintf(m.log,
                 "status: t %.1f s  rate %.0f Hz  overruns %llu  latency p50 %.0f p99 %.0f max %.0f us  |e| %.4f rad  "
                 "%s  dropped %llu\n",
                 m.last.t, rate, static_cast<unsigned long long>(s.overruns.load()), w.p50, w.p99, w.max,
                 std::hypot(m.last.e[0], m.last.e[1]), to_string(m.last.state).data(),
                 static_cast<unsigned long long>(m.loop->ticks().dropped()));
}

void TelemetryWriter::loop_thread() {
  while (!quit_.load()) {
    if (!drain()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    status_line();
  }
}

}  // namespace sslbpinn::firmware
