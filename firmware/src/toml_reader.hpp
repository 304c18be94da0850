// SPDX-License-Identifier: Apache-2.0
// TOML reading helpers shared by the configuration parsers (controller_toml.cpp, fw_config.cpp,
// weights_file.cpp).
#pragma once

#include <cstdint>
#include <optional>
#include <initializer_list>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "sslbpinn/firmware/config_error.hpp"
#include "sslbpinn/firmware/controller_toml.hpp"

namespace sslbpinn::firmware::detail {

// The value as the user wrote it (numbers in their shortest form).
inline std::string node_text(const toml::node& n) {
  if (const auto* str = n.as_string()) return '"' + str->get() + '"';
  if (const auto* f = n.as_floating_point()) return format_double(f->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* a = n.as_array()) {
    // Only the start of a long array, within what ConfigError shows (kMaxEcho bytes).
    std::string out = "[";
    for (const toml::node& e : *a) {
      if (out.size() > kMaxEcho / 2) return out + ", ... (" + std::to_string(a->size()) + " values)]";
      out += (out.size() > 1 ? ", " : "") + node_text(e);
    }
    return out + "]";
  }
  if (n.is_table()) return "a table";
  std::ostringstream s;
  n.visit([&s](const auto& v) { s << v; });
  return s.str();
}

// A TOML integer or float as a double; nullopt for anything else.
inline std::optional<double> number_of(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

// Parses a whole TOML document; a syntax error names the file, line and column.
inline toml::table parse_document(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream where;
    where << "syntax error at line " << e.source().begin.line << ", column " << e.source().begin.column
          << ": " << e.description();
    throw ConfigError(source, "", where.str(), "TOML 1.0 (https://toml.io)");
  }
}

// read_config on a parsed document (no validation): sslbpinn-fw hands over its controller tables
// this way and validates the whole configuration once.
[[nodiscard]] RuntimeConfig read_config_tables(const toml::table& root, const std::string& source,
                                               const RuntimeConfig& base);

inline std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Reads the keys of one table, remembering which were asked for so unknown keys can be rejected.
class TableReader {
 public:
  TableReader(const toml::table* t, std::string name, const std::string& file)
      : t_(t), name_(std::move(name)), file_(file) {}

  void number(const char* key, double& out) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    const std::optional<double> x = number_of(*n);
    if (!x) fail(key, *n, "a number");
    out = *x;
  }

  void integer(const char* key, int& out, int lo, int hi) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    const std::string range = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    const auto* i = n->as_integer();
    if (i == nullptr || i->get() < lo || i->get() > hi) fail(key, *n, range);
    out = static_cast<int>(i->get());
  }

  void boolean(const char* key, bool& out) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    const auto* b = n->as_boolean();
    if (b == nullptr) fail(key, *n, "true or false");
    out = b->get();
  }

  // An enumeration written as one of its names.
  template <typename E>
  void choice(const char* key, E& out, std::initializer_list<std::pair<const char*, E>> names) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    std::vector<std::string> allowed;
    for (const auto& [name, v] : names) allowed.push_back(std::string("\"") + name + "\"");
    const auto* s = n->as_string();
    if (s != nullptr)
      for (const auto& [name, v] : names)
        if (s->get() == name) {
          out = v;
          return;
        }
    fail(key, *n, "one of " + join(allowed));
  }

  // An array of 1 to max_count numbers (per-joint lists; their count is checked against the
  // number of joints by validate).
  void number_list(const char* key, std::vector<double>& out, std::size_t max_count) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    const std::string allowed = "an array of 1 to " + std::to_string(max_count) + " numbers (one per joint)";
    const auto* a = n->as_array();
    if (a == nullptr || a->empty() || a->size() > max_count) fail(key, *n, allowed);
    std::vector<double> v;
    for (const toml::node& e : *a) {
      const std::optional<double> x = number_of(e);
      if (!x) fail(key, *n, allowed);
      v.push_back(*x);
    }
    out = std::move(v);
  }

  // The key's node as it is (nullptr when absent), for a shape the other readers do not cover.
  const toml::node* node(const char* key) { return find(key); }

  // Whether the table has the key (without asking for it).
  [[nodiscard]] bool has(const char* key) const { return t_ != nullptr && t_->get(key) != nullptr; }

  // A sub-table (nullptr when absent).
  const toml::table* subtable(const char* key) {
    const toml::node* n = find(key);
    if (n == nullptr) return nullptr;
    if (!n->is_table()) fail(key, *n, "a table");
    return n->as_table();
  }

  // A string.
  void text(const char* key, std::string& out) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    const auto* s = n->as_string();
    if (s == nullptr) fail(key, *n, "a string");
    out = s->get();
  }

  // A 64-bit integer in [lo, hi].
  void integer64(const char* key, std::int64_t& out, std::int64_t lo, std::int64_t hi) {
    const toml::node* n = find(key);
    if (n == nullptr) return;
    const auto* i = n->as_integer();
    if (i == nullptr || i->get() < lo || i->get() > hi)
      fail(key, *n, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out = i->get();
  }

  // Every key of the table must have been asked for.
  void reject_unknown() const {
    if (t_ == nullptr) return;
    for (auto&& [k, v] : *t_) {
      const std::string key(k.str());
      bool known = false;
      for (const std::string& a : asked_) known = known || a == key;
      if (!known)
        throw ConfigError(file_, name_ + "." + key, node_text(v), "the keys of [" + name_ + "]: " + join(asked_));
    }
  }

 private:
  const toml::node* find(const char* key) {
    asked_.emplace_back(key);
    return t_ == nullptr ? nullptr : t_->get(key);
  }
  [[noreturn]] void fail(const char* key, const toml::node& n, const std::string& allowed) const {
    throw ConfigError(file_, name_ + "." + key, node_text(n), allowed);
  }

  const toml::table* t_;
  std::string name_;
  const std::string& file_;
  std::vector<std::string> asked_;
};

}  // namespace sslbpinn::firmware::detail
