// The Markdown format: the tables `wiser report` and `wiser leaderboard` print.
#include "reports/report_formats.h"

#include <sstream>

#include "common/text.h"
#include "reports/metric_text.h"

namespace wiser::reports {

namespace {

using common::Join;

// Markdown table cells may not hold '|' or newlines.
std::string Md(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string MdRow(const std::vector<std::string>& cells) {
  std::string row = "|";
  for (const auto& c : cells) row += " " + c + " |";
  return row + "\n";
}

// Header and alignment rows; `left` columns are left-aligned, the rest right.
std::string MdHeader(const std::vector<std::string>& titles, size_t left) {
  std::string align = "|";
  for (size_t i = 0; i < titles.size(); ++i) align += i < left ? "---|" : "---:|";
  return MdRow(titles) + align + "\n";
}

std::string Percent(int count, int n) {
  if (n == 0) return "-";
  return Fixed(100.0 * count / n, 1) + "%";
}

std::string Counted(const Rate& r) {
  if (r.n == 0) return "-";
  return RateText(r) + " (" + std::to_string(r.k) + "/" + std::to_string(r.n) + ")";
}

std::string FpsText(const RunSummary& run) {
  return run.has_fps ? Fixed(run.env_steps_per_s, 1) : "-";
}

std::string LatencyText(const RunSummary& run) {
  return run.has_latency ? Fixed(run.median_latency_ms, 2) : "-";
}

// The Table-1-like block shared by report and leaderboard: Grasp / Reach /
// Success per split with intervals.
std::vector<std::string> SplitCells(const RunSummary& run, bool with_n) {
  std::vector<std::string> cells;
  for (const char* split : kSplits) {
    const Counts& c = run.Split(split);
    if (with_n) cells.push_back(std::to_string(c.n));
    for (int m = 0; m < 3; ++m) cells.push_back(RateWithInterval(MetricRate(c, m)));
  }
  return cells;
}

std::vector<std::string> SplitTitles(bool with_n) {
  std::vector<std::string> titles;
  for (const char* split : {"Train", "Test"}) {
    if (with_n) titles.push_back(std::string(split) + " n");
    for (const char* m : kMetricTitles) titles.push_back(std::string(split) + " " + m);
  }
  return titles;
}

void MdStatus(const RunSummary& run, std::ostringstream& out) {
  out << "- Policy: " << Md(run.provenance.Text())
      << (run.provenance.privileged ? " — **privileged** (sees simulator state)" : "") << "\n";
  out << "- Control mode: " << Md(run.provenance.control_mode) << "\n";
  out << "- Robot: " << Md(run.provenance.robot) << "\n";
  out << "- Verification: " << Md(run.verification_text) << "\n";
  if (run.standard()) {
    out << "- Protocol: standard (every task of both splits once)\n";
  } else if (!run.deviations.empty()) {
    out << "- Protocol: not standard: " << Md(Join(run.deviations, "; ")) << "\n";
  }
  if (!run.exclusions.empty()) {
    out << "- **Not comparable**: " << Md(Join(run.exclusions, "; ")) << "\n";
  }
  if (run.clamped.rows > 0) {
    out << "- Clamped actions: " << Md(run.clamped.Text(run.ActionWidth()))
        << " out of range (joint limits, gripper [-1, 1]) and clamped by the simulator\n";
  }
  if (run.earlier_attempts > 0) {
    out << "- Retried: " << run.earlier_attempts
        << " earlier attempts of episodes that ended in error are kept in episodes.jsonl; the "
           "tables count each episode's latest attempt\n";
  }
  if (!run.identity_digest.empty()) {
    out << "- Policy identity: `" << Md(run.identity_digest) << "`"
        << (run.identity_changes > 0
                ? " (changed " + std::to_string(run.identity_changes) + " times during the run)"
                : std::string())
        << "\n";
  }
  for (const auto& w : run.warnings) out << "- Warning: " << Md(w) << "\n";
  const std::string revision = run.context.value("git_revision", "");
  const std::string date = run.context.value("date", "");
  if (!revision.empty() || !date.empty()) {
    out << "- Ran: " << Md(date) << (revision.empty() ? "" : ", git " + Md(revision)) << "\n";
  }
}

void MdBreakdowns(const RunSummary& run, std::ostringstream& out) {
  out << "\n### Per category\n\n";
  std::vector<std::string> titles = {"Category"};
  for (const auto& t : SplitTitles(true)) titles.push_back(t);
  out << MdHeader(titles, 1);
  for (const auto& category : run.categories) {
    std::vector<std::string> cells = {Md(category)};
    for (const char* split : kSplits) {
      const auto it = run.by_category.find({split, category});
      const Counts c = it == run.by_category.end() ? Counts{} : it->second;
      cells.push_back(std::to_string(c.n));
      for (int m = 0; m < 3; ++m) cells.push_back(Counted(MetricRate(c, m)));
    }
    out << MdRow(cells);
  }

  const auto phrasing = [&](const char* title,
                            const std::map<std::pair<std::string, std::string>, Counts>& table,
                            std::initializer_list<const char*> kinds) {
    out << "\n### " << title << "\n\n";
    out << MdHeader({"Split", "Phrasing", "n", "Grasp", "Reach", "Success"}, 2);
    for (const char* split : kSplits) {
      for (const char* kind : kinds) {
        const auto it = table.find({split, kind});
        if (it == table.end()) continue;
        out << MdRow({split, kind, std::to_string(it->second.n),
                      RateWithInterval(it->second.Grasp()), RateWithInterval(it->second.Reach()),
                      RateWithInterval(it->second.Success())});
      }
    }
  };
  phrasing("By cube phrasing", run.by_cube_phrase, {"colour", "positional"});
  phrasing("By picture phrasing", run.by_picture_phrase, {"literal", "knowledge"});

  out << "\n### Failure modes\n\nOne label per episode, first match in this order: error, wrong "
         "cube, wrong picture, dropped, timed out (docs/reports.md).\n\n";
  std::vector<std::string> mode_titles = {"Split", "n", "success"};
  for (const FailureMode mode : kFailureModes) mode_titles.push_back(FailureModeTitle(mode));
  out << MdHeader(mode_titles, 1);
  for (const char* split : kSplits) {
    const Counts& c = run.Split(split);
    if (c.n == 0) continue;
    std::vector<std::string> cells = {
        split, std::to_string(c.n),
        std::to_string(c.success) + " (" + Percent(c.success, c.n) + ")"};
    const auto modes = run.failure_modes.find(split);
    for (const FailureMode mode : kFailureModes) {
      int count = 0;
      if (modes != run.failure_modes.end()) {
        const auto it = modes->second.find(mode);
        if (it != modes->second.end()) count = it->second;
      }
      cells.push_back(std::to_string(count) + " (" + Percent(count, c.n) + ")");
    }
    out << MdRow(cells);
  }

  out << "\n### Errors by reason\n\n";
  if (run.errors() == 0) {
    out << "No episode ended in error.\n";
  } else {
    out << MdHeader({"Split", "Reason", "Episodes"}, 2);
    for (const char* split : kSplits) {
      const auto it = run.error_reasons.find(split);
      if (it == run.error_reasons.end()) continue;
      for (const auto& [reason, count] : it->second) {
        out << MdRow({split, Md(reason), std::to_string(count)});
      }
    }
  }
}

}  // namespace

std::string MarkdownReport(const std::vector<RunSummary>& runs) {
  std::ostringstream out;
  out << "# WISER results\n\n"
         "Grasp / Reach / Success at the final step of each episode; each rate with its Wilson "
         "95% interval, n episodes per split. Episodes that ended in error count as failures "
         "and are also counted under Errors. Env steps/s: control steps per second of episode "
         "wall time (per worker); latency: median policy query time.\n\n";
  std::vector<std::string> titles = {"Run", "Policy"};
  for (const auto& t : SplitTitles(true)) titles.push_back(t);
  for (const char* t : {"Errors", "Env steps/s", "Median latency (ms)"}) titles.push_back(t);
  out << MdHeader(titles, 2);
  for (const RunSummary& run : runs) {
    std::vector<std::string> cells = {Md(DisplayLabel(run)), Md(run.provenance.Text())};
    for (auto& c : SplitCells(run, true)) cells.push_back(std::move(c));
    cells.push_back(std::to_string(run.errors()));
    cells.push_back(FpsText(run));
    cells.push_back(LatencyText(run));
    out << MdRow(cells);
  }
  for (const RunSummary& run : runs) {
    out << "\n## " << Md(DisplayLabel(run)) << " (`" << Md(run.dir) << "`)\n\n";
    if (!run.readable()) {
      out << "- **Not readable**: " << Md(run.load_error) << "\n";
      continue;
    }
    MdStatus(run, out);
    MdBreakdowns(run, out);
  }
  return out.str();
}

std::string MarkdownLeaderboard(const Leaderboard& board, const PaperReference& reference) {
  std::ostringstream out;
  out << "# WISER leaderboard\n\n";
  out << "## Ranked: standard protocol\n\n"
         "Every task of both splits once (576 episodes), 120 steps, main camera 448x224, wrist "
         "128x128. Ranked by test success, ties by train success. Rates with Wilson 95% "
         "intervals; errors count as failures.\n\n";
  std::vector<std::string> titles = {"Rank", "Run", "Policy", "Verified"};
  for (const auto& t : SplitTitles(false)) titles.push_back(t);
  titles.push_back("Errors");
  if (board.ranked.empty()) {
    out << "No run follows the standard protocol yet.\n";
  } else {
    out << MdHeader(titles, 4);
    for (const RankedRun& r : board.ranked) {
      std::vector<std::string> cells = {std::to_string(r.rank), Md(DisplayLabel(r.summary)),
                                        Md(r.summary.provenance.Text()),
                                        Md(r.summary.verification_text)};
      for (auto& c : SplitCells(r.summary, false)) cells.push_back(std::move(c));
      cells.push_back(std::to_string(r.summary.errors()));
      out << MdRow(cells);
    }
  }
  if (!board.unranked.empty()) {
    out << "\n## Not ranked: complete runs off the standard protocol\n\n";
    std::vector<std::string> t = {"Run", "Policy", "Verified", "Departs from the protocol"};
    for (const auto& s : SplitTitles(true)) t.push_back(s);
    t.push_back("Errors");
    out << MdHeader(t, 4);
    for (const RunSummary& run : board.unranked) {
      std::vector<std::string> cells = {Md(DisplayLabel(run)), Md(run.provenance.Text()),
                                        Md(run.verification_text), Md(Join(run.deviations, "; "))};
      for (auto& c : SplitCells(run, true)) cells.push_back(std::move(c));
      cells.push_back(std::to_string(run.errors()));
      out << MdRow(cells);
    }
  }
  if (!board.excluded.empty()) {
    out << "\n## Not included: runs that cannot be compared\n\n";
    out << MdHeader({"Run", "Folder", "Why"}, 3);
    for (const RunSummary& run : board.excluded) {
      const std::string why = run.readable() ? Join(run.exclusions, "; ") : run.load_error;
      out << MdRow({Md(DisplayLabel(run)), "`" + Md(run.dir) + "`", Md(why)});
    }
  }
  out << "\n## Reference: the seed paper's Table 1 (not ranked)\n\n"
      << Md(reference.title) << " (" << Md(reference.authors) << "), " << Md(reference.table)
      << "; code: " << reference.code << ".\n\n**Measured in " << Md(reference.simulator)
      << ", a different simulator from this harness.** " << Md(reference.note) << "\n\n";
  out << MdHeader({"Method", "Group", "H100 GPU hours", "Train Grasp", "Train Reach",
                   "Train Success", "Test Grasp", "Test Reach", "Test Success"},
                  2);
  for (const ReferenceRow& row : reference.rows) {
    std::vector<std::string> cells = {row.average ? "*" + Md(row.method) + "*" : Md(row.method),
                                      Md(row.group),
                                      row.gpu_hours ? Fixed(*row.gpu_hours, 0) : "-"};
    for (const double v : row.train) cells.push_back(Fixed(v, 2));
    for (const double v : row.test) cells.push_back(Fixed(v, 2));
    out << MdRow(cells);
  }
  const std::vector<const RankedRun*> beside = RunsBesideReference(board, reference);
  if (!beside.empty()) {
    out << "\n### Run here, beside the paper's rows\n\n"
           "Ranked runs of this harness whose policy declares itself the counterpart of one of "
           "the groups above (`compares_with` in its metadata), verified or live: the same tasks "
           "and metrics in another simulator, read side by side, not as one ranking.\n\n";
    std::vector<std::string> t = {"Rank", "Run", "Counterpart of", "Verified"};
    for (const auto& s : SplitTitles(false)) t.push_back(s);
    out << MdHeader(t, 4);
    for (const RankedRun* r : beside) {
      std::vector<std::string> cells = {std::to_string(r->rank), Md(DisplayLabel(r->summary)),
                                        Md(r->summary.provenance.compares_with),
                                        Md(r->summary.verification_text)};
      for (auto& c : SplitCells(r->summary, false)) cells.push_back(std::move(c));
      out << MdRow(cells);
    }
    bool scorers = false;
    for (const RankedRun* r : beside) {
      if (r->summary.provenance.scorer.empty()) continue;
      if (!scorers)
        out << "\nScorers trained here (the model card is in the run's parameters):\n\n";
      scorers = true;
      out << "- " << Md(DisplayLabel(r->summary)) << ": " << Md(r->summary.provenance.scorer)
          << "\n";
    }
  }
  return out.str();
}

}  // namespace wiser::reports
