// The JSON format: report.json and leaderboard.json.
#include "reports/report_formats.h"

#include "common/text.h"
#include "reports/metric_text.h"

namespace wiser::reports {

namespace {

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

}  // namespace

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
  if (!run.provenance.adapter.empty()) j["provenance"]["adapter"] = run.provenance.adapter;
  if (!run.provenance.compares_with.empty()) {
    j["provenance"]["compares_with"] = run.provenance.compares_with;
  }
  j["control_mode"] = run.provenance.control_mode;
  j["robot"] = run.provenance.robot;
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
  j["clamped"] = {
      {"episodes", run.clamped.episodes},
      {"rows", run.clamped.rows},
      {"entries", std::vector<int>(run.clamped.entries.begin(), run.clamped.entries.end())}};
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
    beside.push_back(
        {{"name", r->summary.name}, {"compares_with", r->summary.provenance.compares_with}});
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

}  // namespace wiser::reports
