// SPDX-License-Identifier: Apache-2.0
// Telemetry: the drain thread (rings, transitions, status line, CSV rows) and the CSV writer thread (see telemetry_writer.hpp).
#include "sslbpinn/firmware/telemetry_writer.hpp"

#include "sslbpinn/firmware/udp_state_sender.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <deque>
#include <mutex>
#include <string_view>


namespace sslbpinn::firmware {
namespace {

constexpr std::size_t kRecordsPerRound = 2048;  // then the status line has its turn
constexpr int kGaveUp = -1;                      // "error" of a write abandoned at close

// A CSV reader (or the log's) that goes away raises SIGPIPE, which would end the process before
// the drives are disabled; blocked in the telemetry threads, it becomes EPIPE, an error we report.
void block_sigpipe() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

// Ticks k in [a, b) with k % every == 0: the CSV rows of those ticks.
std::uint64_t rows_in(std::int64_t a, std::int64_t b, std::int64_t every) {
  const auto up = [every](std::int64_t x) { return (x + every - 1) / every; };
  return b > a ? static_cast<std::uint64_t>(up(b) - up(a)) : 0u;
}

}  // namespace

// The CSV file and its writer thread. The drain side (row, gap, submit, finish) runs on one
// thread at a time: the drain thread, then the caller of stop().
struct TelemetryWriter::Csv {
  struct Chunk {
    std::string text;
    std::vector<std::size_t> row_ends;  // offset after each data row's '\n'
  };

  std::string path;
  std::FILE* log;
  TelemetryOptions opt;
  int fd = -1;
  bool regular = false;

  // Drain side.
  Chunk building;
  std::uint64_t rows_accepted = 0;
  std::uint64_t behind = 0;  // rows dropped in front of the full buffer since the last marker
  std::int64_t behind_first = 0, behind_last = 0;
  bool finished_called = false;

  // Shared with the writer thread.
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Chunk> queue;
  bool header_done = false, closing = false, writer_done = false;
  int header_error = 0;
  std::string error;
  std::atomic<std::size_t> queued_bytes{0};
  std::atomic<bool> failed{false}, abandon{false};
  std::atomic<std::uint64_t> written{0}, dropped{0};
  std::thread thread;

  Csv(const std::string& file, const std::string& header, std::FILE* lg, const TelemetryOptions& o)
      : path(file), log(lg), opt(o) {
    fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOCTTY, 0666);
    if (fd < 0)
      throw ConfigError(file, "", std::string("telemetry.csv: cannot be opened (") + std::strerror(errno) + ")",
                        "a file that can be written");
    struct stat st {};
    regular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
    // The header is the writer thread's first write (SIGPIPE is blocked there): wait for it.
    thread = std::thread([this, header] { run(header); });
    std::unique_lock lk(mu);
    cv.wait(lk, [this] { return header_done; });
    if (header_error != 0) {
      const int e = header_error;
      lk.unlock();
      close_and_join();
      throw ConfigError(file, "", std::string("telemetry.csv: writing the header failed (") + std::strerror(e) + ")",
                        "a file that can be written");
    }
  }
  ~Csv() { close_and_join(); }

  void close_and_join() {
    {
      std::lock_guard lk(mu);
      closing = true;
    }
    cv.notify_all();
    if (thread.joinable()) thread.join();
    if (fd >= 0) ::close(fd);
    fd = -1;
  }

  void row(std::int64_t tick, std::string_view text) {
    if (failed.load()) {
      dropped.fetch_add(1);
      return;
    }
    if (queued_bytes.load() + building.text.size() + text.size() > opt.csv_buffer_bytes) {
      if (behind++ == 0) behind_first = tick;
      behind_last = tick;
      dropped.fetch_add(1);
      return;
    }
    mark_behind();
    building.text.append(text);
    building.row_ends.push_back(building.text.size());
    ++rows_accepted;
  }

  // Rows of ticks [first, last] that never reached the CSV.
  void gap(std::int64_t first, std::int64_t last, std::uint64_t rows, const char* why) {
    dropped.fetch_add(rows);
    if (failed.load()) return;
    mark_behind();
    gap_line(first, last, rows, why);
  }

  void mark_behind() {
    if (behind == 0) return;
    gap_line(behind_first, behind_last, behind, "the CSV writer fell behind");
    behind = 0;
  }

  void gap_line(std::int64_t first, std::int64_t last, std::uint64_t rows, const char* why) {
    char line[160];
    const int n = std::snprintf(line, sizeof line, "# gap: %llu rows missing (ticks %lld to %lld): %s\n",
                                static_cast<unsigned long long>(rows), static_cast<long long>(first),
                                static_cast<long long>(last), why);
    building.text.append(line, static_cast<std::size_t>(n));
  }

  // Hands the rows formatted so far to the writer.
  void submit() {
    if (building.text.empty()) return;
    queued_bytes.fetch_add(building.text.size());
    {
      std::lock_guard lk(mu);
      queue.push_back(std::move(building));
    }
    building = Chunk{};
    cv.notify_all();
  }

