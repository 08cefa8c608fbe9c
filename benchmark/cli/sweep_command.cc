// `wiser sweep`: the paper's GT-MPC planning-parameter grid (replan, horizon,
// keyframes), one run folder per configuration.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "benchmark/cli/builtin_policy_flags.h"
#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/run_tables.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/evaluation.h"
#include "common/file_io.h"
#include "policies/builtin/gwm_mpc_policy.h"
#include "runs/counts.h"
#include "runs/run_folder.h"

namespace wiser::benchmark {

namespace {

namespace fs = std::filesystem;

// "10,15,20" -> {10, 15, 20}; throws UsageError naming the flag.
std::vector<int> ParseIntList(const std::string& flag, const std::string& text) {
  std::vector<int> values;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || v < 1) {
      throw UsageError("--" + flag + ": '" + item + "' in '" + text +
                       "' is not a positive integer; valid: a comma-separated list, e.g. 10,20");
    }
    values.push_back(v);
  }
  if (values.empty()) throw UsageError("--" + flag + ": give at least one value");
  return values;
}

struct SweepPoint {
  std::string factor;  // "default", "replan", "horizon", "keyframes"
  int replan = 20, horizon = 60, keyframes = 6;
  std::string Name() const {
    return "replan" + std::to_string(replan) + "_horizon" + std::to_string(horizon) + "_keyframes" +
           std::to_string(keyframes);
  }
};

// The text of --replan-values, --horizon-values and --keyframe-values.
struct GridValues {
  std::string replan, horizon, keyframes;
};

// The centre (replan `replan`, the planner's horizon and keyframes) and, for
// each factor of `factors`, its values with the others at the centre; each
// configuration once. Throws UsageError for an unknown factor, a bad value
// list or a configuration the planner refuses.
std::vector<SweepPoint> GridPoints(const std::string& factors, int replan,
                                   const policies::MpcOptions& mpc, const GridValues& values) {
  std::set<std::string> factor_set;
  {
    std::stringstream list(factors);
    std::string item;
    while (std::getline(list, item, ',')) {
      if (item != "replan" && item != "horizon" && item != "keyframes") {
        throw UsageError("--factors: '" + item + "' is invalid; valid: replan, horizon, keyframes");
      }
      factor_set.insert(item);
    }
  }
  const SweepPoint centre{"default", replan, mpc.horizon, mpc.keyframes};
  std::vector<SweepPoint> points = {centre};
  std::set<std::string> seen = {centre.Name()};
  const auto add = [&](SweepPoint p) {
    if (seen.insert(p.Name()).second) points.push_back(p);
  };
  // Each factor's values, the others at the centre.
  const struct {
    const char* factor;
    const char* flag;
    const std::string& values;
    int SweepPoint::*field;
  } kFactors[] = {{"replan", "replan-values", values.replan, &SweepPoint::replan},
                  {"horizon", "horizon-values", values.horizon, &SweepPoint::horizon},
                  {"keyframes", "keyframe-values", values.keyframes, &SweepPoint::keyframes}};
  for (const auto& f : kFactors) {
    if (!factor_set.count(f.factor)) continue;
    for (const int v : ParseIntList(f.flag, f.values)) {
      SweepPoint p = centre;
      p.factor = f.factor;
      p.*(f.field) = v;
      add(p);
    }
  }
  for (const SweepPoint& p : points) {
    if (p.replan > scenes::kEpisodeSteps) {
      throw UsageError("sweep: replan " + std::to_string(p.replan) + " is invalid; valid: 1.." +
                       std::to_string(scenes::kEpisodeSteps));
    }
    policies::MpcOptions o = mpc;
    o.replan_steps = p.replan;
    o.horizon = p.horizon;
    o.keyframes = p.keyframes;
    try {
      o.Validate();
    } catch (const std::invalid_argument& e) {
      throw UsageError("sweep: configuration " + p.Name() + ": " + e.what());
    }
  }
  return points;
}

// Prints the table of train / test Grasp, Reach and Success per
// configuration (each read from its run folder under `out`) and writes
// OUT/sweep.json.
void PrintAndWriteSweep(const std::string& out, const std::string& policy,
                        const std::string& backend, const std::vector<SweepPoint>& points) {
  nlohmann::json rows = nlohmann::json::array();
  std::printf("\nwiser sweep  %s (%s)  %zu configurations in %s\n", policy.c_str(), backend.c_str(),
              points.size(), out.c_str());
  std::printf(
      "| factor    | replan | horizon | keyframes | train n | grasp | reach | success | test n | "
      "grasp | reach | success |\n");
  std::printf(
      "|-----------|--------|---------|-----------|---------|-------|-------|---------|--------|"
      "-------|-------|---------|\n");
  for (const SweepPoint& p : points) {
    const runs::RunFolder run = runs::ReadRunFolder((fs::path(out) / p.Name()).string());
    std::map<std::string, runs::Counts> by_split = runs::CountBySplit(run.records);
    nlohmann::json row = {{"factor", p.factor},
                          {"replan_steps", p.replan},
                          {"horizon", p.horizon},
                          {"keyframes", p.keyframes},
                          {"run_dir", p.Name()}};
    char text[256];
    std::snprintf(text, sizeof text, "| %6d | %7d | %9d ", p.replan, p.horizon, p.keyframes);
    std::string line = "| " + p.factor;
    line.resize(12, ' ');
    line += text;
    for (const char* split : {"train", "test"}) {
      const runs::Counts& t = by_split[split];
      std::snprintf(text, sizeof text, "| %*d | %5.3f | %5.3f | %7.3f ",
                    std::string(split) == "train" ? 7 : 6, t.n, t.Grasp().rate, t.Reach().rate,
                    t.Success().rate);
      line += text;
      row[split] = {{"n", t.n},
                    {"grasp", t.Grasp().rate},
                    {"reach", t.Reach().rate},
                    {"success", t.Success().rate},
                    {"errors", t.errors}};
    }
    std::printf("%s|\n", line.c_str());
    rows.push_back(row);
  }
  const nlohmann::json summary = {{"schema_version", 1},
                                  {"kind", "wiser-sweep"},
                                  {"policy", policy},
                                  {"backend", backend},
                                  {"rows", rows}};
  common::WriteFileAtomically((fs::path(out) / "sweep.json").string(), summary.dump(2) + "\n");
}

}  // namespace

