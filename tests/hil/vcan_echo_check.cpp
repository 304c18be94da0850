// SPDX-License-Identifier: Apache-2.0
// Host-side checker of the vcan_echo HIL smoke test: compares the candump -L log recorded on
// the bus with vcan_echo's summary.
//
// usage: vcan_echo_check --log candump.log --summary vcan_echo.summary [--mode MODE]
//   MODE (default $HIL_MODE, else "native"): vm-icount asserts exact tick timing, other modes
//   only loose timing.
// Checks: every line parses; all frames are on the summary's interface; exactly `ticks`
// requests with sequence numbers 0..ticks-1 in order; exactly one correct reply per request,
// logged after it; the heartbeat count and counters; no other frames; the request train spans
// (ticks - 1) periods. Exit status 0 when all hold, 1 otherwise, 2 on usage/IO errors.
#include "candump_log.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace {

using sslbpinn::hil::CandumpRecord;

int g_failures = 0;

void check(bool ok, const std::string& what) {
  if (!ok) {
    ++g_failures;
    std::fprintf(stderr, "vcan_echo_check: FAIL: %s\n", what.c_str());
  }
}

std::map<std::string, std::string> read_summary(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open summary '" + path + "'");
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(f, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}

std::uint64_t num(const std::map<std::string, std::string>& kv, const std::string& key) {
  const auto it = kv.find(key);
  if (it == kv.end()) throw std::runtime_error("summary lacks '" + key + "'");
  char* end = nullptr;
  const std::uint64_t v = std::strtoull(it->second.c_str(), &end, 0);
  if (end == it->second.c_str() || *end != '\0')
    throw std::runtime_error("summary value " + key + "=" + it->second + " is not a number");
  return v;
}

std::uint32_t u32_le(const CandumpRecord& r) {
  std::uint32_t v = 0;
  std::memcpy(&v, r.bytes.data(), 4);
  return v;
}

int run(int argc, char** argv) {
  std::string log_path, summary_path;
  const char* env_mode = std::getenv("HIL_MODE");
  std::string mode = env_mode != nullptr ? env_mode : "native";
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (i + 1 >= argc) throw std::invalid_argument(std::string(a) + " needs a value");
    if (a == "--log") {
      log_path = argv[++i];
    } else if (a == "--summary") {
      summary_path = argv[++i];
    } else if (a == "--mode") {
      mode = argv[++i];
    } else {
      throw std::invalid_argument("unknown argument " + std::string(a));
    }
  }
  if (log_path.empty() || summary_path.empty())
    throw std::invalid_argument("usage: vcan_echo_check --log FILE --summary FILE [--mode MODE]");

  const auto kv = read_summary(summary_path);
  const auto log = sslbpinn::hil::read_candump_log(log_path);
  const std::string iface = kv.count("iface") != 0 ? kv.at("iface") : "";
  const auto ticks = num(kv, "ticks");
  const auto period_ns = static_cast<std::int64_t>(num(kv, "period_us")) * 1000;
  const auto req_id = static_cast<std::uint32_t>(num(kv, "req_id"));
  const auto rsp_id = static_cast<std::uint32_t>(num(kv, "rsp_id"));
  const auto hb_id = static_cast<std::uint32_t>(num(kv, "hb_id"));
  const auto hb_every = num(kv, "hb_every");
  const auto hb_sent = num(kv, "heartbeats_sent");

  check(kv.count("result") != 0 && kv.at("result") == "PASS", "vcan_echo reported result=" +
        (kv.count("result") != 0 ? kv.at("result") : std::string("<missing>")));
  check(num(kv, "requests_sent") == ticks, "requests_sent != ticks in the summary");
  for (const auto& e : log.errors)
    check(false, "candump log line " + std::to_string(e.line) + " '" + e.text + "': " + e.message);
  check(!log.records.empty(), "candump log is empty");

  std::vector<const CandumpRecord*> req_by_seq(ticks, nullptr);
  std::vector<std::size_t> req_pos(ticks, 0);
  std::uint64_t n_req = 0, n_rsp = 0, n_hb = 0, n_other = 0;
  std::vector<std::uint8_t> replied(ticks, 0);
  std::int64_t prev_t = 0;
  bool time_ok = true, req_content_ok = true, rsp_ok = true, hb_ok = true;
  for (std::size_t i = 0; i < log.records.size(); ++i) {
    const CandumpRecord& r = log.records[i];
    if (r.iface != iface) {
      check(false, "frame on interface '" + r.iface + "', expected '" + iface + "'");
      break;
    }
    if (r.time_ns < prev_t) time_ok = false;
    prev_t = r.time_ns;
    const bool classic = !r.fd && !r.rtr && !r.error;
    if (classic && !r.extended && r.id == req_id) {
      const std::uint32_t seq = u32_le(r);
      if (r.len != 8 || seq != n_req || seq >= ticks || r.bytes[4] != 0xA5 || r.bytes[5] != 0x5A ||
          r.bytes[6] != 0xC3 || r.bytes[7] != (seq & 0xFFU)) {
        req_content_ok = false;
      } else {
        req_by_seq[seq] = &r;
        req_pos[seq] = i;
      }
      ++n_req;
    } else if (classic && !r.extended && r.id == rsp_id) {
      const std::uint32_t seq = u32_le(r);
      const bool ok = r.len == 8 && seq < ticks && req_by_seq[seq] != nullptr && replied[seq] == 0 &&
                      std::memcmp(r.bytes.data(), req_by_seq[seq]->bytes.data(), 7) == 0 &&
                      r.bytes[7] == static_cast<std::uint8_t>(~req_by_seq[seq]->bytes[7]) &&
                      req_pos[seq] < i && r.time_ns >= req_by_seq[seq]->time_ns;
      if (!ok) {
        if (rsp_ok)
          check(false, "reply #" + std::to_string(n_rsp) + " (seq " + std::to_string(seq) +
                           ") does not match an earlier unanswered request: " +
                           sslbpinn::hil::format_candump_frame(r));
        rsp_ok = false;
      } else {
        replied[seq] = 1;
      }
      ++n_rsp;
    } else if (classic && r.extended && r.id == hb_id) {
      if (r.len != 4 || u32_le(r) != n_hb) hb_ok = false;
      ++n_hb;
    } else {
      if (n_other == 0)
        check(false, "unexpected frame " + sslbpinn::hil::format_candump_frame(r));
      ++n_other;
    }
  }
  check(time_ok, "timestamps in the candump log go backwards");
  check(n_req == ticks, "requests in the log: " + std::to_string(n_req) + ", expected " + std::to_string(ticks));
  check(req_content_ok, "requests are not the sequence 0..ticks-1 with the expected payload");
  check(n_rsp == ticks, "replies in the log: " + std::to_string(n_rsp) + ", expected " + std::to_string(ticks));
  const std::uint64_t hb_expected = (ticks + hb_every - 1) / hb_every;
  check(n_hb == hb_expected && hb_sent == hb_expected,
        "heartbeats in the log: " + std::to_string(n_hb) + ", sent " + std::to_string(hb_sent) +
            ", expected " + std::to_string(hb_expected));
  check(hb_ok, "heartbeat counters are not 0, 1, 2, ...");
  check(n_other == 0, std::to_string(n_other) + " unexpected frame(s) in the log");

  if (n_req == ticks && ticks > 1 && req_by_seq.front() != nullptr && req_by_seq.back() != nullptr) {
    const std::int64_t span = req_by_seq.back()->time_ns - req_by_seq.front()->time_ns;
    const std::int64_t expected = static_cast<std::int64_t>(ticks - 1) * period_ns;
    // Virtual time is deterministic: the train is exactly periodic up to wake-up latency.
    // Elsewhere only catch gross errors (ticks skipped or the loop running free).
    const bool tight = mode == "vm-icount";
    const std::int64_t lo = expected - (tight ? 2 * period_ns : 10 * period_ns);
    const std::int64_t hi = tight ? expected + 2 * period_ns : 2 * expected;
    check(span >= lo && span <= hi, "request train spans " + std::to_string(span / 1000) + " us, expected " +
                                        std::to_string(expected / 1000) + " us (mode " + mode + ")");
  }
  if (mode == "vm-icount") check(num(kv, "late_replies") == 0, "late replies in virtual time");

  std::printf("vcan_echo_check: %zu frames (%llu requests, %llu replies, %llu heartbeats), mode %s, "
              "rtt p50 %s us max %s us: %s\n",
              log.records.size(), static_cast<unsigned long long>(n_req),
              static_cast<unsigned long long>(n_rsp), static_cast<unsigned long long>(n_hb), mode.c_str(),
              kv.count("rtt_stamp_us_p50") != 0 ? kv.at("rtt_stamp_us_p50").c_str() : "?",
              kv.count("rtt_stamp_us_max") != 0 ? kv.at("rtt_stamp_us_max").c_str() : "?",
              g_failures == 0 ? "PASS" : "FAIL");
  return g_failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vcan_echo_check: error: %s\n", e.what());
    return 2;
  }
}
