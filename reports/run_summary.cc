#include "reports/run_summary.h"

#include "common/numeric.h"
#include "common/text.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace wiser::reports {

namespace {

// Metadata keys that say what model a policy server runs.
const char* const kProvenanceMetadataKeys[] = {"backend", "checkpoint", "model",
                                               "policy",  "variant",    "version"};

std::string ScalarText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return common::ShortNumber(v.get<double>());
  return v.dump();
}

// One line about a scorer trained here, from its Describe() object.
std::string ScorerText(const nlohmann::json& backend) {
  std::string text = backend.value("model", backend.value("backend", std::string("scorer")));
  std::vector<std::string> parts;
  const std::string digest = backend.value("weights_sha256", std::string());
  if (!digest.empty()) {
    parts.push_back("weights " + digest.substr(0, std::min<size_t>(digest.size(), 23)) + "...");
  }
  if (backend.contains("zero_shot") && backend["zero_shot"].is_object()) {
    std::vector<std::string> figures;
    for (const auto& [key, value] : backend["zero_shot"].items()) {
      if (!value.is_number()) continue;
      figures.push_back(key + "=" +
                        common::ShortNumber(std::round(value.get<double>() * 100) / 100));
    }
    if (!figures.empty()) parts.push_back("zero-shot on the catalog: " + common::Join(figures));
  }
  if (!parts.empty()) text += " (" + common::Join(parts, "; ") + ")";
  return text;
}

Provenance MakeProvenance(const RunData& run) {
  Provenance p;
  p.policy = run.config().value("policy", "");
  p.control_mode = run.header.ControlMode();
  p.robot = run.config().value("robot", "panda");
  const nlohmann::json& context = run.context();
  if (!context.contains("policy") || !context["policy"].is_object()) return p;
  const nlohmann::json& policy = context["policy"];
  const auto text = [&](const char* key) {
    return policy.contains(key) && policy[key].is_string() ? policy[key].get<std::string>() : "";
  };
  p.name = text("name");
  p.protocol = text("protocol");
  p.endpoint = text("endpoint");
  if (policy.contains("adapter") && policy["adapter"].is_object()) {
    p.adapter = policy["adapter"].value("description", "");
  }
  if (policy.contains("parameters") && policy["parameters"].is_object()) {
    for (const auto& [key, value] : policy["parameters"].items()) {
      if (key == "privileged") {
        p.privileged = value.is_boolean() && value.get<bool>();
        continue;
      }
      if (key == "compares_with" && value.is_string()) {
        p.compares_with = value.get<std::string>();
        continue;
      }
      if (key == "backend" && value.is_object() && value.value("trained_here", false)) {
        p.scorer = ScorerText(value);
      }
      if (value.is_primitive() && !value.is_null())
        p.details.push_back(key + "=" + ScalarText(value));
    }
  }
  if (policy.contains("metadata") && policy["metadata"].is_object()) {
    const nlohmann::json& metadata = policy["metadata"];
    if (metadata.contains("compares_with") && metadata["compares_with"].is_string()) {
      p.compares_with = metadata["compares_with"].get<std::string>();
    }
    for (const char* key : kProvenanceMetadataKeys) {
      if (metadata.contains(key) && metadata[key].is_primitive() && !metadata[key].is_null()) {
        p.details.push_back(std::string(key) + "=" + ScalarText(metadata[key]));
        p.model_details.push_back(p.details.back());
      }
    }
  }
  std::sort(p.details.begin(), p.details.end());
  return p;
}

// The first 12 hex digits, keeping the "-dirty" mark of a build from a
// modified tree.
std::string ShortRevision(const std::string& revision) {
  const std::string dirty = "-dirty";
  const bool modified = revision.size() > dirty.size() &&
                        revision.compare(revision.size() - dirty.size(), dirty.size(), dirty) == 0;
  const std::string hex = modified ? revision.substr(0, revision.size() - dirty.size()) : revision;
  return hex.substr(0, 12) + (modified ? dirty : "");
}

