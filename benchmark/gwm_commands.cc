// `wiser sweep` (the paper's GT-MPC planning-parameter grid) and
// `wiser bench gwm` (where a replan's time goes).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "benchmark/builtin_policies.h"
#include "benchmark/cli_flags.h"
#include "benchmark/commands.h"
#include "benchmark/evaluation.h"
#include "benchmark/task_flags.h"
#include "common/file_io.h"
#include "common/numeric.h"
#include "common/stopwatch.h"
#include "policies/gwm_mpc_policy.h"
#include "runs/counts.h"
#include "runs/run_folder.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/metrics.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

namespace fs = std::filesystem;

using common::Median;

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
  flags.AddString("policy", &policy, "gt-mpc, gwm-mpc or mpc-no-gwm");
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
  if (policy != "gt-mpc" && policy != "gwm-mpc" && policy != "mpc-no-gwm") {
    throw UsageError("--policy '" + policy + "' is invalid; valid: gt-mpc, gwm-mpc, mpc-no-gwm");
  }
  if (out.empty() && !dry_run) throw UsageError("--out DIR is required");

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
  const SweepPoint centre{"default", replan, builtin.mpc.horizon, builtin.mpc.keyframes};
  std::vector<SweepPoint> points = {centre};
  std::set<std::string> seen = {centre.Name()};
  const auto add = [&](SweepPoint p) {
    if (seen.insert(p.Name()).second) points.push_back(p);
  };
  if (factor_set.count("replan")) {
    for (int v : ParseIntList("replan-values", replan_values)) {
      SweepPoint p = centre;
      p.factor = "replan";
      p.replan = v;
      add(p);
    }
  }
  if (factor_set.count("horizon")) {
    for (int v : ParseIntList("horizon-values", horizon_values)) {
      SweepPoint p = centre;
      p.factor = "horizon";
      p.horizon = v;
      add(p);
    }
  }
  if (factor_set.count("keyframes")) {
    for (int v : ParseIntList("keyframe-values", keyframe_values)) {
      SweepPoint p = centre;
      p.factor = "keyframes";
      p.keyframes = v;
      add(p);
    }
  }
  for (const SweepPoint& p : points) {
    if (p.replan > scenes::kEpisodeSteps) {
      throw UsageError("sweep: replan " + std::to_string(p.replan) + " is invalid; valid: 1.." +
                       std::to_string(scenes::kEpisodeSteps));
    }
    policies::MpcOptions o = builtin.mpc;
    o.replan_steps = p.replan;
    o.horizon = p.horizon;
    o.keyframes = p.keyframes;
    try {
      o.Validate();
    } catch (const std::invalid_argument& e) {
      throw UsageError("sweep: configuration " + p.Name() + ": " + e.what());
    }
  }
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
  const auto libraries = std::make_shared<policies::DemoLibraryCache>(catalog, tasks.picture_cache);
  int errors = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const SweepPoint& p = points[i];
    BuiltinPolicyFlags b = builtin;
    b.mpc.replan_steps = p.replan;
    b.mpc.horizon = p.horizon;
    b.mpc.keyframes = p.keyframes;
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
    errors += r.errors;
    if (r.stopped) {
      std::fprintf(stderr, "sweep: stopped at %s: %s\n", p.Name().c_str(), r.stop_reason.c_str());
      return 1;
    }
  }

  nlohmann::json rows = nlohmann::json::array();
  std::printf("\nwiser sweep  %s (%s)  %zu configurations in %s\n", policy.c_str(),
              builtin.backend.c_str(), points.size(), out.c_str());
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
                                  {"backend", builtin.backend},
                                  {"rows", rows}};
  common::WriteFileAtomically((fs::path(out) / "sweep.json").string(), summary.dump(2) + "\n");
  return errors == 0 ? 0 : 1;
}

