// `wiser report`, `wiser leaderboard`, `wiser web`: the command-line glue over
// the reports library (reports/), which reads result files only. The glue
// adds what needs the simulator side: the task catalog (its version and
// category order) and, for the leaderboard, replay verification.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "benchmark/cli_flags.h"
#include "benchmark/commands.h"
#include "benchmark/replay.h"
#include "benchmark/task_flags.h"
#include "reports/file_output.h"
#include "reports/leaderboard.h"
#include "reports/report_formats.h"
#include "reports/run_data.h"
#include "reports/run_summary.h"
#include "reports/site_writer.h"

namespace wiser::benchmark {
namespace {
namespace fs = std::filesystem;

// The catalog flags: where the expected catalog version and category order
// come from.
void AddCatalogFlags(FlagParser& flags, TaskFlags* tasks) {
  flags.AddString("catalog", &tasks->catalog,
                  "task catalog JSON the runs are compared against (empty: the bundled one)");
  flags.AddString("assets", &tasks->assets, "original WISER asset pack instead of the catalog");
}

reports::ReportOptions Options(const tasks::Catalog& catalog) {
  reports::ReportOptions options;
  options.catalog_version = catalog.version;
  options.category_order = catalog.CategoryNames();
  options.git_revision = WISER_GIT_REVISION;
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) == 0) options.host = host;
  return options;
}

std::string Generator() { return "wiser " WISER_VERSION " (git " WISER_GIT_REVISION ")"; }

void NoteExclusions(const char* command, const reports::RunSummary& run) {
  for (const auto& e : run.exclusions) {
    std::fprintf(stderr, "wiser %s: note: run '%s': %s\n", command, run.dir.c_str(), e.c_str());
  }
  for (const auto& w : run.warnings) {
    std::fprintf(stderr, "wiser %s: warning: run '%s': %s\n", command, run.dir.c_str(), w.c_str());
  }
}

}  // namespace

int ReportCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  std::string format = "markdown";
  std::string out;
  FlagParser flags("report",
                   "Grasp / Reach / Success of run folders, laid out like the paper's Table 1\n"
                   "(each rate with n and a Wilson 95% interval), with rollout speed, policy\n"
                   "latency and breakdowns: per category, by cube and picture phrasing, and\n"
                   "failure modes (docs/reports.md). Prints Markdown to stdout; --out DIR also\n"
                   "writes the chosen format's files (csv: runs, rates, failure_modes,\n"
                   "episodes; json: report.json; tex: table.tex, categories.tex; markdown:\n"
                   "report.md). The same runs give byte-identical files.\n"
                   "usage: wiser report RUN... [flags]");
  flags.AddChoice("format", &format, "file format written with --out",
                  {"markdown", "csv", "json", "tex"});
  flags.AddString("out", &out, "folder for the report files (created if missing)");
  AddCatalogFlags(flags, &tasks);
  std::vector<std::string> rest;
  const std::vector<std::string> dirs = SplitPositionals(args, &rest);
  if (!flags.Parse(rest)) {
    std::cout << flags.Help();
    return 0;
  }
  if (dirs.empty()) throw UsageError("give one or more run folders: wiser report RUN...");
  if (format != "markdown" && out.empty()) {
    throw UsageError("--format " + format + " writes files: give --out DIR");
  }
  const reports::ReportOptions options = Options(tasks.Load());
  std::vector<reports::RunSummary> runs;
  for (const auto& dir : dirs) {
    runs.push_back(reports::Summarize(reports::LoadRun(dir), options));
    NoteExclusions("report", runs.back());
  }
  const std::string markdown = reports::MarkdownReport(runs);
  std::cout << markdown;
  if (!out.empty()) {
    if (format == "markdown") {
      reports::WriteTextFile((fs::path(out) / "report.md").string(), markdown);
    } else if (format == "csv") {
      reports::WriteFiles(out, reports::CsvReport(runs));
    } else if (format == "json") {
      reports::WriteTextFile((fs::path(out) / "report.json").string(),
                             reports::JsonText(reports::ReportJson(runs)));
    } else {
      reports::WriteFiles(out, reports::TexReport(runs));
    }
    std::fprintf(stderr, "wiser report: wrote %s files to %s\n", format.c_str(), out.c_str());
  }
  return 0;
}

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
                   "Markdown to stdout; --out SITE also writes the static HTML site.\n"
                   "usage: wiser leaderboard DIR [flags]");
  flags.AddString("out", &out, "folder for the HTML site (index.html, run pages, protocol.html)");
  flags.AddChoice("replay", &replay,
                  "auto: replay runs without a replay.json from this build, except runs this build "
                  "evaluated on this host (live); always: replay "
                  "every comparable run; never: use the replay.json files as they are",
                  {"auto", "always", "never"});
  flags.AddInt("jobs", &jobs, "parallel replay workers", 1, 64);
  AddCatalogFlags(flags, &tasks);
  flags.AddString("picture-cache", &tasks.picture_cache, "folder for generated pictures (replay)");
  std::vector<std::string> rest;
  const std::vector<std::string> positionals = SplitPositionals(args, &rest);
  if (!flags.Parse(rest)) {
    std::cout << flags.Help();
    return 0;
  }
  if (positionals.size() != 1) {
    throw UsageError("give one folder of run folders: wiser leaderboard DIR");
  }
  const std::string root = positionals[0];
  if (!fs::is_directory(root)) {
    throw std::runtime_error("'" + root + "' is not a folder");
  }
  const tasks::Catalog catalog = tasks.Load();
  const reports::ReportOptions options = Options(catalog);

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

int WebCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  std::string out;
  std::string title = "WISER leaderboard";
  FlagParser flags("web",
                   "Write the static HTML site for the given run folders: index.html (their\n"
                   "leaderboard and the seed paper's reference table), a page per run (per-\n"
                   "category chart, breakdowns, per-task grid linking frames and videos, which\n"
                   "are copied into the site) and protocol.html. Works from file:// with no\n"
                   "network. Does not replay: uses each run's replay.json as it is.\n"
                   "usage: wiser web RUN... --out DIR [flags]");
  flags.AddString("out", &out, "folder for the site (created if missing)");
  flags.AddString("title", &title, "title of the index page");
  AddCatalogFlags(flags, &tasks);
  std::vector<std::string> rest;
  const std::vector<std::string> dirs = SplitPositionals(args, &rest);
  if (!flags.Parse(rest)) {
    std::cout << flags.Help();
    return 0;
  }
  if (dirs.empty()) throw UsageError("give one or more run folders: wiser web RUN... --out DIR");
  if (out.empty()) throw UsageError("--out DIR is required");
  const reports::ReportOptions options = Options(tasks.Load());
  std::vector<reports::RunSummary> runs;
  for (const auto& dir : dirs) {
    runs.push_back(reports::Summarize(reports::LoadRun(dir), options));
    NoteExclusions("web", runs.back());
  }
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
