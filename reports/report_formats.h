// The report and leaderboard in each output format, one source file per
// format (markdown_format.cc, csv_format.cc, json_format.cc, tex_format.cc)
// and ReportFiles, which picks one by name. Every function is pure:
// the same summaries give byte-identical text (fixed precision, sorted JSON
// keys, no clocks; the only dates are those copied from the runs' context).
//
//   Markdown  the human tables `wiser report` and `wiser leaderboard` print
//   CSV       tidy files: runs.csv, rates.csv, failure_modes.csv, episodes.csv
//   JSON      report.json / leaderboard.json with schema_version and each run's
//             context and config
//   LaTeX     booktabs tables laid out like the paper's Table 1 (table.tex) and
//             per-category success (categories.tex); per column, the best value
//             across runs is bold and the second best underlined
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/leaderboard.h"
#include "reports/run_summary.h"

namespace wiser::reports {

inline constexpr int kReportSchemaVersion = 1;

// "0.92 [0.88, 0.95]" (two decimals); "-" for n == 0.
std::string RateWithInterval(const Rate& rate);
// "0.92"; "-" for n == 0.
std::string RateText(const Rate& rate);
// "label [privileged]" when the run's policy is privileged.
std::string DisplayLabel(const RunSummary& run);

std::string MarkdownReport(const std::vector<RunSummary>& runs);
std::string MarkdownLeaderboard(const Leaderboard& board, const PaperReference& reference);

// File name -> contents.
std::map<std::string, std::string> CsvReport(const std::vector<RunSummary>& runs);
// One run; `with_episodes` adds the per-episode outcome list.
nlohmann::json RunJson(const RunSummary& run, bool with_episodes);
nlohmann::json ReportJson(const std::vector<RunSummary>& runs);
nlohmann::json LeaderboardJson(const Leaderboard& board, const PaperReference& reference);
nlohmann::json PaperReferenceJson(const PaperReference& reference);
// Canonical text of a report document: 2-space indent, sorted keys, newline.
std::string CanonicalJsonText(const nlohmann::json& document);
std::map<std::string, std::string> TexReport(const std::vector<RunSummary>& runs);

// Escapes LaTeX's special characters in plain text.
std::string TexEscape(const std::string& text);

// The files of `wiser report --format FORMAT` (file name -> contents):
// markdown: report.md; csv: CsvReport; json: report.json; tex: TexReport.
// Throws std::invalid_argument for another format.
std::map<std::string, std::string> ReportFiles(const std::string& format,
                                               const std::vector<RunSummary>& runs);

}  // namespace wiser::reports