void AssessVerification(const RunData& run, const ReportOptions& options, RunSummary* s) {
  if (!run.replay) {
    const nlohmann::json& context = run.context();
    if (!options.git_revision.empty() && !options.host.empty() &&
        context.value("git_revision", "") == options.git_revision &&
        context.value("host", "") == options.host) {
      s->verification = Verification::kLive;
      s->verification_text = "evaluated live by this build (git " +
                             ShortRevision(options.git_revision) + ") on this host; not replayed";
      return;
    }
    s->verification = Verification::kNotReplayed;
    s->verification_text = "not replayed";
    return;
  }
  const nlohmann::json& replay = *run.replay;
  const std::string verdict = replay.value("verdict", "");
  const int episodes = replay.value("episodes", -1);
  std::string revision;
  if (replay.contains("context") && replay["context"].is_object()) {
    revision = replay["context"].value("git_revision", "");
  }
  // A verdict counts only if this build made it about these records:
  // another build may simulate differently, and a resumed run has more.
  if (!options.git_revision.empty() && revision != options.git_revision) {
    s->verification = Verification::kStale;
    s->verification_text = "replayed by another build (git " +
                           (revision.empty() ? std::string("unknown") : ShortRevision(revision)) +
                           ", verdict " + (verdict.empty() ? std::string("none") : verdict) +
                           "; this build is " + ShortRevision(options.git_revision) + ")";
    return;
  }
  if (episodes != s->episodes()) {
    s->verification = Verification::kStale;
    s->verification_text = "stale: the replay covered " + std::to_string(episodes) +
                           " episodes, the run has " + std::to_string(s->episodes());
    return;
  }
  if (verdict != "verified") {
    s->verification = Verification::kMismatch;
    const size_t mismatches = replay.contains("mismatches") && replay["mismatches"].is_array()
                                  ? replay["mismatches"].size()
                                  : 0;
    const size_t problems = replay.contains("problems") && replay["problems"].is_array()
                                ? replay["problems"].size()
                                : 0;
    s->verification_text = "replay failed: " + std::to_string(mismatches) + " mismatched, " +
                           std::to_string(problems) + " problems";
    if (!revision.empty()) s->verification_text += " (git " + ShortRevision(revision) + ")";
    return;
  }
  s->verification = Verification::kVerified;
  s->verification_text = "verified (" + std::to_string(episodes) + " episodes" +
                         (revision.empty() ? std::string() : ", git " + ShortRevision(revision)) +
                         ")";
}

// A config value as a deviation names it: a string without its quotes,
// anything else as compact JSON.
std::string UnquotedJson(const nlohmann::json& v) {
  return v.is_string() ? v.get<std::string>() : v.dump();
}

void AssessProtocol(const RunData& run, const ReportOptions& options, RunSummary* s) {
  const nlohmann::json& config = run.config();
  // Exclusions: results that cannot be compared with anything.
  if (s->records.empty()) s->exclusions.push_back("no episodes recorded");
  if (run.planned_episodes < 0) {
    s->exclusions.push_back(
        "incomplete: run.json has no context.planned_episodes (the run never started)");
  } else if (s->episodes() < run.planned_episodes) {
    // The command that made it resumes it (run.json records it).
    std::vector<std::string> command;
    const nlohmann::json& line = run.context().contains("command_line")
                                     ? run.context()["command_line"]
                                     : nlohmann::json::array();
    if (line.is_array()) {
      for (const auto& word : line) {
        if (word.is_string()) command.push_back(word.get<std::string>());
      }
    }
    s->exclusions.push_back("incomplete: " + std::to_string(s->episodes()) + " of " +
                            std::to_string(run.planned_episodes) +
                            " planned episodes recorded; resume it first" +
                            (command.empty() ? std::string(" (the command that made it)")
                                             : ": " + common::ShellQuoted(command)));
  } else if (s->episodes() > run.planned_episodes) {
    s->warnings.push_back(std::to_string(s->episodes()) + " episodes recorded but " +
                          std::to_string(run.planned_episodes) + " planned");
  }
  const std::string catalog = config.value("catalog_version", "");
  if (!options.catalog_version.empty() && catalog != options.catalog_version) {
    s->exclusions.push_back("other catalog: the run used catalog version '" + catalog +
                            "', this catalog is '" + options.catalog_version + "'");
  }

  // Deviations from the standard protocol.
  const nlohmann::json selection = config.value("selection", nlohmann::json::object());
  const std::string split = selection.value("split", "");
  if (split != "both") s->deviations.push_back("split '" + split + "' (standard: both)");
  const std::string categories = selection.value("categories", "");
  if (!categories.empty()) {
    s->deviations.push_back("categories '" + categories + "' (standard: all)");
  }
  const std::string filter = selection.value("filter", "");
  if (!filter.empty()) s->deviations.push_back("filter '" + filter + "' (standard: none)");
  const nlohmann::json rounds = config.value("rounds", nlohmann::json());
  if (rounds != 1) s->deviations.push_back("rounds " + UnquotedJson(rounds) + " (standard: 1)");
  const nlohmann::json steps = config.value("episode_steps", nlohmann::json());
  if (steps != kStandardEpisodeSteps) {
    s->deviations.push_back("episode_steps " + UnquotedJson(steps) +
                            " (standard: " + std::to_string(kStandardEpisodeSteps) + ")");
  }
  const nlohmann::json cameras = config.value("cameras", nlohmann::json::object());
  const nlohmann::json main =
      cameras.is_object() ? cameras.value("main", nlohmann::json()) : nlohmann::json();
  const nlohmann::json wrist =
      cameras.is_object() ? cameras.value("wrist", nlohmann::json()) : nlohmann::json();
  const nlohmann::json main_standard = {kStandardMainCamera[0], kStandardMainCamera[1]};
  const nlohmann::json wrist_standard = {kStandardWristCamera[0], kStandardWristCamera[1]};
  if (main != main_standard) {
    s->deviations.push_back("main camera " + main.dump() + " (standard: " + main_standard.dump() +
                            ", width x height)");
  }
  if (wrist != wrist_standard) {
    s->deviations.push_back("wrist camera " + wrist.dump() +
                            " (standard: " + wrist_standard.dump() + ")");
  }
  if (!run.header.identity_changes.empty()) {
    s->deviations.push_back(
        "the policy changed during the run (" + std::to_string(run.header.identity_changes.size()) +
        " change(s) accepted with --allow-policy-change; run.json identity_changes)");
  }
  const std::string shard = config.value("shard", "0/1");
  if (shard != "0/1") s->deviations.push_back("shard " + shard + " (standard: 0/1; merge shards)");
  if (s->episodes() != kStandardEpisodes) {
    s->deviations.push_back(std::to_string(s->episodes()) +
                            " episodes (standard: " + std::to_string(kStandardEpisodes) +
                            ", every task of both splits once)");
  }
}

