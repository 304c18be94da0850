// SPDX-License-Identifier: Apache-2.0
// Parser for can-utils log files (`candump -L`, `candump -l`, the canplayer input format):
//
//   (1700000000.123456) vcan0 123#DEADBEEF            classic frame, 11-bit ID
//   (1700000000.123456) vcan0 12345678#11.22.33       classic frame, 29-bit ID ('.' optional)
//   (1700000000.123456) vcan0 123#R  /  123#R4        remote frame (optional DLC)
//   (1700000000.123456) vcan0 123#1122334455667788_C  classic 8-byte frame with raw DLC 9..15
//   (1700000000.123456) vcan0 123##1DEADBEEF          CAN FD frame: flags nibble, then data
//   (1700000000.123456) vcan0 20000080#0000000000000000   error frame (CAN_ERR_FLAG in the ID)
//
// An optional trailing direction mark (" T" transmitted, " R" received) is accepted. The ID
// width decides the format as in can-utils: 3 hex digits = standard, 8 = extended.
// Header-only, host-side (test checkers); it allocates freely.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <istream>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace sslbpinn::hil {

struct CandumpRecord {
  std::int64_t time_ns = 0;   // timestamp in the log (seconds since the epoch, in ns)
  std::string iface;          // interface name, e.g. "vcan0"
  std::uint32_t id = 0;       // 11- or 29-bit identifier; for error frames the error class bits
  bool extended = false;      // 29-bit identifier (false for error frames)
  bool rtr = false;           // remote transmission request
  bool error = false;         // error frame (CAN_ERR_FLAG was set)
  bool fd = false;            // CAN FD frame ("##" syntax)
  std::uint8_t fd_flags = 0;  // CAN FD flags nibble: 0x1 BRS, 0x2 ESI
  std::uint8_t len8_dlc = 0;  // raw DLC 9..15 of an 8-byte classic frame ("_X" suffix), else 0
  std::uint8_t len = 0;       // data length in bytes (for RTR: the requested DLC)
  std::array<std::uint8_t, 64> bytes{};
  char direction = 0;         // 'T' or 'R' when the log marks it, else 0

  [[nodiscard]] std::span<const std::uint8_t> data() const noexcept {
    return {bytes.data(), rtr ? std::size_t{0} : std::size_t{len}};
  }
  [[nodiscard]] double time_s() const noexcept { return static_cast<double>(time_ns) * 1e-9; }
};

inline constexpr std::uint8_t kCanFdBrs = 0x1;
inline constexpr std::uint8_t kCanFdEsi = 0x2;

