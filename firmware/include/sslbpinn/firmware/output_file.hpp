// SPDX-License-Identifier: Apache-2.0
// Output files: checked and locked before a run starts, and replaced atomically when written.
//
// A replaced output (weights, statistics and summary JSON, sslbpinn-sim's traces) is written to a
// temporary file in the same directory, fsynced and renamed over the old one, and the directory is
// fsynced: at any moment the path holds either the old file or the whole new one. A full disk, a
// signal or a power cut mid-write leaves the old file as it was (and perhaps a hidden temporary
// ".NAME.tmp-PID-N" beside it, after SIGKILL or a power cut). Such outputs must be regular files:
// a device, FIFO or socket cannot be replaced by rename, so it is refused before the run.
// A streamed output (sslbpinn-fw's telemetry CSV) is opened in place and written while the loop
// runs; it may be a FIFO or a character device (a reader process, /dev/null).
//
// Errors are ConfigError naming the file: bad paths from check/claim (before the run: bad input),
// write failures from AtomicFile (a runtime error, e.g. "No space left on device").
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "sslbpinn/firmware/config_error.hpp"
#include "sslbpinn/firmware/process_lock.hpp"

namespace sslbpinn::firmware {

enum class OutputKind { replaced, streamed };

// Throws ConfigError(source, key, "\"path\" (why)", allowed) unless `path` can be written as `kind`:
// its directory exists and a file can be created in it (tested by creating and removing one), the
// path is not a directory, and a replaced output is a regular file or does not exist yet.
void check_output_path(const std::filesystem::path& path, const std::string& key, const std::string& source,
                       OutputKind kind);

// An output checked and locked against every other process writing the same file (see
// ProcessLock::output_file_name); released when destroyed or when the process dies. FIFOs and
// devices (streamed outputs) are not locked: /dev/null may well have several writers.
class OutputClaim {
 public:
  // check_output_path, then the lock: throws ConfigError (bad path) or LockBusy, whose message
  // then names the key and the file ("telemetry.csv = \"x.csv\": in use by sslbpinn-fw pid 12").
  [[nodiscard]] static OutputClaim claim(const std::filesystem::path& path, const std::string& key,
                                         const std::string& source, OutputKind kind);
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  [[nodiscard]] bool locked() const noexcept { return lock_.held(); }

 private:
  OutputClaim(std::filesystem::path p, ProcessLock l) : path_(std::move(p)), lock_(std::move(l)) {}
  std::filesystem::path path_;
  ProcessLock lock_;
};

// A file written whole and then put in place by commit(); destroyed without commit() it removes
// its temporary file and leaves the target as it was. A symlink at the target is followed (its
// target is replaced, the link stays); an existing target's permission bits are kept.
class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Buffered; every byte is written (partial writes and EINTR retried).
  void write(std::string_view text);
  // Flush, fsync, rename over the target, fsync the directory.
  void commit();

  [[nodiscard]] const std::filesystem::path& temp_path() const noexcept { return temp_; }

 private:
  void flush();
  [[noreturn]] void fail(const char* what, int err);

  std::filesystem::path target_;    // as given (for messages)
  std::filesystem::path resolved_;  // symlinks followed
  std::filesystem::path temp_;
  int fd_ = -1;
  std::string buf_;
  bool done_ = false;  // committed, or failed and cleaned up
};

void write_file_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace sslbpinn::firmware
