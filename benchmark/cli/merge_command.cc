// `wiser merge`: join shard run folders (wiser eval --shard i/n) into one run.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/run_tables.h"
#include "benchmark/evaluation.h"
#include "common/text.h"
#include "runs/json_fields.h"
#include "runs/run_folder.h"

namespace wiser::benchmark {

namespace fs = std::filesystem;

int MergeCommand(const std::vector<std::string>& args) {
  std::string out, deprecated_out;
  FlagParser flags("merge", "Join shard run folders (wiser eval --shard i/n) into one run.",
                   "--run-dir DIR SHARD_DIR... [flags]");
  flags.AddString("run-dir", &out, "the merged run folder to create (must not exist)");
  flags.AddString("out", &deprecated_out,
                  "deprecated: the former name of --run-dir, still accepted");
  std::vector<std::string> shards;
  if (!flags.ParseWithPositionals(args, &shards)) return 0;
  std::string flag = "--run-dir";
  if (!deprecated_out.empty()) {
    if (!out.empty()) throw UsageError("--out is the former name of --run-dir; give one of them");
    std::fprintf(stderr, "wiser merge: --out is deprecated; use --run-dir\n");
    out = deprecated_out;
    flag = "--out";
  }
  if (out.empty()) throw UsageError("--run-dir DIR is required");
  if (shards.empty()) throw UsageError("give the shard folders to join");
  if (fs::exists(out)) throw UsageError(flag + " '" + out + "' exists; give a new folder");

  std::vector<runs::RunFolder> shard_runs;
  for (const auto& dir : shards) shard_runs.push_back(runs::ReadRunFolder(dir));
  const runs::RunFolder& first = shard_runs[0];
  const auto unsharded = [](runs::RunConfig config) {
    config.shard.clear();
    return config.ToJson();
  };
  std::map<int, std::string> seen;
  int count = -1;
  for (const runs::RunFolder& r : shard_runs) {
    const Shard shard = ParseShard(r.header.config.shard);
    const auto diffs =
        runs::JsonDifferences(unsharded(r.header.config), unsharded(first.header.config), "config");
    if (!diffs.empty()) {
      std::string text;
      for (const auto& d : diffs) text += "\n  " + d;
      throw std::runtime_error("merge: '" + r.dir + "' has a different config from '" + first.dir +
                               "':" + text);
    }
    if (count >= 0 && shard.count != count) {
      throw std::runtime_error("merge: '" + r.dir + "' is shard " + shard.ToString() + " but '" +
                               first.dir + "' is one of " + std::to_string(count));
    }
    count = shard.count;
    if (!seen.emplace(shard.index, r.dir).second) {
      throw std::runtime_error("merge: shard " + shard.ToString() + " given twice: '" +
                               seen[shard.index] + "' and '" + r.dir + "'");
    }
    // The same policy made every shard.
    if (r.header.identity && first.header.identity &&
        r.header.identity->digest != first.header.identity->digest) {
      const auto differences = runs::JsonDifferences(first.header.identity->Content(),
                                                     r.header.identity->Content(), "identity");
      throw std::runtime_error("merge: '" + r.dir + "' was made by another policy than '" +
                               first.dir + "' ('" + first.dir + "' vs '" + r.dir + "'):\n  " +
                               common::Join(differences, "\n  "));
    }
    // And in one control mode (a flag-declared mode is not in the identity).
    if (r.header.ControlMode() != first.header.ControlMode()) {
      throw std::runtime_error("merge: '" + r.dir + "' acts in control mode " +
                               r.header.ControlMode() + " but '" + first.dir + "' in " +
                               first.header.ControlMode());
    }
    const int planned = r.header.context.planned_episodes;
    if (planned >= 0 && static_cast<int>(r.records.size()) != planned) {
      throw std::runtime_error(
          "merge: shard '" + r.dir + "' is incomplete: " + std::to_string(r.records.size()) +
          " of " + std::to_string(planned) + " episodes; resume it (same command) first");
    }
  }
  std::string missing;
  for (int i = 0; i < count; ++i) {
    if (!seen.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  }
  if (!missing.empty()) {
    throw std::runtime_error("merge: shards " + missing + " of " + std::to_string(count) +
                             " are missing");
  }
  // Every record, earlier attempts included, in plan order.
  std::vector<runs::EpisodeRecord> finals, all;
  for (const runs::RunFolder& r : shard_runs) {
    finals.insert(finals.end(), r.records.begin(), r.records.end());
    all.insert(all.end(), r.records.begin(), r.records.end());
    all.insert(all.end(), r.earlier_attempts.begin(), r.earlier_attempts.end());
  }
  std::sort(all.begin(), all.end(), [](const runs::EpisodeRecord& a, const runs::EpisodeRecord& b) {
    return std::make_pair(a.plan_index, a.attempt) < std::make_pair(b.plan_index, b.attempt);
  });
  std::sort(finals.begin(), finals.end(),
            [](const auto& a, const auto& b) { return a.plan_index < b.plan_index; });
  runs::RunHeader header = first.header;
  header.config.shard = Shard{}.ToString();
  header.context.planned_episodes = static_cast<int>(finals.size());
  nlohmann::json from = nlohmann::json::array();
  for (const runs::RunFolder& r : shard_runs) {
    from.push_back(
        {{"dir", r.dir}, {"shard", r.header.config.shard}, {"context", r.header.context.ToJson()}});
  }
  header.context.merged_from = from;
  runs::WriteRunFolder(out, header, all);
  PrintRunSummary("wiser merge  " + std::to_string(shard_runs.size()) + " shards -> " + out,
                  finals);
  return 0;
}

}  // namespace wiser::benchmark
