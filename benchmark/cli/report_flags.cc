#include "benchmark/cli/report_flags.h"

#include <unistd.h>

#include <cstdio>

#include "common/revision.h"
#include "reports/run_data.h"

namespace wiser::benchmark {

void AddCatalogFlags(FlagParser& flags, TaskFlags* tasks) {
  flags.AddString("catalog", &tasks->catalog,
                  "task catalog JSON the runs are compared against (empty: the bundled one)");
  flags.AddString("assets", &tasks->assets, "original WISER asset pack instead of the catalog");
}

reports::ReportOptions ReportOptionsFor(const tasks::Catalog& catalog) {
  reports::ReportOptions options;
  options.catalog_version = catalog.version;
  options.category_order = catalog.CategoryNames();
  options.git_revision = common::GitRevision();
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) == 0) options.host = host;
  return options;
}

std::string Generator() {
  return std::string("wiser " WISER_VERSION " (git ") + common::GitRevision() + ")";
}

void NoteExclusions(const char* command, const reports::RunSummary& run) {
  for (const auto& e : run.exclusions) {
    std::fprintf(stderr, "wiser %s: note: run '%s': %s\n", command, run.dir.c_str(), e.c_str());
  }
  for (const auto& w : run.warnings) {
    std::fprintf(stderr, "wiser %s: warning: run '%s': %s\n", command, run.dir.c_str(), w.c_str());
  }
}

std::vector<reports::RunSummary> SummarizeRuns(const char* command,
                                               const std::vector<std::string>& dirs,
                                               const reports::ReportOptions& options) {
  std::vector<reports::RunSummary> runs;
  for (const auto& dir : dirs) {
    runs.push_back(reports::Summarize(reports::LoadRun(dir), options));
    NoteExclusions(command, runs.back());
  }
  return runs;
}

}  // namespace wiser::benchmark
