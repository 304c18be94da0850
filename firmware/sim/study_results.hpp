// SPDX-License-Identifier: Apache-2.0
// The results file of a study: one CSV row per finished run (its point, seed, method, the axes'
// values and every metric of the run), appended as runs finish and put in the study's order at
// the end. Rows are read back exactly (numbers in their shortest round-trip form), so a resumed or
// merged study computes its statistics from the same numbers as one uninterrupted run.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "experiment.hpp"
#include "study_file.hpp"

namespace sslbpinn::simapp {

// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180); a line of them.
[[nodiscard]] std::string csv_field(const std::string& text);
[[nodiscard]] std::string csv_line(const std::vector<std::string>& fields);

struct StudyRow {
  StudyRun run;
  Metrics metrics;
};

// point, seed, method, one column per axis, then the metrics (rms_e ... rms_skew, projection_hits,
// projection_clips, loop_not_contracting, max_theta_norm, max_theta_norm_M/C/F/G, ticks,
// approach_ticks).
[[nodiscard]] std::string results_header(const Study& s);
[[nodiscard]] std::string row_text(const Study& s, const StudyRow& row);  // one line, '\n' included

struct ResultsRead {
  std::vector<StudyRow> rows;
  std::size_t complete_bytes = 0;  // the header and the complete rows
  bool partial_row = false;        // text after the last '\n' (a run stopped while writing it)
};

// Reads a results file of this study (a missing file reads as no rows). Throws StudyError naming the
// file and the line for another study's header, a row of a run the study does not have (another
// point id, seed or method), a run given twice, or a malformed row.
[[nodiscard]] ResultsRead read_results(const std::filesystem::path& file, const Study& s);
// The same from the file's text; `name` names it in messages.
[[nodiscard]] ResultsRead parse_results(const std::string& text, const std::string& name, const Study& s);

// Rows in the order of `order` (every row's run must be in it).
[[nodiscard]] std::vector<StudyRow> in_order(std::vector<StudyRow> rows, const std::vector<StudyRun>& order);

// The header and the rows, written whole and renamed into place (output_file.hpp).
void write_results(const std::filesystem::path& file, const Study& s, const std::vector<StudyRow>& rows);

// Appends rows to a results file as runs finish: each row is one write() and an fdatasync, so a kill
// leaves whole rows and at most one partial last row, which read_results reports and the next start
// cuts off.
class ResultsAppender {
 public:
  // Cuts the file to `keep_bytes` (0: a new file, which gets the header) and opens it for appending.
  ResultsAppender(const std::filesystem::path& file, const Study& s, std::size_t keep_bytes);
  ~ResultsAppender();
  ResultsAppender(const ResultsAppender&) = delete;
  ResultsAppender& operator=(const ResultsAppender&) = delete;

  // Throws StudyError naming the file and the system's error (a full disk).
  void append(const std::string& text);

 private:
  std::filesystem::path file_;
  int fd_ = -1;
};

}  // namespace sslbpinn::simapp
