// `wiser bench gwm`: where a GWM-MPC replan's time goes (proposal, clip
// rendering, scoring, selection) and the rollout speed.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>

#include "benchmark/cli/builtin_policy_flags.h"
#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/task_flags.h"
#include "common/numeric.h"
#include "common/stopwatch.h"
#include "policies/builtin/gwm_mpc_policy.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/rollout.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {

using common::Median;

namespace {

// Per replan (in episode order) of every measured episode.
struct Measured {
  std::vector<double> proposal, render, score, select, overhead, fps;
  std::map<int, std::vector<double>> overhead_by_step;
  int successes = 0, episodes = 0;
};

// The planner as a rollout's action source, as the runner queries it (main
// camera and first frame only), keeping the planner's timing of each replan.
class TimedPlanner : public tasks::ActionSource {
 public:
  TimedPlanner(policies::GwmMpcPolicy& planner, const policies::EpisodeContext& context,
               scenes::Renderer& renderer, const scenes::World& world, Measured* measured)
      : planner_(planner),
        context_(context),
        renderer_(renderer),
        main_(world.main_camera()),
        X_WMain_(world.X_WMainCamera()),
        e_(*measured) {}

  void Begin(const scenes::JointVector&, const scenes::Simulation&) override {
    planner_.BeginEpisode(context_);  // records the library on its first call
    episode_time_.Restart();
  }

  std::vector<std::vector<double>> Next(int step, int max_rows,
                                        const scenes::Simulation& sim) override {
    policies::Observation obs;
    obs.step = step;
    obs.episode = &context_;
    obs.main_rgb = renderer_.Render(main_, X_WMain_, sim.VisualPoses(), {}).rgb;
    if (step == 0) first_ = obs.main_rgb;
    obs.first_rgb = first_;
    obs.joint_positions = sim.Robot().q;
    policies::MpcPlan plan = planner_.Plan(obs);
    const double overhead = plan.proposal_ms + plan.render_ms + plan.select_ms;
    e_.proposal.push_back(plan.proposal_ms);
    e_.render.push_back(plan.render_ms);
    e_.score.push_back(plan.score_ms);
    e_.select.push_back(plan.select_ms);
    e_.overhead.push_back(overhead);
    e_.overhead_by_step[step].push_back(overhead);
    // Rows past the episode's end would never be executed.
    const size_t n = std::min({static_cast<size_t>(planner_.options().replan_steps),
                               plan.actions.size(), static_cast<size_t>(max_rows)});
    plan.actions.resize(n);
    return std::move(plan.actions);
  }

  // Milliseconds since Begin().
  double episode_ms() const { return episode_time_.milliseconds(); }

 private:
  policies::GwmMpcPolicy& planner_;
  const policies::EpisodeContext& context_;
  scenes::Renderer& renderer_;
  const scenes::CameraSpec main_;
  const Eigen::Isometry3d X_WMain_;
  Measured& e_;
  scenes::ImageRgb8 first_;
  common::Stopwatch episode_time_;
};

}  // namespace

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
  flags.AddChoice("policy", &policy, "the planner to time", PlannerNames());
  flags.AddString("task", &task_text, "task id split/category/index (default: test/<first>/4)");
  flags.AddInt("repeats", &repeats, "episodes per measurement", 1, 100);
  builtin.Register(flags);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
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
  tasks::WorldOptions world_options;
  world_options.picture_cache = tasks.picture_cache;
  const auto world = tasks::BuildWorld(scene, world_options);
  scenes::Simulation sim(world);
  scenes::Renderer renderer(world->visuals());

  const auto libraries = std::make_shared<policies::DemoLibraryCache>(
      catalog, tasks.picture_cache, builtin.options.physics_version);
  const auto make_planner = [&](int cache_frames) {
    BuiltinPolicyFlags b = builtin;
    b.options.mpc.render_cache_frames = cache_frames;
    std::unique_ptr<policies::Policy> made =
        b.Factory(policy, catalog, tasks.picture_cache, libraries)();
    made->Start();
    return std::unique_ptr<policies::GwmMpcPolicy>(
        dynamic_cast<policies::GwmMpcPolicy*>(made.release()));
  };
  // One episode of `planner` from the reset pose, as the runner runs it.
  const auto episode = [&](policies::GwmMpcPolicy& planner, int round, Measured* m) {
    policies::EpisodeContext context;
    context.task = &task;
    context.seed = tasks::MixSeed(0, id.ToString(), round);
    context.sim = &sim;
    context.world = world;
    Measured e;
    TimedPlanner timed(planner, context, renderer, *world, &e);
    tasks::Rollout rollout(sim, id.cube_slot(), id.picture_slot());
    rollout.Run(scenes::JointVector(scenes::kResetJoints), scenes::kEpisodeSteps, timed);
    const double wall_ms = timed.episode_ms();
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
    m->successes += rollout.metrics().success;
    ++m->episodes;
  };

  std::fprintf(stderr, "bench gwm: %s, backend %s, task %s; recording the library...\n",
               policy.c_str(), builtin.options.backend.c_str(), id.ToString().c_str());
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
    auto planner = make_planner(builtin.options.mpc.render_cache_frames);
    episode(*planner, r, &cold);
  }
  {
    auto planner = make_planner(builtin.options.mpc.render_cache_frames);
    episode(*planner, 0, nullptr);
    for (int r = 0; r < repeats; ++r) episode(*planner, r, &warm);
  }
  const std::vector<std::pair<const char*, const Measured*>> rows = {
      {"off", &off}, {"cold", &cold}, {"warm", &warm}};
  std::printf("wiser bench gwm  %s (%s), task %s, %d episodes per row, one thread\n",
              policy.c_str(), builtin.options.backend.c_str(), id.ToString().c_str(), repeats);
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
