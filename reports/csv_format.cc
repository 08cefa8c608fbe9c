// The CSV format: runs.csv, rates.csv, failure_modes.csv and episodes.csv.
#include "reports/report_formats.h"

#include "common/text.h"
#include "reports/metric_text.h"

namespace wiser::reports {

namespace {

using common::Join;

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

}  // namespace

std::map<std::string, std::string> CsvReport(const std::vector<RunSummary>& runs) {
  std::string runs_csv =
      CsvRow({"run", "label", "dir", "policy", "provenance", "privileged", "verification",
              "verification_detail", "standard", "deviations", "exclusions", "episodes",
              "planned_episodes", "errors", "env_steps_per_s", "median_latency_ms",
              "catalog_version", "git_revision", "clamped_episodes", "clamped_rows"});
  std::string rates = CsvRow({"run", "label", "split", "group", "value", "metric", "k", "n", "rate",
                              "wilson_low", "wilson_high"});
  std::string modes = CsvRow({"run", "label", "split", "mode", "reason", "count", "n"});
  std::string episodes =
      CsvRow({"run", "task_id", "episode", "split", "category", "index", "cube_phrase",
              "picture_phrase", "outcome", "mode", "reason", "grasp", "reach", "success",
              "instruction", "clamped_rows"});
  for (const RunSummary& run : runs) {
    runs_csv +=
        CsvRow({run.name, run.label, run.dir, run.provenance.policy, run.provenance.Text(),
                run.provenance.privileged ? "true" : "false", VerificationName(run.verification),
                run.verification_text, run.standard() ? "true" : "false",
                Join(run.deviations, "; "), Join(run.exclusions, "; "),
                std::to_string(run.episodes()), std::to_string(run.planned_episodes),
                std::to_string(run.errors()), run.has_fps ? Fixed(run.env_steps_per_s, 4) : "",
                run.has_latency ? Fixed(run.median_latency_ms, 4) : "",
                run.config.value("catalog_version", ""), run.context.value("git_revision", ""),
                std::to_string(run.clamped.episodes), std::to_string(run.clamped.rows)});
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
                  r.metrics.reach ? "1" : "0", r.metrics.success ? "1" : "0", r.instruction,
                  std::to_string(r.clamped ? r.clamped->rows : 0)});
    }
  }
  return {{"runs.csv", runs_csv},
          {"rates.csv", rates},
          {"failure_modes.csv", modes},
          {"episodes.csv", episodes}};
}

}  // namespace wiser::reports