std::vector<std::string> CategoryOrder(const std::vector<EpisodeRecord>& records,
                                       const std::vector<std::string>& preferred) {
  std::set<std::string> present;
  std::vector<std::string> appearance;
  std::vector<const EpisodeRecord*> sorted;
  for (const auto& r : records) sorted.push_back(&r);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const auto* a, const auto* b) { return a->plan_index < b->plan_index; });
  for (const EpisodeRecord* r : sorted) {
    if (present.insert(r->category).second) appearance.push_back(r->category);
  }
  std::vector<std::string> order;
  for (const auto& c : preferred) {
    if (present.count(c)) order.push_back(c);
  }
  for (const auto& c : appearance) {
    if (std::find(order.begin(), order.end(), c) == order.end()) order.push_back(c);
  }
  return order;
}

}  // namespace

const char* VerificationName(Verification v) {
  switch (v) {
    case Verification::kVerified:
      return "verified";
    case Verification::kMismatch:
      return "mismatch";
    case Verification::kStale:
      return "stale";
    case Verification::kNotReplayed:
      return "not_replayed";
    case Verification::kLive:
      return "live";
  }
  return "?";
}

namespace {

// A digest cut to what tells runs apart: "sha256:0123abcd" of
// "sha256:0123abcd...", a long hex string to its first 8 digits.
std::string ShortDigest(const std::string& value) {
  const auto hex = [](const std::string& s) {
    return !s.empty() && s.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos;
  };
  const std::string prefix = "sha256:";
  if (value.rfind(prefix, 0) == 0 && value.size() > prefix.size() + 8 &&
      hex(value.substr(prefix.size()))) {
    return value.substr(0, prefix.size() + 8);
  }
  if (value.size() >= 32 && hex(value)) return value.substr(0, 8);
  return value;
}

}  // namespace

std::string Provenance::ShortText() const {
  // The metadata's own name of the policy leads; the other model details
  // follow with digests cut short (Text() has them whole).
  std::string text = name.empty() ? policy : name;
  std::vector<std::string> rest;
  for (const std::string& detail : model_details) {
    const size_t eq = detail.find('=');
    const std::string key = detail.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : detail.substr(eq + 1);
    if (key == "policy" && !value.empty()) {
      text = value;
    } else {
      rest.push_back(key + "=" + ShortDigest(value));
    }
  }
  if (!rest.empty()) text += " (" + common::Join(rest) + ")";
  const std::string mode = control_mode == "pd_joint_pos" ? "" : " [" + control_mode + "]";
  if (text.size() + mode.size() > kShortTextChars) {
    size_t cut = kShortTextChars - 3 - mode.size();
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // UTF-8
    text = text.substr(0, cut) + "...";
  }
  return text + mode;
}

