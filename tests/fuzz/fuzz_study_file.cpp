// SPDX-License-Identifier: Apache-2.0
// Fuzz target: sslbpinn-sim's study files (firmware/sim/study_file.cpp).
//
// Properties: any text either parses or throws StudyError naming the file (any other exception
// escapes and libFuzzer reports it); a parsed study's grid is the product of its axes, every
// point's configuration validates again, the ids differ, and the shards partition the runs.
#include <cstdint>
#include <set>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "study_file.hpp"

namespace simapp = sslbpinn::simapp;
namespace firmware = sslbpinn::firmware;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;  // a study file is a few lines; larger inputs only slow the search
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  simapp::Study s;
  try {
    s = simapp::parse_study(text, "fuzz.toml");
  } catch (const simapp::StudyError& e) {
    FUZZ_CHECK(std::string_view(e.what()).starts_with("fuzz.toml"), "error '%s'", e.what());
    return 0;
  }
  std::size_t grid = 1;
  for (const simapp::StudyAxis& a : s.axes) {
    FUZZ_CHECK(!a.labels.empty() && a.labels.size() == a.texts.size() && a.labels.size() == a.x.size(),
               "axis %s: %zu labels", a.name.c_str(), a.labels.size());
    grid *= a.labels.size();
  }
  FUZZ_CHECK(s.points.size() == grid, "%zu points for a grid of %zu", s.points.size(), grid);
  FUZZ_CHECK(!s.seeds.empty() && !s.methods.empty(), "%zu seeds, %zu methods", s.seeds.size(), s.methods.size());
  std::set<std::string> ids;
  for (const simapp::StudyPoint& p : s.points) {
    FUZZ_CHECK(ids.insert(p.id).second, "id %s twice", p.id.c_str());
    try {
      firmware::validate(p.config, "again");
    } catch (const firmware::ConfigError& e) {
      FUZZ_CHECK(false, "point %s does not validate again: %s", s.describe(p).c_str(), e.what());
    }
  }
  if (s.points.size() * s.seeds.size() > 100000) return 0;
  const auto runs = simapp::study_runs(s);
  FUZZ_CHECK(runs.size() == s.points.size() * s.seeds.size() * s.methods.size(), "%zu runs", runs.size());
  std::size_t shards = 0;
  for (unsigned i = 1; i <= 3; ++i) shards += simapp::shard_runs(s, i, 3).size();
  FUZZ_CHECK(shards == runs.size(), "3 shards hold %zu of %zu runs", shards, runs.size());
  return 0;
}
