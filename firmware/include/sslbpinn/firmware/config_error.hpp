// SPDX-License-Identifier: Apache-2.0
// The one error type of configuration and weight files: which file, which key, what value, what is allowed.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace sslbpinn::firmware {

// Echoed text longer than `max` bytes is cut to its first kEchoKept bytes plus "... (N bytes)":
// a 10 MB value in a file must not come back whole in the message. Keys and values are cut
// beyond kMaxEcho bytes, file names (paths) only beyond kMaxPathEcho.
inline constexpr std::size_t kMaxEcho = 200;
inline constexpr std::size_t kMaxPathEcho = 4096;
inline constexpr std::size_t kEchoKept = 120;
[[nodiscard]] std::string shorten_echo(std::string text, std::size_t max = kMaxEcho);

class ConfigError : public std::runtime_error {
 public:
  // key may be empty (an unreadable file, a syntax error); value is the offending text. file, key
  // and value are shortened with shorten_echo.
  ConfigError(std::string file, std::string key, std::string value, std::string allowed);
  // A value the caller composed of parts it shortened itself (a path and why it cannot be used).
  struct Composed {};
  ConfigError(Composed, std::string file, std::string key, std::string value, std::string allowed);

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] const std::string& key() const noexcept { return key_; }
  [[nodiscard]] const std::string& value() const noexcept { return value_; }
  [[nodiscard]] const std::string& allowed() const noexcept { return allowed_; }

 private:
  std::string file_, key_, value_, allowed_;
};

// Shortest text that reads back as the same double ("nan", "inf" for the non-finite).
[[nodiscard]] std::string format_double(double v);

}  // namespace sslbpinn::firmware
