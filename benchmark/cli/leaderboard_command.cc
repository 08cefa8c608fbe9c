// `wiser leaderboard`: verify (replay) and rank the run folders in a folder; the site with --out.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <algorithm>
#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/report_flags.h"
#include "benchmark/cli/task_flags.h"

#include "benchmark/replay.h"
#include "reports/leaderboard.h"
#include "reports/report_formats.h"
#include "reports/run_summary.h"
#include "reports/site_writer.h"

namespace wiser::benchmark {

namespace fs = std::filesystem;

int LeaderboardCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  std::string out;
  std::string replay = "auto";
  int jobs = 2;
  FlagParser flags("leaderboard",
                   "Gather the run folders in DIR (each subfolder with a run.json), replay-verify\n"
                   "them, and rank the standard-protocol runs by test success (ties: train\n"
                   "success). Complete runs off the protocol are listed unranked; incomplete\n"
                   "runs, other schema or catalog versions are listed as not included. The seed\n"
                   "paper's Table 1 is shown apart as a reference (another simulator). Prints\n"
                   "Markdown to stdout; --out SITE also writes the static HTML site.",
                   "DIR [flags]");
  flags.AddString("out", &out, "folder for the HTML site (index.html, run pages, protocol.html)");
  flags.AddChoice("replay", &replay,
                  "auto: replay runs without a replay.json from this build, except runs this build "
                  "evaluated on this host (live); always: replay "
                  "every comparable run; never: use the replay.json files as they are",
                  {"auto", "always", "never"});
  flags.AddInt("jobs", &jobs, "parallel replay workers", 1, 64);
  AddCatalogFlags(flags, &tasks);
  flags.AddString("picture-cache", &tasks.picture_cache, "folder for generated pictures (replay)");
  std::vector<std::string> positionals;
  if (!flags.ParseWithPositionals(args, &positionals)) return 0;
  if (positionals.size() != 1) {
    throw UsageError("give one folder of run folders: wiser leaderboard DIR");
  }
  const std::string root = positionals[0];
  if (!fs::is_directory(root)) {
    throw std::runtime_error("'" + root + "' is not a folder");
  }
  const tasks::Catalog catalog = tasks.Load();
  const reports::ReportOptions options = ReportOptionsFor(catalog);

  std::vector<fs::path> dirs;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (!entry.is_directory()) continue;
    if (fs::exists(entry.path() / "run.json")) {
      dirs.push_back(entry.path());
    } else {
      std::fprintf(stderr, "wiser leaderboard: skipping '%s' (no run.json)\n",
                   entry.path().string().c_str());
    }
  }
  std::sort(dirs.begin(), dirs.end());

  std::vector<reports::RunSummary> runs;
  for (const fs::path& dir : dirs) {
    reports::RunSummary run = reports::LoadAndSummarize(dir.string(), options);
    const bool stale = run.verification == reports::Verification::kNotReplayed ||
                       run.verification == reports::Verification::kStale;
    if (run.comparable() && (replay == "always" || (replay == "auto" && stale))) {
      std::fprintf(stderr, "wiser leaderboard: replaying '%s' (%s) ...\n", run.dir.c_str(),
                   run.verification_text.c_str());
      try {
        const ReplayVerdict verdict = ReplayRun(catalog, run.dir, tasks.picture_cache, jobs);
        std::fprintf(stderr,
                     "wiser leaderboard:   %d episodes, %d verified, %zu mismatched -> %s\n",
                     verdict.episodes, verdict.verified, verdict.mismatches.size(),
                     verdict.ok() ? "verified" : "NOT VERIFIED");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "wiser leaderboard:   cannot replay: %s\n", e.what());
      }
      run = reports::LoadAndSummarize(dir.string(), options);
    }
    if (!run.readable()) {
      std::fprintf(stderr, "wiser leaderboard: not included: %s\n", run.load_error.c_str());
    }
    NoteExclusions("leaderboard", run);
    runs.push_back(std::move(run));
  }
  const reports::Leaderboard board = reports::BuildLeaderboard(std::move(runs));
  const reports::PaperReference& reference = reports::BundledPaperReference();
  std::cout << reports::MarkdownLeaderboard(board, reference) << std::flush;
  if (!out.empty()) {
    reports::SiteOptions site;
    site.out_dir = out;
    site.generator = Generator();
    reports::WriteSite(board, reference, site);
    std::fprintf(stderr, "wiser leaderboard: wrote %s\n",
                 (fs::path(out) / "index.html").string().c_str());
  }
  return 0;
}

}  // namespace wiser::benchmark
