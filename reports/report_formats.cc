#include "reports/report_formats.h"
#include "common/text.h"

#include <algorithm>
#include <cstdio>
#include <set>
#include <sstream>

namespace wiser::reports {

namespace {

const char* const kMetricNames[] = {"grasp", "reach", "success"};
const char* const kMetricTitles[] = {"Grasp", "Reach", "Success"};

std::string Fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, RoundTo(value, decimals));
  return text;
}

Rate MetricRate(const Counts& c, int metric) {
  switch (metric) {
    case 0:
      return c.Grasp();
    case 1:
      return c.Reach();
    default:
      return c.Success();
  }
}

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
  out << "- Verification: " << Md(run.verification_text) << "\n";
  if (run.standard()) {
    out << "- Protocol: standard (every task of both splits once)\n";
  } else if (!run.deviations.empty()) {
    out << "- Protocol: not standard: " << Md(Join(run.deviations, "; ")) << "\n";
  }
  if (!run.exclusions.empty()) {
    out << "- **Not comparable**: " << Md(Join(run.exclusions, "; ")) << "\n";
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

nlohmann::json RateJson(const Rate& r) {
  return {{"k", r.k},
          {"n", r.n},
          {"rate", RoundTo(r.rate, 4)},
          {"wilson95", {RoundTo(r.wilson.low, 4), RoundTo(r.wilson.high, 4)}}};
}

nlohmann::json CountsJson(const Counts& c) {
  nlohmann::json j = {{"n", c.n}, {"errors", c.errors}};
  for (int m = 0; m < 3; ++m) j[kMetricNames[m]] = RateJson(MetricRate(c, m));
  return j;
}

nlohmann::json GroupJson(const std::map<std::pair<std::string, std::string>, Counts>& table,
                         const char* key) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [split_key, counts] : table) {
    nlohmann::json j = CountsJson(counts);
    j["split"] = split_key.first;
    j[key] = split_key.second;
    list.push_back(std::move(j));
  }
  return list;
}

// CSV field, quoted when it must be (RFC 4180).
std::string Csv(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string CsvRow(const std::vector<std::string>& cells) {
  std::string row;
  for (size_t i = 0; i < cells.size(); ++i) row += (i ? "," : "") + Csv(cells[i]);
  return row + "\n";
}

std::vector<std::string> CsvRate(const Rate& r) {
  return {std::to_string(r.k), std::to_string(r.n), Fixed(r.rate, 4), Fixed(r.wilson.low, 4),
          Fixed(r.wilson.high, 4)};
}

// Two-decimal value of a rate as an integer in [0, 100], the precision the
// LaTeX table prints and ranks at; -1 for no data.
int Hundredths(const Rate& r) {
  if (r.n == 0) return -1;
  return static_cast<int>(RoundTo(r.rate * 100, 0));
}

// Wraps `text` in \textbf or \underline when `value` is the best or second
// best of `column` (only with two or more runs holding data).
std::string Highlight(const std::string& text, int value, const std::vector<int>& column) {
  std::set<int, std::greater<int>> distinct;
  int with_data = 0;
  for (const int v : column) {
    if (v >= 0) {
      distinct.insert(v);
      ++with_data;
    }
  }
  if (value < 0 || with_data < 2) return text;
  auto it = distinct.begin();
  if (value == *it) return "\\textbf{" + text + "}";
  if (distinct.size() > 1 && value == *std::next(it)) return "\\underline{" + text + "}";
  return text;
}

std::string TexRate(const Rate& r) { return r.n == 0 ? "--" : Fixed(r.rate, 2); }

std::string TexLabel(const RunSummary& run) {
  return TexEscape(run.label) + (run.provenance.privileged ? " (privileged)" : "");
}

}  // namespace

std::string RateText(const Rate& r) { return r.n == 0 ? "-" : Fixed(r.rate, 2); }

std::string RateWithInterval(const Rate& r) {
  if (r.n == 0) return "-";
  return Fixed(r.rate, 2) + " [" + Fixed(r.wilson.low, 2) + ", " + Fixed(r.wilson.high, 2) + "]";
}

std::string DisplayLabel(const RunSummary& run) {
  return run.label + (run.provenance.privileged ? " [privileged]" : "");
}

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
      if (!scorers) out << "\nScorers trained here (the model card is in the run's parameters):\n\n";
      scorers = true;
      out << "- " << Md(DisplayLabel(r->summary)) << ": " << Md(r->summary.provenance.scorer) << "\n";
    }
  }
  return out.str();
}

