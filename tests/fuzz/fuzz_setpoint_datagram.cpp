// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the set-point datagram parser (firmware/src/setpoint_stream.cpp,
// parse_setpoint_datagram).
//
// Input: one byte giving the joint count ('1' to '8', any other byte 1 + byte % 8), then the
// datagram, e.g.
// "2" + "{\"t\": 1, \"seq\": 2, \"q\": [0.1, 0.2]}".
// Properties: it returns (no crash, no exception); a datagram over 1472 bytes is malformed;
// ok means t and every q (and qd, qdd where given) of the joints are finite, the entries beyond
// the joint count and those not given are 0, and the set-point written back as JSON parses to the
// same values;
// anything but ok leaves the output untouched.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "sslbpinn/firmware/setpoint_stream.hpp"

namespace fw = sslbpinn::firmware;

namespace {

constexpr double kSentinel = 12345.678;

fw::StreamSetpoint sentinel() {
  fw::StreamSetpoint s;
  s.t = kSentinel;
  s.seq = 987654321;
  s.q.fill(kSentinel);
  s.qd.fill(kSentinel);
  s.qdd.fill(kSentinel);
  return s;
}

void append(std::string& out, const char* key, const fw::JointValues& v, int joints) {
  out += ", \"";
  out += key;
  out += "\": [";
  for (int j = 0; j < joints; ++j) {
    char num[32];
    std::snprintf(num, sizeof num, "%s%.17g", j ? ", " : "", v[static_cast<std::size_t>(j)]);
    out += num;
  }
  out += ']';
}

// By value: "-0" reads back as the integer 0, +0.0 (as equal as JSON can say).
bool same(const fw::JointValues& a, const fw::JointValues& b, int joints) {
  for (int j = 0; j < joints; ++j)
    if (a[static_cast<std::size_t>(j)] != b[static_cast<std::size_t>(j)]) return false;
  return true;
}

// Field by field: the padding after the flags is not part of the value.
bool untouched(const fw::StreamSetpoint& s) {
  const fw::StreamSetpoint u = sentinel();
  return s.t == u.t && s.seq == u.seq && s.q == u.q && s.qd == u.qd && s.qdd == u.qdd && s.has_qd == u.has_qd &&
         s.has_qdd == u.has_qdd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const int joints = data[0] >= '1' && data[0] <= '8' ? data[0] - '0' : 1 + data[0] % 8;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  fw::StreamSetpoint s = sentinel();
  const fw::DatagramResult r = fw::parse_setpoint_datagram(text, joints, s);
  if (text.size() > fw::kMaxSetpointDatagram)
    FUZZ_CHECK(r == fw::DatagramResult::malformed, "%zu bytes: %d", text.size(), static_cast<int>(r));
  if (r != fw::DatagramResult::ok) {
    FUZZ_CHECK(untouched(s), "output changed on result %d", static_cast<int>(r));
    return 0;
  }

  FUZZ_CHECK(std::isfinite(s.t), "t = %g", s.t);
  for (int j = 0; j < 8; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (j < joints) {
      FUZZ_CHECK(std::isfinite(s.q[u]), "q[%d] = %g", j, s.q[u]);
      FUZZ_CHECK(!s.has_qd || std::isfinite(s.qd[u]), "qd[%d] = %g", j, s.qd[u]);
      FUZZ_CHECK(!s.has_qdd || std::isfinite(s.qdd[u]), "qdd[%d] = %g", j, s.qdd[u]);
    } else {
      FUZZ_CHECK(s.q[u] == 0.0 && s.qd[u] == 0.0 && s.qdd[u] == 0.0, "joint %d beyond %d joints not 0", j, joints);
    }
    FUZZ_CHECK(s.has_qd || s.qd[u] == 0.0, "qd[%d] = %g, not given", j, s.qd[u]);
    FUZZ_CHECK(s.has_qdd || s.qdd[u] == 0.0, "qdd[%d] = %g, not given", j, s.qdd[u]);
  }

  // Written back with every digit, it reads back the same.
  char head[64];
  std::snprintf(head, sizeof head, "{\"t\": %.17g, \"seq\": %llu", s.t, static_cast<unsigned long long>(s.seq));
  std::string again = head;
  append(again, "q", s.q, joints);
  if (s.has_qd) append(again, "qd", s.qd, joints);
  if (s.has_qdd) append(again, "qdd", s.qdd, joints);
  again += '}';
  if (again.size() > fw::kMaxSetpointDatagram) return 0;  // 8 joints of 17 digits can be longer
  fw::StreamSetpoint back = sentinel();
  FUZZ_CHECK(fw::parse_setpoint_datagram(again, joints, back) == fw::DatagramResult::ok, "written back: %s",
             again.c_str());
  FUZZ_CHECK(back.t == s.t && back.seq == s.seq && back.has_qd == s.has_qd && back.has_qdd == s.has_qdd &&
                 same(back.q, s.q, joints) && (!s.has_qd || same(back.qd, s.qd, joints)) &&
                 (!s.has_qdd || same(back.qdd, s.qdd, joints)),
             "written back differently: %s", again.c_str());
  return 0;
}
