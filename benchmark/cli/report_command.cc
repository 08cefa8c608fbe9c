// `wiser report`: tables and breakdowns of run folders, in Markdown, CSV, JSON or LaTeX.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/report_flags.h"
#include "benchmark/cli/task_flags.h"
#include "reports/file_output.h"
#include "reports/report_formats.h"
#include "reports/run_data.h"
#include "reports/run_summary.h"

namespace wiser::benchmark {

int ReportCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  std::string format = "markdown";
  std::string out;
  FlagParser flags("report",
                   "Grasp / Reach / Success of run folders, laid out like the paper's Table 1\n"
                   "(each rate with n and a Wilson 95% interval), with rollout speed, policy\n"
                   "latency and breakdowns: per category, by cube and picture phrasing, and\n"
                   "failure modes (docs/reports.md). Prints Markdown to stdout; --out DIR writes\n"
                   "the chosen format's files instead (csv: runs, rates, failure_modes,\n"
                   "episodes; json: report.json; tex: table.tex, categories.tex) and names\n"
                   "them on stderr; markdown with --out prints and writes report.md. The same\n"
                   "runs give byte-identical files.",
                   "RUN... [flags]");
  flags.AddChoice("format", &format, "file format written with --out",
                  {"markdown", "csv", "json", "tex"});
  flags.AddString("out", &out, "folder for the report files (created if missing)");
  AddCatalogFlags(flags, &tasks);
  std::vector<std::string> dirs;
  if (!flags.ParseWithPositionals(args, &dirs)) return 0;
  if (dirs.empty()) throw UsageError("give one or more run folders: wiser report RUN...");
  if (format != "markdown" && out.empty()) {
    throw UsageError("--format " + format + " writes files: give --out DIR");
  }
  const std::vector<reports::RunSummary> runs =
      SummarizeRuns("report", dirs, ReportOptionsFor(tasks.Load()));
  // stdout carries what was asked: the Markdown, or nothing when another
  // format goes to files (so `> file` never mixes two formats).
  if (format == "markdown") std::cout << reports::MarkdownReport(runs);
  if (!out.empty()) {
    const auto files = reports::ReportFiles(format, runs);
    reports::WriteFiles(out, files);
    std::string names;
    for (const auto& [name, text] : files) names += (names.empty() ? "" : ", ") + name;
    std::fprintf(stderr, "wiser report: wrote %s to %s\n", names.c_str(), out.c_str());
  }
  return 0;
}

}  // namespace wiser::benchmark
