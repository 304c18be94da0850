// SPDX-License-Identifier: Apache-2.0
// The arm's state as JSON datagrams (udp_state_sender.hpp).
#include "sslbpinn/firmware/udp_state_sender.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace sslbpinn::firmware {
namespace {

// Appends into a fixed buffer, counting what does not fit (snprintf's contract).
class Writer {
 public:
  Writer(char* buf, std::size_t size) noexcept : buf_(buf), size_(size) {}

  void put(char c) noexcept {
    if (len_ + 1 < size_) buf_[len_] = c;
    ++len_;
  }
  void text(std::string_view s) noexcept {
    for (const char c : s) put(c);
  }
  void string(std::string_view s) noexcept {
    put('"');
    for (const char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        put('\\');
        put(c);
      } else if (u < 0x20) {
        char esc[8];
        std::snprintf(esc, sizeof esc, "\\u%04x", u);
        text(esc);
      } else {
        put(c);
      }
    }
    put('"');
  }
  void number(double v) noexcept {
    if (!std::isfinite(v)) {
      text("null");
      return;
    }
    char s[32];
    const int k = std::snprintf(s, sizeof s, "%.9g", v);
    text(std::string_view(s, k > 0 ? static_cast<std::size_t>(k) : 0U));
  }
  void integer(std::int64_t v) noexcept {
    char s[24];
    const int k = std::snprintf(s, sizeof s, "%lld", static_cast<long long>(v));
    text(std::string_view(s, k > 0 ? static_cast<std::size_t>(k) : 0U));
  }
  void boolean(bool b) noexcept { text(b ? "true" : "false"); }
  void key(std::string_view k) noexcept {
    string(k);
    text(": ");
  }
  std::size_t finish() noexcept {
    if (size_ > 0) buf_[len_ < size_ ? len_ : size_ - 1] = '\0';
    return len_;
  }

 private:
  char* buf_;
  std::size_t size_, len_ = 0;
};

}  // namespace

std::size_t format_state_datagram(const TickRecord& r, std::span<const std::string> names, std::string_view state_text,
                                  char* buf, std::size_t size) noexcept {
  Writer w(buf, size);
  w.text("{");
  w.key("timestamp");
  w.number(r.t);
  w.text(", ");
  w.key("t");
  w.number(r.t);
  w.text(", ");
  w.key("tick");
  w.integer(r.tick);
  w.text(", ");
  w.key("state");
  w.string(state_text);
  w.text(", ");
  w.key("approach");
  w.boolean(r.approach);
  w.text(", ");
  w.key("stepped");
  w.boolean(r.stepped);
  w.text(", ");
  w.key("e");
  w.number(joint_norm(r.e, r.joints));
  w.text(", ");
  w.key("tau");
  w.number(joint_norm(r.tau, r.joints));
  w.text(", ");
  w.key("joints");
  w.text("{");
  const std::size_t joints = r.joints < 0 ? 0U : std::min(static_cast<std::size_t>(r.joints), r.q.size());
  for (std::size_t j = 0; j < joints; ++j) {
    if (j > 0) w.text(", ");
    if (j < names.size() && !names[j].empty()) {
      w.key(names[j]);
    } else {  // a name per joint: "joint<j+1>" where the configuration gave none
      char k[24];
      std::snprintf(k, sizeof k, "joint%zu", j + 1);
      w.key(k);
    }
    const std::pair<const char*, double> fields[] = {{"q", r.q[j]},       {"qd", r.qd[j]}, {"q_d", r.q_d[j]},
                                                     {"qd_d", r.qd_d[j]}, {"e", r.e[j]},   {"r", r.r[j]},
                                                     {"tau", r.tau[j]}};
    w.text("{");
    bool first = true;
    for (const auto& [name, value] : fields) {
      if (!first) w.text(", ");
      first = false;
      w.key(name);
      w.number(value);
    }
    w.text("}");
  }
  w.text("}}");
  return w.finish();
}

UdpStateSender::UdpStateSender(const sockaddr_in& endpoint, std::vector<std::string> joint_names, int decimation)
    : endpoint_(endpoint), names_(std::move(joint_names)), decimation_(decimation), buf_{} {
  if (decimation < 1)
    throw std::invalid_argument("telemetry.udp_decimation: " + std::to_string(decimation) + "; allowed: 1 or more");
}

void UdpStateSender::offer(const TickRecord& r, std::string_view state_text) noexcept {
  if (r.tick % decimation_ != 0) return;
  const std::size_t n = format_state_datagram(r, names_, state_text, buf_, sizeof buf_);
  if (n >= sizeof buf_) {  // not with 8 joints of 31-byte names (fw_config.hpp); counted, never sent cut
    errors_.fetch_add(1, std::memory_order_relaxed);
    last_errno_.store(EMSGSIZE, std::memory_order_relaxed);
    return;
  }
  const ssize_t k = ::sendto(socket_.fd(), buf_, n, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&endpoint_), sizeof endpoint_);
  if (k == static_cast<ssize_t>(n)) {
    sent_.fetch_add(1, std::memory_order_relaxed);
  } else {
    errors_.fetch_add(1, std::memory_order_relaxed);
    last_errno_.store(k < 0 ? errno : EMSGSIZE, std::memory_order_relaxed);
  }
}

}  // namespace sslbpinn::firmware
