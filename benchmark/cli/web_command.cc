// `wiser web`: the static HTML site for chosen run folders.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/report_flags.h"
#include "benchmark/cli/task_flags.h"
#include "reports/leaderboard.h"
#include "reports/run_data.h"
#include "reports/run_summary.h"
#include "reports/site_writer.h"

namespace wiser::benchmark {

namespace fs = std::filesystem;

int WebCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  std::string out;
  std::string title = "WISER leaderboard";
  FlagParser flags("web",
                   "Write the static HTML site for the given run folders: index.html (their\n"
                   "leaderboard and the seed paper's reference table), a page per run (per-\n"
                   "category chart, breakdowns, per-task grid linking frames and videos, which\n"
                   "are copied into the site) and protocol.html. Works from file:// with no\n"
                   "network. Does not replay: uses each run's replay.json as it is.",
                   "RUN... --out DIR [flags]");
  flags.AddString("out", &out, "folder for the site (created if missing)");
  flags.AddString("title", &title, "title of the index page");
  AddCatalogFlags(flags, &tasks);
  std::vector<std::string> dirs;
  if (!flags.ParseWithPositionals(args, &dirs)) return 0;
  if (dirs.empty()) throw UsageError("give one or more run folders: wiser web RUN... --out DIR");
  if (out.empty()) throw UsageError("--out DIR is required");
  std::vector<reports::RunSummary> runs =
      SummarizeRuns("web", dirs, ReportOptionsFor(tasks.Load()));
  const reports::Leaderboard board = reports::BuildLeaderboard(std::move(runs));
  reports::SiteOptions site;
  site.out_dir = out;
  site.title = title;
  site.generator = Generator();
  reports::WriteSite(board, reports::BundledPaperReference(), site);
  std::printf("wiser web: wrote %s (%zu ranked, %zu unranked, %zu not included)\n",
              (fs::path(out) / "index.html").string().c_str(), board.ranked.size(),
              board.unranked.size(), board.excluded.size());
  return 0;
}

}  // namespace wiser::benchmark
