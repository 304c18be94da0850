// sslbpinn-hil-driver: the core controller on the paper's trajectory through hal::CanArm on a
// SocketCAN interface, for the HIL tracking tests (until the firmware runs there).
//
//   sslbpinn-hil-driver --iface vcan0 --protocol mit|odrive --seconds 10 --t-max 80 --out DIR
//
// Tick k (t_k = start + k T): controller step on the joint feedback (the state at t_k), command
// the torques, write, then read_until(t_k + reply timeout). Against `sslbpinn-plant --lockstep`
// the plant integrates T with those torques before replying, so the reply read in tick k is the
// state at t_{k+1}: measure, compute tau, integrate -- the in-process loop. Tick 0 uses the
// feedback of the enable handshake (MIT: the enter-motor-mode replies; ODrive: the estimates
// streamed while idle), i.e. the initial state.
//
// Writes DIR/hil_driver.txt (key=value: counters, RMS, round-trip times), DIR/weights.txt (the
// initial weights, %.17g) and DIR/ticks.csv (k, q, qd, tau, fresh mask, round trip per tick).
// Exit status: 0 when every tick got its replies (or --allow-missing), 1 otherwise, 2 on setup errors.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "hil_reference.hpp"
#include "sslbpinn/hal/clock.hpp"
#include "sslbpinn/hal/can_arm.hpp"
#include "sslbpinn/hal/socketcan_bus.hpp"

namespace {

using namespace sslbpinn;

struct Tick {
  core::Vec<2> q, qd, tau;
  std::uint32_t fresh{0};
  std::int64_t rtt_ns[2]{-1, -1};
  std::int64_t late_ns{0};
};

std::int64_t percentile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sslbpinn-hil-driver: core controller through hal::CanArm on SocketCAN"};
  std::string iface, protocol = "mit", out_dir = ".";
  double seconds = 10.0, rate = 1000.0, t_max = 80.0;
  std::int64_t reply_timeout_us = 900;
  bool allow_missing = false;
  app.add_option("--iface", iface, "CAN interface")->required();
  app.add_option("--protocol", protocol, "mit or odrive")->check(CLI::IsMember({"mit", "odrive"}));
  app.add_option("--seconds", seconds, "duration of the trajectory [s] (default 10)");
  app.add_option("--rate", rate, "control rate [Hz] (default 1000)");
  app.add_option("--t-max", t_max, "MIT torque range +-T [N m], same as the plant's (default 80)");
  app.add_option("--reply-timeout-us", reply_timeout_us, "reply deadline after the tick start (default 900)");
  app.add_flag("--allow-missing", allow_missing, "exit 0 even when replies are missing (fault tests)");
  app.add_option("--out", out_dir, "output directory");
  CLI11_PARSE(app, argc, argv);

  const hal::MotorProtocol kind = protocol == "odrive" ? hal::MotorProtocol::odrive : hal::MotorProtocol::mit;
  hal::CanArmConfig cfg;
  cfg.joint_count = 2;
  for (std::size_t j = 0; j < 2; ++j) {
    cfg.joints[j].protocol = kind;
    hal::JointMapping& m = cfg.joints[j].mapping;
    m.motor_id = static_cast<std::uint32_t>(j + 1);
    m.mit_limits = hal::kAk80_9Limits;
    m.mit_limits.t_min = -t_max;
    m.mit_limits.t_max = t_max;
  }
  std::array<canid_t, hal::CanArm::kMaxReplyIds> ids{};
  const std::size_t n_ids = hal::CanArm::expected_reply_ids(cfg, 0, ids);
  auto bus = hal::SocketCanBus::open(iface, std::span<const canid_t>(ids.data(), n_ids), {.allow_fd = false});
  if (!bus) {
    std::fprintf(stderr, "sslbpinn-hil-driver: %s\n", bus.error().message.c_str());
    return 2;
  }
  hal::CanBus* const buses[] = {&bus.value()};
  auto created = hal::CanArm::create(buses, cfg);
  if (!created) {
    std::fprintf(stderr, "sslbpinn-hil-driver: %s\n", created.error().message.c_str());
    return 2;
  }
  hal::CanArm& drv = created.value();
  hal::MonotonicClock clock;
  if (const hal::ActuatorStatus s = drv.enable(clock.now_ns() + 3 * hal::kNsPerSecond); !s.ok()) {
    std::fprintf(stderr, "sslbpinn-hil-driver: enable failed: %.*s\n", static_cast<int>(s.what().size()),
                 s.what().data());
    return 2;
  }
  if (kind == hal::MotorProtocol::odrive) {
    // Start right after an idle estimate so none arrives between our first command and its round.
    (void)bus->wait_readable_until(clock.now_ns() + 100'000'000);
    (void)drv.read_until(clock.now_ns());
  }

