// SPDX-License-Identifier: Apache-2.0
// Parses and prints seed lists.
#include "seeds.hpp"

#include <algorithm>
#include <charconv>
#include <stdexcept>
#include <string>

namespace sslbpinn::simapp {
namespace {

constexpr std::uint64_t kMaxSeeds = 100000;

[[noreturn]] void fail(std::string_view text, const std::string& why) {
  throw std::invalid_argument("--seeds \"" + std::string(text) + "\": " + why +
                              "; allowed: a count N (seeds 0..N-1, N in [1, " + std::to_string(kMaxSeeds) +
                              "]), a range a-b (a <= b), or a comma list of seeds and ranges, e.g. 0,3,7-9; "
                              "each seed an integer in [0, 18446744073709551615]");
}

std::string quoted(std::string_view s) { return '"' + std::string(s) + '"'; }

// One seed of `item`: a whole decimal integer >= 0 (from_chars reads no sign, fraction or space).
std::uint64_t number(std::string_view whole, std::string_view item, std::string_view s) {
  if (s.empty()) {
    if (!item.empty() && item.front() == '-') fail(whole, quoted(item) + " is negative or a range without its start");
    fail(whole, "range " + quoted(item) + " has no end");
  }
  std::uint64_t v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec == std::errc::result_out_of_range) fail(whole, quoted(s) + " is beyond the largest seed");
  if (res.ec != std::errc{} || res.ptr != s.data() + s.size()) fail(whole, quoted(s) + " is not an integer");
  return v;
}

void append_item(std::string_view whole, std::string_view item, std::vector<std::uint64_t>& out) {
  const std::size_t dash = item.find('-');
  if (dash == std::string_view::npos) {
    out.push_back(number(whole, item, item));
    return;
  }
  const std::uint64_t a = number(whole, item, item.substr(0, dash));
  const std::uint64_t b = number(whole, item, item.substr(dash + 1));
  if (b < a) fail(whole, "range " + std::string(item) + " is empty");
  if (b - a >= kMaxSeeds) fail(whole, "range " + std::string(item) + " has too many seeds");
  for (std::uint64_t s = a;; ++s) {
    out.push_back(s);
    if (s == b) break;
  }
}

}  // namespace

std::vector<std::uint64_t> parse_seeds(std::string_view text) {
  std::vector<std::uint64_t> out;
  if (text.empty()) fail(text, "empty");
  if (text.find_first_of(",-") == std::string_view::npos) {
    const std::uint64_t n = number(text, text, text);
    if (n < 1 || n > kMaxSeeds) fail(text, "a count must be in [1, " + std::to_string(kMaxSeeds) + "]");
    for (std::uint64_t s = 0; s < n; ++s) out.push_back(s);
    return out;
  }
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = text.substr(start, comma == std::string_view::npos ? text.npos : comma - start);
    if (item.empty()) fail(text, "empty list item");
    append_item(text, item, out);
    if (out.size() > kMaxSeeds) fail(text, "too many seeds");
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  std::vector<std::uint64_t> sorted = out;
  std::sort(sorted.begin(), sorted.end());
  const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
  if (dup != sorted.end()) fail(text, "seed " + std::to_string(*dup) + " appears twice");
  return out;
}

std::string format_seeds(const std::vector<std::uint64_t>& seeds) {
  // A lone "k" would read back as the count k (seeds 0..k-1).
  if (seeds.size() == 1) return std::to_string(seeds[0]) + "-" + std::to_string(seeds[0]);
  std::string out;
  for (std::size_t i = 0; i < seeds.size();) {
    std::size_t j = i;
    while (j + 1 < seeds.size() && seeds[j + 1] == seeds[j] + 1) ++j;
    if (!out.empty()) out += ",";
    out += std::to_string(seeds[i]);
    if (j > i) {
      out += '-';
      out += std::to_string(seeds[j]);
    }
    i = j + 1;
  }
  return out;
}

}  // namespace sslbpinn::simapp