std::map<std::string, std::string> CsvReport(const std::vector<RunSummary>& runs) {
  std::string runs_csv =
      CsvRow({"run", "label", "dir", "policy", "provenance", "privileged", "verification",
              "verification_detail", "standard", "deviations", "exclusions", "episodes",
              "planned_episodes", "errors", "env_steps_per_s", "median_latency_ms",
              "catalog_version", "git_revision"});
  std::string rates = CsvRow({"run", "label", "split", "group", "value", "metric", "k", "n", "rate",
                              "wilson_low", "wilson_high"});
  std::string modes = CsvRow({"run", "label", "split", "mode", "reason", "count", "n"});
  std::string episodes =
      CsvRow({"run", "task_id", "episode", "split", "category", "index", "cube_phrase",
              "picture_phrase", "outcome", "mode", "reason", "grasp", "reach", "success"});
  for (const RunSummary& run : runs) {
    runs_csv +=
        CsvRow({run.name, run.label, run.dir, run.provenance.policy, run.provenance.Text(),
                run.provenance.privileged ? "true" : "false", VerificationName(run.verification),
                run.verification_text, run.standard() ? "true" : "false",
                Join(run.deviations, "; "), Join(run.exclusions, "; "),
                std::to_string(run.episodes()), std::to_string(run.planned_episodes),
                std::to_string(run.errors()), run.has_fps ? Fixed(run.env_steps_per_s, 4) : "",
                run.has_latency ? Fixed(run.median_latency_ms, 4) : "",
                run.config.value("catalog_version", ""), run.context.value("git_revision", "")});
    const auto rate_rows = [&](const std::string& split, const std::string& group,
                               const std::string& value, const Counts& c) {
      for (int m = 0; m < 3; ++m) {
        std::vector<std::string> cells = {run.name, run.label, split,
                                          group,    value,     kMetricNames[m]};
        for (auto& x : CsvRate(MetricRate(c, m))) cells.push_back(std::move(x));
        rates += CsvRow(cells);
      }
    };
    for (const char* split : kSplits) {
      if (run.Split(split).n > 0) rate_rows(split, "all", "", run.Split(split));
    }
    for (const char* split : kSplits) {
      for (const auto& category : run.categories) {
        const auto it = run.by_category.find({split, category});
        if (it != run.by_category.end()) rate_rows(split, "category", category, it->second);
      }
    }
    for (const auto& [key, c] : run.by_cube_phrase)
      rate_rows(key.first, "cube_phrase", key.second, c);
    for (const auto& [key, c] : run.by_picture_phrase) {
      rate_rows(key.first, "picture_phrase", key.second, c);
    }
    for (const char* split : kSplits) {
      const Counts& c = run.Split(split);
      if (c.n == 0) continue;
      // One row per mode, "none" for the successes, the error mode one row per
      // reason (a single row of 0 when there is none): a split's counts sum to
      // its n.
      const auto found = run.failure_modes.find(split);
      const auto reasons = run.error_reasons.find(split);
      modes += CsvRow({run.name, run.label, split, FailureModeName(FailureMode::kNone), "",
                       std::to_string(c.success), std::to_string(c.n)});
      for (const FailureMode mode : kFailureModes) {
        if (mode == FailureMode::kError && reasons != run.error_reasons.end()) {
          for (const auto& [reason, count] : reasons->second) {
            modes += CsvRow({run.name, run.label, split, FailureModeName(mode), reason,
                             std::to_string(count), std::to_string(c.n)});
          }
          continue;
        }
        int count = 0;
        if (found != run.failure_modes.end() && found->second.count(mode)) {
          count = found->second.at(mode);
        }
        modes += CsvRow({run.name, run.label, split, FailureModeName(mode), "",
                         std::to_string(count), std::to_string(c.n)});
      }
    }
    for (const EpisodeRecord& r : run.records) {
      episodes +=
          CsvRow({run.name, r.task_id, std::to_string(r.episode), r.split, r.category,
                  std::to_string(r.index), r.cube_by_colour ? "colour" : "positional",
                  r.picture_literal ? "literal" : "knowledge", OutcomeName(r.outcome),
                  FailureModeName(ClassifyEpisode(r)), r.reason, r.metrics.grasp ? "1" : "0",
                  r.metrics.reach ? "1" : "0", r.metrics.success ? "1" : "0"});
    }
  }
  return {{"runs.csv", runs_csv},
          {"rates.csv", rates},
          {"failure_modes.csv", modes},
          {"episodes.csv", episodes}};
}