  // The trailer, then waits up to close_timeout for the writer to write everything.
  void finish() {
    if (finished_called) return;
    finished_called = true;
    mark_behind();
    if (!failed.load()) {
      char line[96];
      const int n = std::snprintf(line, sizeof line, "# end: %llu rows, %llu missing\n",
                                  static_cast<unsigned long long>(rows_accepted),
                                  static_cast<unsigned long long>(dropped.load()));
      building.text.append(line, static_cast<std::size_t>(n));
    }
    submit();
    std::unique_lock lk(mu);
    closing = true;
    cv.notify_all();
    if (!cv.wait_for(lk, opt.close_timeout, [this] { return writer_done; })) abandon = true;
    lk.unlock();
    close_and_join();
  }

  // The writer thread: the header, then the chunks as they come, then fsync.
  void run(const std::string& header) {
    block_sigpipe();
    int err = 0;
    (void)put(header.data(), header.size(), err);
    {
      std::lock_guard lk(mu);
      header_done = true;
      header_error = err;
    }
    cv.notify_all();
    if (err != 0) return;
    // A FIFO or terminal may stall: never block in write, so a close can give up (close_timeout).
    if (!regular) (void)::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    std::unique_lock lk(mu);
    for (;;) {
      cv.wait(lk, [this] { return !queue.empty() || closing; });
      if (queue.empty()) break;
      Chunk c = std::move(queue.front());
      queue.pop_front();
      lk.unlock();
      if (failed.load()) {
        dropped.fetch_add(c.row_ends.size());
      } else {
        write_chunk(c);
      }
      queued_bytes.fetch_sub(c.text.size());
      lk.lock();
    }
    lk.unlock();
    if (regular && !failed.load() && ::fsync(fd) != 0) fail(errno);
    lk.lock();
    writer_done = true;
    cv.notify_all();
  }

  void write_chunk(const Chunk& c) {
    int err = 0;
    const std::size_t off = put(c.text.data(), c.text.size(), err);
    const auto complete =
        static_cast<std::uint64_t>(std::upper_bound(c.row_ends.begin(), c.row_ends.end(), off) - c.row_ends.begin());
    written.fetch_add(complete);
    if (err != 0) {
      dropped.fetch_add(c.row_ends.size() - complete);
      fail(err);
    }
  }

  // Writes [p, p + n) unless an error; returns the bytes written, err = errno (0: all written).
  std::size_t put(const char* p, std::size_t n, int& err) {
    std::size_t off = 0;
    err = 0;
    while (off < n) {
      const ssize_t w = ::write(fd, p + off, n - off);
      if (w > 0) {
        off += static_cast<std::size_t>(w);
      } else if (w < 0 && errno == EINTR) {
        continue;
      } else if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (abandon.load()) {
          err = kGaveUp;
          break;
        }
        pollfd pfd{fd, POLLOUT, 0};
        (void)::poll(&pfd, 1, 50);
      } else {
        err = w < 0 ? errno : ENOSPC;
        break;
      }
    }
    return off;
  }

  // The first error stops the CSV; reported once.
  void fail(int err) {
    if (failed.exchange(true)) return;
    std::string m = "telemetry.csv " + path + ": ";
    if (err == kGaveUp) {
      m += "the reader did not take the rest within " + std::to_string(opt.close_timeout.count()) +
           " ms of the end; the rows after row " + std::to_string(written.load()) + " are not written";
    } else {
      m += "write failed after row " + std::to_string(written.load()) + ": " + std::strerror(err) +
           "; the run goes on without the CSV";
    }
    if (log != nullptr) std::fprintf(log, "telemetry: %s\n", m.c_str());
    std::lock_guard lk(mu);
    error = m;
  }
};

struct TelemetryWriter::Impl {
  FwConfig cfg;
  ControlLoop* loop;
  std::FILE* log;
  TelemetryOptions opt;
  CsvLayout layout;
  Csv* csv = nullptr;
  TickRecord last{};
  std::int64_t next_tick = 0;  // the tick the next record should have
  double e_sum_sq = 0.0;
  std::uint64_t e_count = 0;
  std::uint64_t records = 0;
  std::vector<Transition> transitions;
  // Status-line window.
  std::array<std::uint64_t, LatencyHistogram::kBins> bins_before{};
  std::uint64_t ticks_before = 0;
  std::chrono::steady_clock::time_point last_status = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_pose{};

  Impl(const FwConfig& c, ControlLoop& l, std::FILE* lg, const TelemetryOptions& o)
      : cfg(c), loop(&l), log(lg), opt(o), layout(csv_layout(c)) {}

  // Ticks the ring dropped before `tick`: a gap in the CSV.
  void check_gap(std::int64_t tick) {
    if (csv != nullptr && tick > next_tick) {
      const std::uint64_t rows = rows_in(next_tick, tick, cfg.telemetry.decimation);
      if (rows > 0) csv->gap(next_tick, tick - 1, rows, "the telemetry ring was full");
    }
    next_tick = std::max(next_tick, tick + 1);
  }

