// SPDX-License-Identifier: Apache-2.0
// ConfigError's message: "<file>: <key> = <value>; allowed: <allowed>".
#include "sslbpinn/firmware/config_error.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

namespace sslbpinn::firmware {
namespace {

std::string message(const std::string& file, const std::string& key, const std::string& value,
                    const std::string& allowed) {
  std::string m = file.empty() ? std::string("<input>") : file;
  m += ": ";
  if (!key.empty()) m += key + " = ";
  m += value;
  m += "; allowed: " + allowed;
  return m;
}

}  // namespace

std::string shorten_echo(std::string text, std::size_t max) {
  if (text.size() <= max) return text;
  std::size_t cut = std::min(kEchoKept, max);  // a limit below kEchoKept keeps that much
  // Not inside a UTF-8 sequence: back up over continuation bytes.
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  const std::size_t n = text.size();
  text.resize(cut);
  return text + "... (" + std::to_string(n) + " bytes)";
}

ConfigError::ConfigError(std::string file, std::string key, std::string value, std::string allowed)
    : ConfigError(Composed{}, std::move(file), shorten_echo(std::move(key)), shorten_echo(std::move(value)),
                  std::move(allowed)) {}

ConfigError::ConfigError(Composed, std::string file, std::string key, std::string value, std::string allowed)
    : std::runtime_error(message(shorten_echo(file, kMaxPathEcho), key, value, allowed)),
      file_(shorten_echo(std::move(file), kMaxPathEcho)),
      key_(std::move(key)),
      value_(std::move(value)),
      allowed_(std::move(allowed)) {}

std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return res.ec == std::errc{} ? std::string(buf, res.ptr) : std::string("?");
}

}  // namespace sslbpinn::firmware