nlohmann::json RunJson(const RunSummary& run, bool with_episodes) {
  nlohmann::json j;
  j["name"] = run.name;
  j["dir"] = run.dir;
  j["label"] = run.label;
  if (!run.readable()) {
    j["load_error"] = run.load_error;
    return j;
  }
  j["privileged"] = run.provenance.privileged;
  j["provenance"] = {{"policy", run.provenance.policy},     {"name", run.provenance.name},
                     {"protocol", run.provenance.protocol}, {"endpoint", run.provenance.endpoint},
                     {"details", run.provenance.details},   {"text", run.provenance.Text()}};
  if (!run.provenance.compares_with.empty()) {
    j["provenance"]["compares_with"] = run.provenance.compares_with;
  }
  j["verification"] = {{"status", VerificationName(run.verification)},
                       {"text", run.verification_text}};
  j["standard_protocol"] = run.standard();
  j["comparable"] = run.comparable();
  j["deviations"] = run.deviations;
  j["exclusions"] = run.exclusions;
  j["warnings"] = run.warnings;
  j["episodes"] = run.episodes();
  j["planned_episodes"] = run.planned_episodes;
  j["errors"] = run.errors();
  j["earlier_attempts"] = run.earlier_attempts;
  j["identity"] = {{"digest", run.identity_digest}, {"changes", run.identity_changes}};
  nlohmann::json results = nlohmann::json::object();
  for (const char* split : kSplits) {
    if (run.Split(split).n > 0) results[split] = CountsJson(run.Split(split));
  }
  j["results"] = results;
  nlohmann::json categories = nlohmann::json::array();
  for (const char* split : kSplits) {
    for (const auto& category : run.categories) {
      const auto it = run.by_category.find({split, category});
      if (it == run.by_category.end()) continue;
      nlohmann::json c = CountsJson(it->second);
      c["split"] = split;
      c["category"] = category;
      categories.push_back(std::move(c));
    }
  }
  j["categories"] = categories;
  j["cube_phrase"] = GroupJson(run.by_cube_phrase, "phrasing");
  j["picture_phrase"] = GroupJson(run.by_picture_phrase, "phrasing");
  nlohmann::json modes = nlohmann::json::object();
  for (const char* split : kSplits) {
    if (run.Split(split).n == 0) continue;
    nlohmann::json m = nlohmann::json::object();
    for (const FailureMode mode : kFailureModes) m[FailureModeName(mode)] = 0;
    const auto it = run.failure_modes.find(split);
    if (it != run.failure_modes.end()) {
      for (const auto& [mode, count] : it->second) m[FailureModeName(mode)] = count;
    }
    modes[split] = m;
  }
  j["failure_modes"] = modes;
  nlohmann::json reasons = nlohmann::json::object();
  for (const auto& [split, table] : run.error_reasons) reasons[split] = table;
  j["error_reasons"] = reasons;
  j["timing"] = {
      {"env_steps_per_s",
       run.has_fps ? nlohmann::json(RoundTo(run.env_steps_per_s, 4)) : nlohmann::json(nullptr)},
      {"median_latency_ms", run.has_latency ? nlohmann::json(RoundTo(run.median_latency_ms, 4))
                                            : nlohmann::json(nullptr)},
      {"queries", run.queries}};
  j["config"] = run.config;
  j["context"] = run.context;
  if (with_episodes) {
    nlohmann::json list = nlohmann::json::array();
    for (const EpisodeRecord& r : run.records) {
      list.push_back({{"task_id", r.task_id},
                      {"episode", r.episode},
                      {"outcome", OutcomeName(r.outcome)},
                      {"mode", FailureModeName(ClassifyEpisode(r))},
                      {"reason", r.reason},
                      {"grasp", r.metrics.grasp},
                      {"reach", r.metrics.reach},
                      {"success", r.metrics.success}});
    }
    j["tasks"] = list;
  }
  return j;
}

nlohmann::json ReportJson(const std::vector<RunSummary>& runs) {
  nlohmann::json list = nlohmann::json::array();
  for (const RunSummary& run : runs) list.push_back(RunJson(run, true));
  return {{"schema_version", kReportSchemaVersion}, {"kind", "wiser-report"}, {"runs", list}};
}

nlohmann::json PaperReferenceJson(const PaperReference& ref) {
  nlohmann::json rows = nlohmann::json::array();
  for (const ReferenceRow& row : ref.rows) {
    const auto metrics = [](const double* v) {
      return nlohmann::json{{"grasp", v[0]}, {"reach", v[1]}, {"success", v[2]}};
    };
    rows.push_back(
        {{"method", row.method},
         {"group", row.group},
         {"average", row.average},
         {"gpu_hours", row.gpu_hours ? nlohmann::json(*row.gpu_hours) : nlohmann::json()},
         {"train", metrics(row.train)},
         {"test", metrics(row.test)}});
  }
  return {{"source",
           {{"title", ref.title},
            {"authors", ref.authors},
            {"table", ref.table},
            {"code", ref.code},
            {"simulator", ref.simulator},
            {"note", ref.note}}},
          {"rows", rows}};
}

