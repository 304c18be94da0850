// SPDX-License-Identifier: Apache-2.0
// The non-real-time telemetry: one thread drains the rings, prints transitions and a status line a
// second and formats CSV rows; a second thread writes the rows, so a slow CSV reader (a pipe, a
// slow disk) never holds up the transitions, the status line or the draining of the rings.
//
// The CSV is complete or visibly not: rows the telemetry ring dropped, or that did not fit into
// the bounded buffer in front of a slow reader, leave a comment line "# gap: N rows missing
// (ticks A to B): why" where they would have been, and a clean close ends the file with
// "# end: N rows, M missing". A write error (ENOSPC, EPIPE) is reported once with the row number
// and strerror; the run goes on without the CSV, and csv_error() says so at the end.
// stop() waits at most close_timeout for a reader to take the rest.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/firmware/tick_csv.hpp"

namespace sslbpinn::firmware {

class UdpStateSender;

// The CSV's columns for the configuration (tick_csv.hpp): the metrics at the true state only
// with the in-process simulated arm.
[[nodiscard]] CsvLayout csv_layout(const FwConfig& config);

struct TelemetryOptions {
  // Formatted rows waiting for the CSV writer (about 20 s at 1 kHz); beyond it rows are dropped.
  std::size_t csv_buffer_bytes = std::size_t{8} << 20;
  std::chrono::milliseconds status_period{1000};
  // How long stop() waits for the CSV writer to finish (a slow or stalled reader) before it gives
  // up on the rows not yet written.
  std::chrono::milliseconds close_timeout{2000};
  // Where to print each joint's measured position and velocity every pose_period (--limp), with
  // the motor-side position the reading corresponds to (for setting zero_offset); nullptr: nowhere.
  std::FILE* pose_lines = nullptr;
  std::chrono::milliseconds pose_period{200};
  // Where every record also goes (it sends one in telemetry.udp_decimation); nullptr: nowhere.
  UdpStateSender* state_udp = nullptr;
};

class TelemetryWriter {
 public:
  // Opens the CSV and writes its header (throws ConfigError naming telemetry.csv when either
  // fails: /dev/full fails here, before the first tick); `log` gets the status lines,
  // transitions and CSV errors (stderr in sslbpinn-fw).
  TelemetryWriter(const FwConfig& config, ControlLoop& loop, std::FILE* log, TelemetryOptions options = {});
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  void start();
  // Drains what is left, ends and closes the CSV and joins the threads.
  void stop();
  // CSV data rows in the file (complete lines) and rows that are not (dropped or not written).
  [[nodiscard]] std::uint64_t rows_written() const noexcept;
  [[nodiscard]] std::uint64_t rows_dropped() const noexcept;
  // The first CSV write error ("telemetry.csv x: write failed after row N: ..."); empty if none.
  [[nodiscard]] std::string csv_error() const;
  // RMS tracking error |e| over the ticks the controller ran (all drained records).
  [[nodiscard]] double rms_tracking_error() const noexcept;
  // Every supervisor transition logged so far, in order; complete after stop().
  [[nodiscard]] const std::vector<Transition>& transitions() const noexcept;

 private:
  void loop_thread();
  bool drain();
  void status_line();
  void pose_line();

  struct Impl;
  struct Csv;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<Csv> csv_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace sslbpinn::firmware