std::string Provenance::Text() const {
  std::string text = name.empty() ? policy : name;
  std::string inner;
  if (!protocol.empty()) inner = protocol;
  for (const auto& d : details) inner += (inner.empty() ? "" : ", ") + d;
  if (!inner.empty()) text += " (" + inner + ")";
  if (control_mode != "pd_joint_pos") text += " [" + control_mode + "]";
  if (!adapter.empty()) text += "; adapter: " + adapter;
  return text;
}

int RunSummary::ActionWidth() const {
  for (const auto& r : records) {
    if (!r.mode_actions.empty()) return static_cast<int>(r.mode_actions[0].size());
  }
  return runs::kRecordActionSize;
}

int RunSummary::errors() const {
  int e = 0;
  for (const auto& [split, counts] : by_split) e += counts.errors;
  return e;
}

const Counts& RunSummary::Split(const std::string& split) const {
  static const Counts kEmpty;
  const auto it = by_split.find(split);
  return it == by_split.end() ? kEmpty : it->second;
}

std::map<std::string, std::map<std::string, std::map<int, TaskCell>>> RunSummary::Grid() const {
  std::map<std::string, std::map<std::string, std::map<int, TaskCell>>> grid;
  for (const auto& r : records) grid[r.split][r.category][r.index].episodes.push_back(&r);
  for (auto& [split, categories] : grid) {
    for (auto& [category, tasks] : categories) {
      for (auto& [index, cell] : tasks) {
        std::sort(cell.episodes.begin(), cell.episodes.end(),
                  [](const auto* a, const auto* b) { return a->episode < b->episode; });
      }
    }
  }
  return grid;
}

RunSummary Summarize(const RunData& run, const ReportOptions& options) {
  RunSummary s;
  s.dir = run.dir;
  s.name = run.name;
  s.config = run.config();
  s.context = run.context();
  s.label = s.config.value("label", "");
  if (s.label.empty()) s.label = run.name;
  s.planned_episodes = run.planned_episodes;
  s.records = run.records;
  s.warnings = run.problems;
  if (run.header.identity) s.identity_digest = run.header.identity->digest;
  s.identity_changes = static_cast<int>(run.header.identity_changes.size());
  s.earlier_attempts = run.earlier_attempts;
  s.provenance = MakeProvenance(run);
  s.categories = CategoryOrder(s.records, options.category_order);

  std::vector<double> latencies;
  double wall_s = 0;
  long long steps = 0;
  for (const EpisodeRecord& r : s.records) {
    s.by_split[r.split].Add(r);
    s.by_category[{r.split, r.category}].Add(r);
    s.by_cube_phrase[{r.split, r.cube_by_colour ? "colour" : "positional"}].Add(r);
    s.by_picture_phrase[{r.split, r.picture_literal ? "literal" : "knowledge"}].Add(r);
    const FailureMode mode = ClassifyEpisode(r);
    if (mode != FailureMode::kNone) ++s.failure_modes[r.split][mode];
    if (mode == FailureMode::kError) {
      ++s.error_reasons[r.split][r.reason.empty() ? std::string("unknown") : r.reason];
    }
    if (r.timing && r.timing->wall_s > 0) {
      wall_s += r.timing->wall_s;
      steps += r.metrics.has_diagnostics ? r.metrics.steps : static_cast<int>(r.actions.size());
    }
    for (const runs::QueryRecord& q : r.queries) latencies.push_back(q.latency_ms);
  }
  s.clamped = runs::CountClamped(s.records);
  s.has_fps = wall_s > 0;
  s.env_steps_per_s = s.has_fps ? steps / wall_s : 0;
  s.queries = static_cast<int>(latencies.size());
  s.has_latency = !latencies.empty();
  s.median_latency_ms = common::Median(std::move(latencies));

  AssessProtocol(run, options, &s);
  AssessVerification(run, options, &s);
  return s;
}

RunSummary LoadAndSummarize(const std::string& dir, const ReportOptions& options) {
  try {
    return Summarize(LoadRun(dir), options);
  } catch (const std::runtime_error& e) {
    RunSummary s;
    s.dir = dir;
    const std::string trimmed =
        dir.size() > 1 && dir.back() == '/' ? dir.substr(0, dir.size() - 1) : dir;
    s.name = trimmed.substr(trimmed.find_last_of('/') + 1);
    s.label = s.name;
    s.load_error = e.what();
    return s;
  }
}

}  // namespace wiser::reports
