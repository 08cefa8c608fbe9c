// What `wiser report`, `wiser leaderboard` and `wiser web` share: the catalog
// flags (where the expected catalog version and category order come from),
// the report options of this build and host, and the notes on stderr.
#pragma once

#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/task_flags.h"
#include "reports/run_summary.h"
#include "tasks/catalog.h"

namespace wiser::benchmark {

// --catalog and --assets.
void AddCatalogFlags(FlagParser& flags, TaskFlags* tasks);

// The catalog's version and category order, this build's git revision and
// this host's name.
reports::ReportOptions ReportOptionsFor(const tasks::Catalog& catalog);

// "wiser 0.1.0 (git ...)", the site's footer.
std::string Generator();

// The run's exclusions and warnings on stderr, prefixed "wiser COMMAND: ".
void NoteExclusions(const char* command, const reports::RunSummary& run);

// Loads and summarises each run folder, noting its exclusions and warnings.
// Throws std::runtime_error for a folder that cannot be read.
std::vector<reports::RunSummary> SummarizeRuns(const char* command,
                                               const std::vector<std::string>& dirs,
                                               const reports::ReportOptions& options);

}  // namespace wiser::benchmark
