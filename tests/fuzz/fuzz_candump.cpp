// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the candump log parser (tests/hil/candump_log.hpp).
//
// Properties, for any text:
//   - a refused line comes with a reason;
//   - an accepted line is a frame the kernel could carry: a non-negative time, an 11-bit ID for
//     standard frames and 29 bits otherwise, at most 8 bytes (classic) or a valid CAN FD length,
//     a raw DLC 9..15 only on 8-byte classic data frames, no FD error frames;
//   - an accepted line, written back as candump -L writes it (timestamp with 9 digits, the
//     frame by format_candump_frame), parses to the same record;
//   - parse_candump_log returns one record or one error per non-blank line.
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>

#include "candump_log.hpp"
#include "fuzz_check.hpp"

namespace hil = sslbpinn::hil;

namespace {

bool same(const hil::CandumpRecord& a, const hil::CandumpRecord& b) {
  return a.time_ns == b.time_ns && a.iface == b.iface && a.id == b.id && a.extended == b.extended &&
         a.rtr == b.rtr && a.error == b.error && a.fd == b.fd && a.fd_flags == b.fd_flags &&
         a.len8_dlc == b.len8_dlc && a.len == b.len && a.bytes == b.bytes && a.direction == b.direction;
}

std::string format_line(const hil::CandumpRecord& r) {
  std::string frac = std::to_string(r.time_ns % 1'000'000'000);
  frac.insert(0, 9 - frac.size(), '0');
  std::string line = "(" + std::to_string(r.time_ns / 1'000'000'000) + "." + frac + ") " + r.iface + " " +
                     hil::format_candump_frame(r);
  if (r.direction != 0) line += std::string(" ") + r.direction;
  return line;
}

void check_record(const hil::CandumpRecord& r, std::string_view line) {
  const int n = static_cast<int>(line.size());
  FUZZ_CHECK(r.time_ns >= 0, "negative time %lld from '%.*s'", static_cast<long long>(r.time_ns), n, line.data());
  FUZZ_CHECK(!r.iface.empty() && r.iface.find_first_of(" \t") == std::string::npos, "interface '%s'",
             r.iface.c_str());
  FUZZ_CHECK(!(r.extended && r.error), "extended error frame");
  FUZZ_CHECK(r.id <= ((r.extended || r.error) ? 0x1FFFFFFFU : 0x7FFU), "ID %X (extended %d, error %d)", r.id,
             r.extended, r.error);
  if (r.fd) {
    FUZZ_CHECK(!r.rtr && !r.error && r.len8_dlc == 0 && hil::candump_detail::is_valid_fd_len(r.len),
               "FD frame len %u rtr %d error %d", r.len, r.rtr, r.error);
    FUZZ_CHECK(r.fd_flags <= 0xF, "FD flags %X", r.fd_flags);
  } else {
    FUZZ_CHECK(r.len <= 8 && r.fd_flags == 0, "classic frame len %u", r.len);
  }
  FUZZ_CHECK(r.len8_dlc == 0 || (r.len8_dlc >= 9 && r.len8_dlc <= 15 && r.len == 8 && !r.rtr && !r.fd),
             "raw DLC %u with len %u", r.len8_dlc, r.len);
  FUZZ_CHECK(r.data().size() == (r.rtr ? 0U : r.len), "data() has %zu bytes, len %u", r.data().size(), r.len);
  FUZZ_CHECK(r.direction == 0 || r.direction == 'T' || r.direction == 'R', "direction %d", r.direction);

  const std::string again = format_line(r);
  std::string err;
  const auto back = hil::parse_candump_line(again, &err);
  FUZZ_CHECK(back.has_value(), "'%.*s' written back as '%s' does not parse: %s", n, line.data(), again.c_str(),
             err.c_str());
  FUZZ_CHECK(same(*back, r), "'%.*s' written back as '%s' parses differently", n, line.data(), again.c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);

  std::size_t non_blank = 0;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ++non_blank;
    std::string err;
    const auto r = hil::parse_candump_line(line, &err);
    if (r) {
      check_record(*r, line);
    } else {
      FUZZ_CHECK(!err.empty(), "refused without a reason: '%s'", line.c_str());
    }
  }

  std::istringstream in(text);
  const hil::CandumpLog log = hil::parse_candump_log(in);
  FUZZ_CHECK(log.records.size() + log.errors.size() == non_blank, "%zu records + %zu errors for %zu lines",
             log.records.size(), log.errors.size(), non_blank);
  for (const hil::CandumpParseError& e : log.errors)
    FUZZ_CHECK(e.line >= 1 && !e.message.empty(), "error on line %zu: '%s'", e.line, e.message.c_str());
  return 0;
}
