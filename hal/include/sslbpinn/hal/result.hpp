// SPDX-License-Identifier: Apache-2.0
// Open-time result type: a value or a human-readable error, for setup code that must not throw.
#pragma once

#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace sslbpinn::hal {

// Why a failure happened, worded for the person at the terminal, plus the errno that caused it
// (0 when no system call was involved) so callers can branch without parsing text.
struct Error {
  std::string message;
  int errno_value{0};
};

// Joins pieces into one message (open-time only: it allocates).
[[nodiscard]] inline std::string concat(std::initializer_list<std::string_view> parts) {
  std::string s;
  for (const std::string_view p : parts) s.append(p);
  return s;
}

// A small stand-in for std::expected (C++23), which this toolchain does not offer in C++20.
// Only used at open/configure time: the per-tick path reports through enums and counters.
template <class T>
class Result {
 public:
  Result(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : v_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  [[nodiscard]] bool ok() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  // Precondition ok(): calling these on a failure is a programming error (std::get throws).
  [[nodiscard]] T& value() & { return std::get<0>(v_); }
  [[nodiscard]] const T& value() const& { return std::get<0>(v_); }
  [[nodiscard]] T&& value() && { return std::get<0>(std::move(v_)); }
  T* operator->() { return &std::get<0>(v_); }
  const T* operator->() const { return &std::get<0>(v_); }
  T& operator*() & { return std::get<0>(v_); }

  // Precondition !ok().
  [[nodiscard]] const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

}  // namespace sslbpinn::hal