namespace candump_detail {

inline int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

inline bool parse_hex_u32(std::string_view s, std::uint32_t& out) noexcept {
  if (s.empty() || s.size() > 8) return false;
  std::uint32_t v = 0;
  for (char c : s) {
    const int h = hex_value(c);
    if (h < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(h);
  }
  out = v;
  return true;
}

inline bool is_valid_fd_len(std::size_t n) noexcept {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

inline bool fail(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
  return false;
}

// "(1700000000.123456)" -> ns
inline bool parse_timestamp(std::string_view s, std::int64_t& ns, std::string* error) {
  if (s.size() < 3 || s.front() != '(' || s.back() != ')')
    return fail(error, "timestamp must look like (seconds.fraction)");
  s = s.substr(1, s.size() - 2);
  const std::size_t dot = s.find('.');
  const std::string_view sec = s.substr(0, dot);
  const std::string_view frac = dot == std::string_view::npos ? std::string_view{} : s.substr(dot + 1);
  if (sec.empty() || sec.size() > 12 || frac.size() > 9 ||
      (dot != std::string_view::npos && frac.empty()))
    return fail(error, "malformed timestamp");
  std::int64_t v = 0;
  for (char c : sec) {
    if (c < '0' || c > '9') return fail(error, "malformed timestamp");
    v = v * 10 + (c - '0');
  }
  std::int64_t f = 0;
  for (char c : frac) {
    if (c < '0' || c > '9') return fail(error, "malformed timestamp");
    f = f * 10 + (c - '0');
  }
  for (std::size_t i = frac.size(); i < 9; ++i) f *= 10;
  // 12 digits of seconds fit in int64 as seconds, not as nanoseconds.
  constexpr std::int64_t kMaxNs = std::numeric_limits<std::int64_t>::max();
  constexpr std::int64_t kNsPerS = 1'000'000'000;
  if (v > kMaxNs / kNsPerS || (v == kMaxNs / kNsPerS && f > kMaxNs % kNsPerS))
    return fail(error, "timestamp out of range: at most 9223372036.854775807 s");
  ns = v * kNsPerS + f;
  return true;
}

// Hex bytes with optional '.' separators between whole bytes.
inline bool parse_data(std::string_view s, std::size_t max_len, CandumpRecord& r, std::string* error) {
  std::size_t n = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= s.size()) return fail(error, "odd number of hex digits in the data");
    const int hi = hex_value(s[i]);
    const int lo = hex_value(s[i + 1]);
    if (hi < 0 || lo < 0) return fail(error, "non-hex character in the data");
    if (n >= max_len) return fail(error, "data longer than " + std::to_string(max_len) + " bytes");
    r.bytes[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  r.len = static_cast<std::uint8_t>(n);
  return true;
}

}  // namespace candump_detail

// Parses the frame part "<id>#<data>" / "<id>##<flags><data>" into r (time and iface untouched).
inline bool parse_candump_frame(std::string_view s, CandumpRecord& r, std::string* error = nullptr) {
  using namespace candump_detail;
  const std::size_t hash = s.find('#');
  if (hash == std::string_view::npos) return fail(error, "no '#' in the frame");
  const std::string_view id_text = s.substr(0, hash);
  std::uint32_t id = 0;
  if (!parse_hex_u32(id_text, id)) return fail(error, "malformed CAN ID '" + std::string(id_text) + "'");
  const std::int64_t time_ns = r.time_ns;
  std::string iface = std::move(r.iface);
  r = CandumpRecord{};
  r.time_ns = time_ns;
  r.iface = std::move(iface);
  if (id_text.size() == 3) {
    if (id > 0x7FF) return fail(error, "standard ID above 0x7FF");
    r.id = id;
  } else if (id_text.size() == 8) {
    constexpr std::uint32_t kErrFlag = 0x20000000U;
    if ((id & 0xC0000000U) != 0) return fail(error, "extended ID with EFF/RTR flag bits set");
    r.error = (id & kErrFlag) != 0;
    r.extended = !r.error;
    r.id = r.error ? (id & ~kErrFlag) : id;
  } else {
    return fail(error, "CAN ID must have 3 (standard) or 8 (extended) hex digits");
  }
  std::string_view rest = s.substr(hash + 1);
  if (!rest.empty() && rest.front() == '#') {  // CAN FD
    rest.remove_prefix(1);
    if (rest.empty()) return fail(error, "CAN FD frame without flags nibble");
    const int flags = hex_value(rest.front());
    if (flags < 0) return fail(error, "malformed CAN FD flags");
    if (r.error) return fail(error, "error frames are never CAN FD frames");
    r.fd = true;
    r.fd_flags = static_cast<std::uint8_t>(flags);
    if (!parse_data(rest.substr(1), 64, r, error)) return false;
    if (!is_valid_fd_len(r.len)) return fail(error, "invalid CAN FD length " + std::to_string(r.len));
    return true;
  }
  if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {
    r.rtr = true;
    rest.remove_prefix(1);
    if (rest.empty()) return true;
    const int dlc = hex_value(rest.front());
    if (rest.size() != 1 || dlc < 0 || dlc > 8) return fail(error, "malformed RTR DLC");
    r.len = static_cast<std::uint8_t>(dlc);
    return true;
  }
  const std::size_t us = rest.find('_');
  if (!parse_data(rest.substr(0, us), 8, r, error)) return false;
  if (us != std::string_view::npos) {
    const std::string_view raw = rest.substr(us + 1);
    const int dlc = raw.size() == 1 ? hex_value(raw.front()) : -1;
    if (dlc < 9 || r.len != 8) return fail(error, "'_X' raw DLC needs 8 data bytes and X in 9..F");
    r.len8_dlc = static_cast<std::uint8_t>(dlc);
  }
  return true;
}

// Parses one log line "(sec.frac) iface frame [T|R]". Returns nullopt (and the reason in
// *error) for malformed lines.
inline std::optional<CandumpRecord> parse_candump_line(std::string_view line,
                                                       std::string* error = nullptr) {
  using namespace candump_detail;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || line.back() == ' '))
    line.remove_suffix(1);
  std::array<std::string_view, 4> tok{};
  std::size_t n = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (n == tok.size()) {
      fail(error, "too many fields");
      return std::nullopt;
    }
    tok[n++] = line.substr(i, j - i);
    i = j;
  }
  if (n < 3) {
    fail(error, "expected '(timestamp) interface frame'");
    return std::nullopt;
  }
  CandumpRecord r;
  if (!parse_timestamp(tok[0], r.time_ns, error)) return std::nullopt;
  r.iface = std::string(tok[1]);
  if (!parse_candump_frame(tok[2], r, error)) return std::nullopt;
  if (n == 4) {
    if (tok[3] != "T" && tok[3] != "R") {
      fail(error, "unexpected trailing field '" + std::string(tok[3]) + "'");
      return std::nullopt;
    }
    r.direction = tok[3].front();
  }
  return r;
}

// Formats the frame part as candump -L does (upper-case hex, no separators).
inline std::string format_candump_frame(const CandumpRecord& r) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string s;
  const int id_digits = (r.extended || r.error) ? 8 : 3;
  const std::uint32_t id = r.error ? (r.id | 0x20000000U) : r.id;
  for (int d = id_digits - 1; d >= 0; --d) s += kHex[(id >> (4 * d)) & 0xFU];
  s += '#';
  if (r.fd) {
    s += '#';
    s += kHex[r.fd_flags & 0xFU];
  } else if (r.rtr) {
    s += 'R';
    if (r.len != 0) s += kHex[r.len & 0xFU];
    return s;
  }
  for (std::uint8_t b : r.data()) {
    s += kHex[b >> 4];
    s += kHex[b & 0xFU];
  }
  if (r.len8_dlc != 0) {
    s += '_';
    s += kHex[r.len8_dlc & 0xFU];
  }
  return s;
}

struct CandumpParseError {
  std::size_t line = 0;  // 1-based
  std::string text;
  std::string message;
};

struct CandumpLog {
  std::vector<CandumpRecord> records;
  std::vector<CandumpParseError> errors;  // malformed lines (empty lines are skipped silently)
};

inline CandumpLog parse_candump_log(std::istream& in) {
  CandumpLog log;
  std::string line;
  std::size_t no = 0;
  while (std::getline(in, line)) {
    ++no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::string err;
    if (auto r = parse_candump_line(line, &err)) {
      log.records.push_back(std::move(*r));
    } else {
      log.errors.push_back({no, line, err});
    }
  }
  return log;
}

// Throws std::runtime_error when the file cannot be opened.
inline CandumpLog read_candump_log(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open candump log '" + path + "'");
  return parse_candump_log(f);
}

}  // namespace sslbpinn::hil