  void row(const TickRecord& r) {
    if (opt.state_udp != nullptr) opt.state_udp->offer(r, to_string(r.state));
    if (r.stepped) {
      const double e = joint_norm(r.e, r.joints);
      e_sum_sq += e * e;
      ++e_count;
    }
    if (csv == nullptr || (r.tick % cfg.telemetry.decimation) != 0) return;
    char buf[kMaxCsvRowBytes];
    const std::size_t n = format_csv_row(r, layout, buf, sizeof buf);
    csv->row(r.tick, std::string_view(buf, n));
  }
};

CsvLayout csv_layout(const FwConfig& c) {
  CsvLayout l;
  for (const JointConfig& j : c.joints) l.joint_names.push_back(j.name);
  l.gravity_net = c.runtime.controller.gravity_net;
  l.truth = c.bus.is_sim();
  return l;
}

TelemetryWriter::TelemetryWriter(const FwConfig& config, ControlLoop& loop, std::FILE* log, TelemetryOptions options)
    : impl_(std::make_unique<Impl>(config, loop, log, options)) {
  if (!config.telemetry.csv.empty()) {
    csv_ = std::make_unique<Csv>(config.telemetry.csv, csv_header(impl_->layout), log, options);
    impl_->csv = csv_.get();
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
  if (csv_ != nullptr && !csv_->finished_called) {
    // Ticks after the last record drained were dropped by the ring.
    impl_->check_gap(impl_->loop->tick_count());
    csv_->finish();
  }
}

std::uint64_t TelemetryWriter::rows_written() const noexcept { return csv_ ? csv_->written.load() : 0u; }
std::uint64_t TelemetryWriter::rows_dropped() const noexcept { return csv_ ? csv_->dropped.load() : 0u; }

std::string TelemetryWriter::csv_error() const {
  if (!csv_) return {};
  std::lock_guard lk(csv_->mu);
  return csv_->error;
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
  for (std::size_t n = 0; n < kRecordsPerRound && m.loop->ticks().pop(r); ++n) {
    any = true;
    m.check_gap(r.tick);
    m.row(r);
    m.last = r;
    ++m.records;
  }
  if (m.csv != nullptr) m.csv->submit();
  return any;
}

void TelemetryWriter::status_line() {
  Impl& m = *impl_;
  const auto now = std::chrono::steady_clock::now();
  const double secs = std::chrono::duration<double>(now - m.last_status).count();
  if (now - m.last_status < m.opt.status_period) return;
  m.last_status = now;
  LoopStats& s = m.loop->stats();
  std::array<std::uint64_t, LatencyHistogram::kBins> bins{};
  for (std::size_t i = 0; i < bins.size(); ++i) bins[i] = s.wakeup.bin(i);
  const Percentiles w = window_percentiles(bins, m.bins_before);
  m.bins_before = bins;
  const std::uint64_t ticks = s.ticks.load();
  const double rate = static_cast<double>(ticks - m.ticks_before) / secs;
  m.ticks_before = ticks;
  char csv[64] = "";
  if (csv_ != nullptr)
    std::snprintf(csv, sizeof csv, "  csv rows %llu missing %llu", static_cast<unsigned long long>(rows_written()),
                  static_cast<unsigned long long>(rows_dropped()));
  if (m.log != nullptr && m.cfg.telemetry.status)
    std::fprintf(m.log,
                 "status: t %.1f s  rate %.0f Hz  overruns %llu  latency p50 %.0f p99 %.0f max %.0f us  |e| %.4f rad  "
                 "%s  dropped %llu%s\n",
                 m.last.t, rate, static_cast<unsigned long long>(s.overruns.load()), w.p50, w.p99, w.max,
                 joint_norm(m.last.e, m.last.joints), to_string(m.last.state).data(),
                 static_cast<unsigned long long>(m.loop->ticks().dropped()), csv);
}

void TelemetryWriter::pose_line() {
  Impl& m = *impl_;
  if (m.opt.pose_lines == nullptr || m.records == 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - m.last_pose < m.opt.pose_period) return;
  m.last_pose = now;
  const TickRecord& r = m.last;
  std::string line;
  char buf[160];
  std::snprintf(buf, sizeof buf, "limp: t %7.2f s  %s", r.t, to_string(r.state).data());
  line += buf;
  for (int j = 0; j < r.joints; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const JointConfig& jc = m.cfg.joints[u];
    // joint = sign (motor - zero_offset) / gear_ratio, so the motor reads this here.
    const double motor = jc.zero_offset + jc.sign * jc.gear_ratio * r.q[u];
    std::snprintf(buf, sizeof buf, "  | %s q %+.4f rad qd %+.3f rad/s (motor %+.4f)%s", jc.name.c_str(), r.q[u],
                  r.qd[u], motor, (r.stale_mask >> j) & 1u ? " stale" : "");
    line += buf;
  }
  line += '\n';
  std::fputs(line.c_str(), m.opt.pose_lines);
  std::fflush(m.opt.pose_lines);
}

void TelemetryWriter::loop_thread() {
  block_sigpipe();
  while (!quit_.load()) {
    if (!drain()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    status_line();
    pose_line();
  }
}

}  // namespace sslbpinn::firmware
