// The non-real-time telemetry thread: drains the rings, writes the CSV, prints transitions and a status line a second.
#pragma once

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "sslbpinn/firmware/control_loop.hpp"

namespace sslbpinn::firmware {

// Column names of the CSV: those of sslbpinn-sim's --csv.
[[nodiscard]] std::vector<std::string> fw_csv_columns(bool gravity_net);

class TelemetryWriter {
 public:
  // Opens the CSV (throws ConfigError naming telemetry.csv when it cannot); `log` gets the status
  // lines and transitions (stderr in sslbpinn-fw).
  TelemetryWriter(const FwConfig& config, ControlLoop& loop, std::FILE* log);
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  void start();
  // Drains what is left, closes the CSV and joins the thread.
  void stop();
  [[nodiscard]] std::uint64_t rows_written() const noexcept { return rows_.load(); }
  // RMS tracking error |e| over the ticks the controller ran (all drained records).
  [[nodiscard]] double rms_tracking_error() const noexcept;
  // Every supervisor transition logged so far, in order; complete after stop().
  [[nodiscard]] const std::vector<Transition>& transitions() const noexcept;

 private:
  void loop_thread();
  bool drain();
  void status_line();

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> quit_{false};
  std::atomic<std::uint64_t> rows_{0};
  std::thread thread_;
};

}  // namespace sslbpinn::firmware