nlohmann::json LeaderboardJson(const Leaderboard& board, const PaperReference& reference) {
  nlohmann::json ranked = nlohmann::json::array();
  for (const RankedRun& r : board.ranked) {
    nlohmann::json j = RunJson(r.summary, false);
    j["rank"] = r.rank;
    ranked.push_back(std::move(j));
  }
  nlohmann::json unranked = nlohmann::json::array();
  for (const RunSummary& r : board.unranked) unranked.push_back(RunJson(r, false));
  nlohmann::json beside = nlohmann::json::array();
  for (const RankedRun* r : RunsBesideReference(board, reference)) {
    beside.push_back({{"name", r->summary.name}, {"compares_with", r->summary.provenance.compares_with}});
  }
  nlohmann::json excluded = nlohmann::json::array();
  for (const RunSummary& r : board.excluded) {
    excluded.push_back(
        {{"name", r.name},
         {"dir", r.dir},
         {"label", r.label},
         {"why", r.readable() ? r.exclusions : std::vector<std::string>{r.load_error}}});
  }
  return {{"schema_version", kReportSchemaVersion},
          {"kind", "wiser-leaderboard"},
          {"ranked", ranked},
          {"unranked", unranked},
          {"excluded", excluded},
          {"paper_reference", PaperReferenceJson(reference)},
          {"beside_reference", beside}};
}

std::string CanonicalJsonText(const nlohmann::json& document) {
  return document.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string TexEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
      case '%':
      case '$':
      case '#':
      case '_':
      case '{':
      case '}':
        out += '\\';
        out += c;
        break;
      case '~':
        out += "\\textasciitilde{}";
        break;
      case '^':
        out += "\\textasciicircum{}";
        break;
      case '\\':
        out += "\\textbackslash{}";
        break;
      case '<':
        out += "\\textless{}";
        break;
      case '>':
        out += "\\textgreater{}";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::map<std::string, std::string> TexReport(const std::vector<RunSummary>& runs) {
  // Column values for highlighting: [split*3 + metric][run].
  std::vector<std::vector<int>> columns(6);
  for (const RunSummary& run : runs) {
    for (int s = 0; s < 2; ++s) {
      for (int m = 0; m < 3; ++m) {
        columns[s * 3 + m].push_back(Hundredths(MetricRate(run.Split(kSplits[s]), m)));
      }
    }
  }
  std::ostringstream t;
  t << "% WISER results, written by `wiser report --format tex`. Needs \\usepackage{booktabs}.\n"
       "% Grasp / Reach / Success at the final step; errors count as failures. Per column, the\n"
       "% best value across runs is bold and the second best underlined.\n"
       "\\begin{tabular}{lrcccrccc}\n\\toprule\n"
       " & \\multicolumn{4}{c}{Training Set} & \\multicolumn{4}{c}{Test Set} \\\\\n"
       "\\cmidrule(lr){2-5} \\cmidrule(lr){6-9}\n"
       "Method & $n$ & Grasp & Reach & Success & $n$ & Grasp & Reach & Success \\\\\n\\midrule\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunSummary& run = runs[i];
    t << TexLabel(run);
    for (int s = 0; s < 2; ++s) {
      const Counts& c = run.Split(kSplits[s]);
      t << " & " << c.n;
      for (int m = 0; m < 3; ++m) {
        const Rate r = MetricRate(c, m);
        t << " & " << Highlight(TexRate(r), Hundredths(r), columns[s * 3 + m]);
      }
    }
    t << " \\\\\n";
  }
  t << "\\bottomrule\n\\end{tabular}\n";

  // Per-category success, one Train/Test column pair per run.
  std::vector<std::string> categories;
  for (const RunSummary& run : runs) {
    for (const auto& c : run.categories) {
      if (std::find(categories.begin(), categories.end(), c) == categories.end()) {
        categories.push_back(c);
      }
    }
  }
  std::ostringstream c;
  c << "% WISER per-category success, written by `wiser report --format tex`. Needs booktabs.\n"
       "\\begin{tabular}{l";
  for (size_t i = 0; i < runs.size(); ++i) c << "cc";
  c << "}\n\\toprule\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    c << " & \\multicolumn{2}{c}{" << TexLabel(runs[i]) << "}";
  }
  c << " \\\\\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    c << "\\cmidrule(lr){" << 2 + 2 * i << "-" << 3 + 2 * i << "} ";
  }
  c << "\nCategory";
  for (size_t i = 0; i < runs.size(); ++i) c << " & Train & Test";
  c << " \\\\\n\\midrule\n";
  for (const auto& category : categories) {
    c << TexEscape(category);
    for (const RunSummary& run : runs) {
      for (const char* split : kSplits) {
        const auto it = run.by_category.find({split, category});
        c << " & " << (it == run.by_category.end() ? "--" : TexRate(it->second.Success()));
      }
    }
    c << " \\\\\n";
  }
  c << "\\bottomrule\n\\end{tabular}\n";
  return {{"table.tex", t.str()}, {"categories.tex", c.str()}};
}

}  // namespace wiser::reports
