// SPDX-License-Identifier: Apache-2.0
// UDP addresses and sockets of the live link.
#include "sslbpinn/firmware/udp_endpoint.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "sslbpinn/firmware/config_error.hpp"

namespace sslbpinn::firmware {
namespace {

int open_udp() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("cannot open a UDP socket: ") + std::strerror(errno));
  return fd;
}

}  // namespace

sockaddr_in parse_udp_endpoint(std::string_view text, const std::string& source, const std::string& key) {
  const auto bad = [&] {
    return ConfigError(source, key, "\"" + std::string(text) + "\"", "an IPv4 address and port, e.g. \"127.0.0.1:9870\"");
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) throw bad();
  const std::string host(text.substr(0, colon));
  const std::string_view port_text = text.substr(colon + 1);

  sockaddr_in a{};
  a.sin_family = AF_INET;
  if (host == "localhost") {
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  } else if (::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {  // dotted quads only
    throw bad();
  }
  // Digits only: from_chars alone would take "+1" or stop at "80x".
  if (port_text.empty() || port_text.size() > 5 ||
      port_text.find_first_not_of("0123456789") != std::string_view::npos)
    throw bad();
  unsigned port = 0;
  std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port < 1 || port > 65535) throw bad();
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  return a;
}

std::string to_string(const sockaddr_in& address) {
  char host[INET_ADDRSTRLEN] = "?";
  ::inet_ntop(AF_INET, &address.sin_addr, host, sizeof host);
  return std::string(host) + ":" + std::to_string(ntohs(address.sin_port));
}

UdpSocket::UdpSocket() : fd_(open_udp()) {}

UdpSocket::UdpSocket(const sockaddr_in& address) : fd_(open_udp()) {
  // Not SO_REUSEADDR: a second runtime on the same port must fail here, not share the datagrams.
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("cannot bind UDP " + to_string(address) + ": " + std::strerror(e));
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

sockaddr_in UdpSocket::local() const {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n) != 0)
    throw std::runtime_error(std::string("getsockname: ") + std::strerror(errno));
  return a;
}

}  // namespace sslbpinn::firmware