int BenchGwm(const std::vector<std::string>& args) {
  TaskFlags tasks;
  BuiltinPolicyFlags builtin;
  std::string policy = "gwm-mpc", task_text;
  int repeats = 5;
  FlagParser flags("bench gwm",
                   "Where a GWM-MPC replan's time goes on this machine (one thread): proposal\n"
                   "(KNN and candidate assembly), clip rendering, scoring and selection, per\n"
                   "replan, and the rollout speed (env steps/s of whole episodes: observation\n"
                   "rendering, planning, physics). Medians over --repeats episodes of one task,\n"
                   "first with every keyframe rendered afresh (no render cache), then with the\n"
                   "policy's render cache warm (episodes after the first).");
  flags.AddString("catalog", &tasks.catalog, "task catalog JSON (empty: the bundled one)");
  flags.AddString("picture-cache", &tasks.picture_cache, "folder for generated pictures");
  flags.AddString("policy", &policy, "gwm-mpc, mpc-no-gwm or gt-mpc");
  flags.AddString("task", &task_text, "task id split/category/index (default: test/<first>/4)");
  flags.AddInt("repeats", &repeats, "episodes per measurement", 1, 100);
  builtin.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (policy != "gt-mpc" && policy != "gwm-mpc" && policy != "mpc-no-gwm") {
    throw UsageError("--policy '" + policy + "' is invalid; valid: gwm-mpc, mpc-no-gwm, gt-mpc");
  }
  const tasks::Catalog catalog = tasks.Load();
  tasks::TaskId id;
  try {
    id = task_text.empty() ? tasks::TaskId{tasks::Split::kTest, catalog.CategoryNames().at(0), 4}
                           : tasks::TaskId::Parse(task_text);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--task: ") + e.what());
  }
  const tasks::Task& task = catalog.Find(id);
  const tasks::Scene& scene = catalog.Find(id.split, id.category);
  const auto world = scenes::World::Build(tasks::DescribeScene(scene, tasks.picture_cache));
  scenes::Simulation sim(world);
  scenes::Renderer renderer(world->visuals());
  const scenes::CameraSpec main = world->main_camera();
  const Eigen::Isometry3d X_WMain = world->X_WMainCamera();

  const auto libraries = std::make_shared<policies::DemoLibraryCache>(catalog, tasks.picture_cache);
  // Per replan (in episode order) of every measured episode.
  struct Measured {
    std::vector<double> proposal, render, score, select, overhead, fps;
    std::map<int, std::vector<double>> overhead_by_step;
    int successes = 0, episodes = 0;
  };
  const auto make_planner = [&](int cache_frames) {
    BuiltinPolicyFlags b = builtin;
    b.mpc.render_cache_frames = cache_frames;
    std::unique_ptr<policies::Policy> made =
        b.Factory(policy, catalog, tasks.picture_cache, libraries)();
    made->Start();
    return std::unique_ptr<policies::GwmMpcPolicy>(
        dynamic_cast<policies::GwmMpcPolicy*>(made.release()));
  };
  // One episode of `planner` from the reset pose, as the runner runs it.
  const auto episode = [&](policies::GwmMpcPolicy& planner, int round, Measured* m) {
    sim.Reset(scenes::JointVector(scenes::kResetJoints));
    policies::EpisodeContext context;
    context.task = &task;
    context.seed = tasks::MixSeed(0, id.ToString(), round);
    context.sim = &sim;
    context.world = world;
    planner.BeginEpisode(context);  // records the library on its first call
    tasks::EpisodeMetricsAccumulator metrics(id.cube_slot(), id.picture_slot());
    const common::Stopwatch t_episode;
    scenes::ImageRgb8 first;
    std::vector<std::vector<double>> pending;
    Measured e;
    for (int step = 0; step < scenes::kEpisodeSteps; ++step) {
      if (pending.empty()) {
        policies::Observation obs;
        obs.step = step;
        obs.episode = &context;
        obs.main_rgb = renderer.Render(main, X_WMain, sim.VisualPoses(), {}).rgb;
        if (step == 0) first = obs.main_rgb;
        obs.first_rgb = first;
        obs.joint_positions = sim.Robot().q;
        const policies::MpcPlan plan = planner.Plan(obs);
        const double overhead = plan.proposal_ms + plan.render_ms + plan.select_ms;
        e.proposal.push_back(plan.proposal_ms);
        e.render.push_back(plan.render_ms);
        e.score.push_back(plan.score_ms);
        e.select.push_back(plan.select_ms);
        e.overhead.push_back(overhead);
        e.overhead_by_step[step].push_back(overhead);
        const size_t n = std::min<size_t>(planner.options().replan_steps, plan.actions.size());
        pending.assign(plan.actions.rbegin() + (plan.actions.size() - n), plan.actions.rend());
      }
      sim.Step(pending.back());
      pending.pop_back();
      metrics.Add(tasks::MetricInputFrom(sim));
    }
    const double wall_ms = t_episode.milliseconds();
    if (m == nullptr) return;
    const auto append = [](std::vector<double>& to, const std::vector<double>& from) {
      to.insert(to.end(), from.begin(), from.end());
    };
    append(m->proposal, e.proposal);
    append(m->render, e.render);
    append(m->score, e.score);
    append(m->select, e.select);
    append(m->overhead, e.overhead);
    for (const auto& [step, v] : e.overhead_by_step) append(m->overhead_by_step[step], v);
    m->fps.push_back(scenes::kEpisodeSteps / (wall_ms * 1e-3));
    m->successes += metrics.result().success;
    ++m->episodes;
  };

  std::fprintf(stderr, "bench gwm: %s, backend %s, task %s; recording the library...\n",
               policy.c_str(), builtin.backend.c_str(), id.ToString().c_str());
  const common::Stopwatch t_library;
  {
    auto warmup = make_planner(0);
    episode(*warmup, 0, nullptr);  // records the library; warms the renderer
  }
  const double library_s = t_library.seconds();
  // off: every keyframe rendered afresh; cold: a fresh policy (empty cache)
  // per episode; warm: one policy whose cache already holds the episode's
  // keyframes.
  Measured off, cold, warm;
  {
    auto planner = make_planner(0);
    for (int r = 0; r < repeats; ++r) episode(*planner, r, &off);
  }
  for (int r = 0; r < repeats; ++r) {
    auto planner = make_planner(builtin.mpc.render_cache_frames);
    episode(*planner, r, &cold);
  }
  {
    auto planner = make_planner(builtin.mpc.render_cache_frames);
    episode(*planner, 0, nullptr);
    for (int r = 0; r < repeats; ++r) episode(*planner, r, &warm);
  }
  const std::vector<std::pair<const char*, const Measured*>> rows = {
      {"off", &off}, {"cold", &cold}, {"warm", &warm}};
  std::printf("wiser bench gwm  %s (%s), task %s, %d episodes per row, one thread\n",
              policy.c_str(), builtin.backend.c_str(), id.ToString().c_str(), repeats);
  std::printf(
      "| render cache | proposal ms | render ms | score ms | select ms | overhead ms "
      "(no scorer) | rollout env steps/s | success |\n");
  std::printf(
      "|--------------|-------------|-----------|----------|-----------|"
      "-------------------------|---------------------|---------|\n");
  for (const auto& [name, m] : rows) {
    std::printf("| %-12s | %11.2f | %9.2f | %8.2f | %9.3f | %23.2f | %19.1f | %3d/%-3d |\n", name,
                Median(m->proposal), Median(m->render), Median(m->score), Median(m->select),
                Median(m->overhead), Median(m->fps), m->successes, m->episodes);
  }
  std::printf("\noverhead ms (no scorer) by replan step, median over the episodes:\n");
  std::printf("| render cache |");
  for (const auto& [step, v] : off.overhead_by_step) std::printf(" step %3d |", step);
  std::printf("\n|--------------|");
  for (size_t i = 0; i < off.overhead_by_step.size(); ++i) std::printf("----------|");
  std::printf("\n");
  for (const auto& [name, m] : rows) {
    std::printf("| %-12s |", name);
    for (const auto& [step, v] : off.overhead_by_step) {
      const auto it = m->overhead_by_step.find(step);
      std::printf(" %8.2f |", it == m->overhead_by_step.end() ? 0.0 : Median(it->second));
    }
    std::printf("\n");
  }
  std::printf(
      "(overhead = proposal + clip rendering + selection per replan; off: every keyframe "
      "rendered afresh; cold: empty render cache at the episode start; warm: cache filled by an "
      "earlier episode. Recording the library and the first episode: %.1f s)\n",
      library_s);
  return 0;
}

}  // namespace wiser::benchmark
