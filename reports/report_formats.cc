#include "reports/report_formats.h"

#include <stdexcept>

#include "reports/metric_text.h"

namespace wiser::reports {

std::string RateText(const Rate& r) { return r.n == 0 ? "-" : Fixed(r.rate, 2); }

std::string RateWithInterval(const Rate& r) {
  if (r.n == 0) return "-";
  return Fixed(r.rate, 2) + " [" + Fixed(r.wilson.low, 2) + ", " + Fixed(r.wilson.high, 2) + "]";
}

std::string DisplayLabel(const RunSummary& run) {
  return run.label + (run.provenance.privileged ? " [privileged]" : "");
}

std::map<std::string, std::string> ReportFiles(const std::string& format,
                                               const std::vector<RunSummary>& runs) {
  if (format == "markdown") return {{"report.md", MarkdownReport(runs)}};
  if (format == "csv") return CsvReport(runs);
  if (format == "json") return {{"report.json", CanonicalJsonText(ReportJson(runs))}};
  if (format == "tex") return TexReport(runs);
  throw std::invalid_argument("report: unknown format '" + format +
                              "'; valid: markdown, csv, json, tex");
}

}  // namespace wiser::reports
