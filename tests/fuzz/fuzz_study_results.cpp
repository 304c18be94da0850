// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the results file of a study (firmware/sim/study_results.cpp), read as a resumed
// study or a merge reads it.
//
// Properties: any text either reads or throws StudyError naming the file; rows read come only from
// the header and complete lines, each run once; written again (header + row_text) they read back
// as the same rows, numbers to the bit.
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_check.hpp"
#include "study_results.hpp"

namespace simapp = sslbpinn::simapp;
namespace firmware = sslbpinn::firmware;

namespace {

const simapp::Study& study() {
  static const simapp::Study s = simapp::parse_study(
      "seeds = \"0-2\"\n[[axis]]\nkey = \"simulation.rate\"\nvalues = [500, 1000]\n"
      "[[axis]]\nname = \"k, linked\"\nkeys = [\"gains.k1\", \"gains.k2\"]\nvalues = [[15.1, 0.5], [10, 1.5]]\n",
      "fuzz.toml");
  return s;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (a != a && b != b); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const simapp::Study& s = study();
  const std::string text(reinterpret_cast<const char*>(data), size);
  simapp::ResultsRead r;
  try {
    r = simapp::parse_results(text, "results.csv", s);
  } catch (const simapp::StudyError& e) {
    FUZZ_CHECK(std::string(e.what()).starts_with("results.csv"), "error '%s'", e.what());
    return 0;
  }
  FUZZ_CHECK(r.complete_bytes <= text.size(), "%zu complete bytes of %zu", r.complete_bytes, text.size());
  FUZZ_CHECK(r.partial_row == (r.complete_bytes < text.size()), "partial row flag");
  std::string again = simapp::results_header(s);
  for (const simapp::StudyRow& row : r.rows) again += simapp::row_text(s, row);
  simapp::ResultsRead back;
  try {
    back = simapp::parse_results(again, "again.csv", s);
  } catch (const simapp::StudyError& e) {
    FUZZ_CHECK(false, "the rows written again do not read: %s", e.what());
  }
  FUZZ_CHECK(back.rows.size() == r.rows.size(), "%zu rows read back as %zu", r.rows.size(), back.rows.size());
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& a = r.rows[i];
    const auto& b = back.rows[i];
    FUZZ_CHECK(a.run == b.run, "row %zu: another run", i);
    for (std::size_t k = 0; k < a.metrics.rms.size(); ++k)
      FUZZ_CHECK(same(a.metrics.rms[k], b.metrics.rms[k]), "row %zu rms %zu: %.17g read back as %.17g", i, k,
                 a.metrics.rms[k], b.metrics.rms[k]);
    FUZZ_CHECK(a.metrics.ticks == b.metrics.ticks && a.metrics.projection_hits == b.metrics.projection_hits,
               "row %zu: counts", i);
  }
  return 0;
}