int SweepCommand(const std::vector<std::string>& args) {
  TaskFlags tasks;
  BuiltinPolicyFlags builtin;
  std::string policy = "gt-mpc", out, factors = "replan,horizon,keyframes";
  std::string replan_values = "10,15,20,25,30", horizon_values = "30,45,60,65,75,90",
              keyframe_values = "2,4,6,8,10";
  int replan = 20, jobs = 1, seed = 0, rounds = 1;
  bool dry_run = false, frames = false;
  FlagParser flags("sweep",
                   "The paper's one-factor-at-a-time grid of planning parameters around the\n"
                   "defaults (replan 20, horizon 60, keyframes 6): each factor's values with the\n"
                   "others at their defaults, one run folder per configuration under --out\n"
                   "(OUT/replanR_horizonH_keyframesK; re-running resumes every folder), then the\n"
                   "table of train / test Grasp, Reach and Success per configuration (stdout)\n"
                   "and OUT/sweep.json.");
  tasks.Register(flags, "both");
  flags.AddChoice("policy", &policy, "the planner to sweep", PlannerNames());
  builtin.Register(flags);
  flags.AddInt("replan-steps", &replan, "replan interval at the centre of the grid", 1,
               scenes::kEpisodeSteps);
  flags.AddString("factors", &factors, "factors to vary: replan, horizon, keyframes");
  flags.AddString("replan-values", &replan_values, "replan intervals of the grid");
  flags.AddString("horizon-values", &horizon_values, "horizons of the grid");
  flags.AddString("keyframe-values", &keyframe_values, "keyframe counts of the grid");
  flags.AddString("out", &out, "folder of the run folders (required)");
  flags.AddInt("jobs", &jobs, "parallel workers per run", 1, 64);
  flags.AddInt("seed", &seed, "run seed", 0, 1 << 30);
  flags.AddInt("rounds", &rounds, "episodes per task", 1, 1000);
  flags.AddBool("frames", &frames, "write first and last frames of every episode");
  flags.AddBool("dry-run", &dry_run, "list the configurations and exit");
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (out.empty() && !dry_run) throw UsageError("--out DIR is required");

  const std::vector<SweepPoint> points = GridPoints(
      factors, replan, builtin.options.mpc, {replan_values, horizon_values, keyframe_values});
  if (dry_run) {
    for (const SweepPoint& p : points) {
      std::printf("%-9s %s\n", p.factor.c_str(), p.Name().c_str());
    }
    return 0;
  }

  const tasks::Catalog catalog = tasks.Load();
  std::vector<std::string> command_line = {"wiser", "sweep"};
  command_line.insert(command_line.end(), args.begin(), args.end());
  // Every configuration plans over the same libraries: record each once.
  const auto libraries = std::make_shared<policies::DemoLibraryCache>(
      catalog, tasks.picture_cache, builtin.options.physics_version);
  int errors = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const SweepPoint& p = points[i];
    BuiltinPolicyFlags b = builtin;
    b.options.mpc.replan_steps = p.replan;
    b.options.mpc.horizon = p.horizon;
    b.options.mpc.keyframes = p.keyframes;
    EvaluationConfig c;
    c.policy = policy;
    c.label = b.DefaultLabel(policy);
    c.selection = tasks.Selection();
    c.split_text = tasks.split;
    c.categories_text = tasks.categories;
    c.filter_text = tasks.filter;
    c.rounds = rounds;
    c.seed = static_cast<std::uint64_t>(seed);
    c.replan_steps = p.replan;
    c.jobs = jobs;
    c.frames = frames;
    c.picture_cache = tasks.picture_cache;
    c.run_dir = (fs::path(out) / p.Name()).string();
    c.command = "sweep";
    c.command_line = command_line;
    try {
      tasks::SelectTasks(catalog, c.selection);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    std::fprintf(stderr, "sweep: configuration %zu/%zu: %s (%s)\n", i + 1, points.size(),
                 p.Name().c_str(), c.label.c_str());
    const EvaluationResult r =
        RunEvaluation(catalog, c, b.Factory(policy, catalog, c.picture_cache, libraries));
    PrintEvaluationSummary(c, r);
    errors += r.ExitCode() != 0;
    if (r.stopped) {
      std::fprintf(stderr, "sweep: stopped at %s: %s\n", p.Name().c_str(), r.stop_reason.c_str());
      return 1;
    }
  }

  PrintAndWriteSweep(out, policy, builtin.options.backend, points);
  return errors == 0 ? 0 : 1;
}

}  // namespace wiser::benchmark
