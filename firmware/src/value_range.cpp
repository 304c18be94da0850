// SPDX-License-Identifier: Apache-2.0
// ValueRange's text and check.
#include "sslbpinn/firmware/value_range.hpp"

namespace sslbpinn::firmware {

std::string bound_text(double v) {
  std::string s = format_double(v);
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  // e+06 -> e6, e-04 -> e-4
  std::string exponent = s.substr(e + 1);
  const bool negative = !exponent.empty() && exponent[0] == '-';
  if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-')) exponent.erase(0, 1);
  while (exponent.size() > 1 && exponent[0] == '0') exponent.erase(0, 1);
  return s.substr(0, e + 1) + (negative ? "-" : "") + exponent;
}

std::string ValueRange::text() const {
  std::string t = "a number in ";
  t += lo_open ? "(" : "[";
  t += bound_text(lo) + ", " + bound_text(hi) + "]";
  if (*unit != '\0') t += std::string(" [") + unit + "]";
  if (*note != '\0') t += std::string(" (") + note + ")";
  return t;
}

void check_range(const ValueRange& range, double v, const std::string& file, const std::string& key) {
  if (!range.contains(v)) throw ConfigError(file, key, format_double(v), range.text());
}

}  // namespace sslbpinn::firmware