  const auto ticks = static_cast<std::size_t>(std::llround(seconds * rate));
  const double dt = 1.0 / rate;
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate));
  const hil::Controller2::Weights w0 = hil::seeded_weights(0);
  hil::Controller2 ctl;
  ctl.reset(w0);
  const core::PaperTrajectory<2> traj;
  std::vector<Tick> log(ticks);  // allocated before the loop
  std::uint64_t failed_reads = 0, overruns = 0;

  const std::int64_t start = clock.now_ns() + 2 * period_ns;
  for (std::size_t k = 0; k < ticks; ++k) {
    const std::int64_t t_k = start + static_cast<std::int64_t>(k) * period_ns;
    clock.sleep_until(t_k);
    Tick& tk = log[k];
    tk.late_ns = clock.now_ns() - t_k;
    if (tk.late_ns > period_ns / 2) ++overruns;
    tk.q = core::Vec<2>(drv.feedback(0).position, drv.feedback(1).position);
    tk.qd = core::Vec<2>(drv.feedback(0).velocity, drv.feedback(1).velocity);
    tk.tau = ctl.step({tk.q, tk.qd}, traj.sample(static_cast<double>(k) * dt), dt);
    (void)drv.command_torque(std::span<const double>(tk.tau.data(), 2));
    const std::int64_t tx = clock.now_ns();
    (void)drv.write();
    if (!drv.read_until(t_k + reply_timeout_us * 1000).ok()) ++failed_reads;
    for (std::size_t j = 0; j < 2; ++j) {
      const hal::JointFeedback& fb = drv.feedback(j);
      if (fb.fresh) {
        tk.fresh |= 1U << j;
        tk.rtt_ns[j] = fb.rx_time_ns - tx;
      }
    }
  }
  (void)drv.disable(clock.now_ns() + hal::kNsPerSecond);

  // Results (after the loop: allocation is fine here).
  std::vector<core::Vec<2>> qs;
  std::vector<std::int64_t> rtts;
  double max_abs_tau = 0.0;
  std::int64_t max_late = 0;
  for (const Tick& t : log) {
    qs.push_back(t.q);
    max_abs_tau = std::max(max_abs_tau, t.tau.cwiseAbs().maxCoeff());
    max_late = std::max(max_late, t.late_ns);
    for (const std::int64_t r : t.rtt_ns)
      if (r >= 0) rtts.push_back(r);
  }
  const double rms = hil::tracking_rms(qs, dt);
  const hal::ActuatorCounters& c = drv.counters();
  const hal::CanCounters bc = bus->counters();
  FILE* f = std::fopen((out_dir + "/hil_driver.txt").c_str(), "w");
  FILE* wf = std::fopen((out_dir + "/weights.txt").c_str(), "w");
  FILE* tf = std::fopen((out_dir + "/ticks.csv").c_str(), "w");
  if (f == nullptr || wf == nullptr || tf == nullptr) {
    std::fprintf(stderr, "sslbpinn-hil-driver: cannot write into %s\n", out_dir.c_str());
    return 2;
  }
  std::fprintf(f,
               "protocol=%s\niface=%s\nticks=%zu\nrate_hz=%.17g\nt_max=%.17g\nrms=%.17g\nmax_abs_tau=%.17g\n"
               "commands_sent=%" PRIu64 "\nreplies=%" PRIu64 "\nmissing_replies=%" PRIu64 "\nfailed_reads=%" PRIu64
               "\nduplicate_replies=%" PRIu64 "\nwrong_id=%" PRIu64 "\nunknown_motor=%" PRIu64 "\nmalformed=%" PRIu64
               "\nout_of_range=%" PRIu64 "\ncommand_clamped=%" PRIu64 "\ntx_queue_full=%" PRIu64 "\ntx_errors=%" PRIu64
               "\ndrive_faults=%" PRIu64 "\nbus_unexpected=%" PRIu64 "\nbus_rx_overflow=%" PRIu64
               "\nbus_error_frames=%" PRIu64 "\nbus_off=%" PRIu64 "\noverruns=%" PRIu64 "\nmax_late_us=%" PRId64
               "\nrtt_us_p50=%.1f\nrtt_us_p99=%.1f\nrtt_us_max=%.1f\n",
               protocol.c_str(), iface.c_str(), ticks, rate, t_max, rms, max_abs_tau, c.commands_sent, c.replies,
               c.missing_replies, failed_reads, c.duplicate_replies, c.wrong_id, c.unknown_motor, c.malformed,
               c.out_of_range, c.command_clamped, c.tx_queue_full, c.tx_errors, c.drive_faults, bc.unexpected,
               bc.rx_overflow, bc.error_frames, bc.bus_off, overruns, max_late / 1000,
               static_cast<double>(percentile(rtts, 0.5)) / 1e3, static_cast<double>(percentile(rtts, 0.99)) / 1e3,
               static_cast<double>(percentile(rtts, 1.0)) / 1e3);
  for (const double x : hil::flatten(w0)) std::fprintf(wf, "%.17g\n", x);
  std::fprintf(tf, "k,q1,q2,qd1,qd2,tau1,tau2,fresh,rtt1_ns,rtt2_ns\n");
  for (std::size_t k = 0; k < ticks; ++k) {
    const Tick& t = log[k];
    std::fprintf(tf, "%zu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u,%" PRId64 ",%" PRId64 "\n", k, t.q(0), t.q(1),
                 t.qd(0), t.qd(1), t.tau(0), t.tau(1), t.fresh, t.rtt_ns[0], t.rtt_ns[1]);
  }
  std::fclose(f);
  std::fclose(wf);
  std::fclose(tf);
  std::printf("sslbpinn-hil-driver: %s, %zu ticks, rms %.6g rad, missing replies %" PRIu64
              ", rtt p50 %.1f us max %.1f us, overruns %" PRIu64 "\n",
              protocol.c_str(), ticks, rms, c.missing_replies, static_cast<double>(percentile(rtts, 0.5)) / 1e3,
              static_cast<double>(percentile(rtts, 1.0)) / 1e3, overruns);
  return (c.missing_replies == 0 || allow_missing) ? 0 : 1;
}
