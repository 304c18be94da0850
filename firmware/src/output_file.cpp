// SPDX-License-Identifier: Apache-2.0
// Output paths checked and locked before a run; files replaced by temp file + fsync + rename (see output_file.hpp).
#include "sslbpinn/firmware/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

namespace sslbpinn::firmware {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kWriteChunk = 64 * 1024;

std::string type_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

fs::path directory_of(const fs::path& p) {
  const fs::path d = p.parent_path();
  return d.empty() ? fs::path(".") : d;
}

// A unique name in the target's directory (pid and a per-process counter; O_EXCL makes sure).
fs::path temporary_beside(const fs::path& target, const char* what) {
  static std::atomic<unsigned> counter{0};
  std::string name = ".";
  name.append(target.filename().string(), 0, 180);
  name += '.';
  name += what;
  name += '-';
  name += std::to_string(::getpid());
  name += '-';
  name += std::to_string(counter.fetch_add(1));
  return directory_of(target) / name;
}

// Writes all of [p, p + n); false with errno set on failure.
bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (w == 0) {
      errno = ENOSPC;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

void check_output_path(const fs::path& path, const std::string& key, const std::string& source, OutputKind kind) {
  const std::string shown = '"' + shorten_echo(path.string(), kMaxPathEcho) + '"';
  const std::string allowed = kind == OutputKind::replaced
                                  ? "a regular file, or a new file name, in an existing writable directory"
                                  : "a file in an existing writable directory, a FIFO or a character device";
  const auto bad = [&](const std::string& why) {
    throw ConfigError(ConfigError::Composed{}, source, key, shown + " (" + why + ")", allowed);
  };
  if (path.empty()) bad("empty");
  if (!path.has_filename()) bad("names a directory");

  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) bad("is a directory");
    if (!S_ISREG(st.st_mode)) {
      if (kind == OutputKind::replaced) bad("is " + type_of(st.st_mode) + ", which cannot be replaced by rename");
      if (!S_ISFIFO(st.st_mode) && !S_ISCHR(st.st_mode)) bad("is " + type_of(st.st_mode));
      return;  // written directly; a FIFO's open waits for its reader
    }
    if (kind == OutputKind::streamed) {
      // Written in place: the file itself must open for writing (no O_TRUNC: nothing changes yet).
      const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
      if (fd < 0) bad(std::string("cannot be opened for writing: ") + std::strerror(errno));
      ::close(fd);
      return;
    }
  } else if (errno != ENOENT && errno != ENOTDIR) {
    bad(std::strerror(errno));
  }

  const fs::path dir = directory_of(path);
  const std::string dir_shown = shorten_echo(dir.string(), kMaxPathEcho);
  if (::stat(dir.c_str(), &st) != 0) {
    if (errno == ENOENT) bad("directory " + dir_shown + " does not exist");
    bad("directory " + dir_shown + ": " + std::strerror(errno));
  }
  if (!S_ISDIR(st.st_mode)) bad(dir_shown + " is not a directory");
  const fs::path probe = temporary_beside(path, "check");
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) bad("cannot create a file in " + dir_shown + ": " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

OutputClaim OutputClaim::claim(const fs::path& path, const std::string& key, const std::string& source,
                               OutputKind kind) {
  check_output_path(path, key, source, kind);
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) return OutputClaim(path, ProcessLock());
  const std::string subject = (source.empty() ? "" : source + ": ") + key + " = \"" + path.string() + '"';
  try {
    return OutputClaim(path, ProcessLock::acquire(ProcessLock::output_file_name(path)));
  } catch (const LockBusy& e) {
    if (e.holder() == ::getpid())
      throw ConfigError(ConfigError::Composed{}, source, key,
                        '"' + shorten_echo(path.string(), kMaxPathEcho) + "\" (the file of another output)",
                        "a file no other output of this run writes");
    throw LockBusy(e.holder(), e.program(), subject);
  }
}

AtomicFile::AtomicFile(const fs::path& target) : target_(target), resolved_(target) {
  std::error_code ec;
  if (fs::is_symlink(target, ec)) {
    const fs::path r = fs::weakly_canonical(fs::absolute(target), ec);
    if (!ec) resolved_ = r;
  }
  struct stat st {};
  const bool exists = ::stat(resolved_.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode))
    throw ConfigError(target.string(), "", "is " + type_of(st.st_mode) + ", which cannot be replaced by rename",
                      "a regular file, or a new file name, in an existing writable directory");
  temp_ = temporary_beside(resolved_, "tmp");
  fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ < 0)
    throw ConfigError(target.string(), "", std::string("cannot be opened for writing (") + std::strerror(errno) + ")",
                      "a writable path");
  if (exists) (void)::fchmod(fd_, st.st_mode & 07777);
}

AtomicFile::~AtomicFile() {
  if (done_) return;
  if (fd_ >= 0) ::close(fd_);
  ::unlink(temp_.c_str());
}

void AtomicFile::write(std::string_view text) {
  buf_.append(text);
  if (buf_.size() >= kWriteChunk) flush();
}

void AtomicFile::flush() {
  if (!write_all(fd_, buf_.data(), buf_.size())) fail("write", errno);
  buf_.clear();
}

void AtomicFile::commit() {
  flush();
  if (::fsync(fd_) != 0) fail("fsync", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("close", errno);
  if (::rename(temp_.c_str(), resolved_.c_str()) != 0) fail("rename", errno);
  done_ = true;
  // The rename itself is durable once the directory is synced (EINVAL: a file system without).
  const int dir = ::open(directory_of(resolved_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    const bool ok = ::fsync(dir) == 0 || errno == EINVAL;
    const int err = errno;
    ::close(dir);
    if (!ok)
      throw ConfigError(target_.string(), "",
                        std::string("written, but its directory could not be synced (") + std::strerror(err) + ")",
                        "a working file system");
  }
}

void AtomicFile::fail(const char* what, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(temp_.c_str());
  done_ = true;
  throw ConfigError(target_.string(), "",
                    std::string(what) + " failed (" + std::strerror(err) + "), the previous file is left as it was",
                    "a writable file system with free space");
}

void write_file_atomically(const fs::path& path, std::string_view text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

}  // namespace sslbpinn::firmware
