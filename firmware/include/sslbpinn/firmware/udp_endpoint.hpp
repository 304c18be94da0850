// SPDX-License-Identifier: Apache-2.0
// UDP addresses of the configuration ("127.0.0.1:9871") and the sockets of the live link
// (docs/live-link.md): non-blocking, close-on-exec, closed by their destructor.
#pragma once

#include <netinet/in.h>

#include <string>
#include <string_view>

namespace sslbpinn::firmware {

// "a.b.c.d:port" or "localhost:port", port 1..65535. Throws ConfigError naming `source` (the
// configuration file), `key` and the text.
[[nodiscard]] sockaddr_in parse_udp_endpoint(std::string_view text, const std::string& source, const std::string& key);

// "127.0.0.1:9871", for messages.
[[nodiscard]] std::string to_string(const sockaddr_in& address);

class UdpSocket {
 public:
  // An unbound socket, for sending. Throws std::runtime_error when the system has none to give.
  UdpSocket();
  // A socket bound to `address` (port 0: one the system picks, see local()). Throws
  // std::runtime_error naming the address and the reason ("Address already in use").
  explicit UdpSocket(const sockaddr_in& address);
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  [[nodiscard]] int fd() const noexcept { return fd_; }
  // The address it is bound to (the port the system picked for port 0).
  [[nodiscard]] sockaddr_in local() const;

 private:
  int fd_ = -1;
};

}  // namespace sslbpinn::firmware
