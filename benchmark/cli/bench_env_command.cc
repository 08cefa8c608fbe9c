// `wiser bench env`: steps per second of the Python environment (python/,
// docs/python.md) beside the C++ episode runner in the same run, and the
// Python overhead per step.
//
// The C++ half runs the episode runner with a policy that holds the arm (a
// query, and so a rendered observation, at every step, as the environment
// renders one per step; and at the benchmark's 20 steps). The Python half is
// `python3 -m wiser.bench` (python/wiser/bench.py), run with /usr/bin/python3 and
// PYTHONPATH=<build>/python;
// it times the environment from Python and the same steps from C++ alone
// (Environment::Step in a C++ loop), so the overhead is what Python adds.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/episode_runner.h"
#include "common/numeric.h"

namespace wiser::benchmark {
namespace {

// Holds the arm where it is, gripper open: a chunk of 20 rows, so the
// runner's replan_steps alone decides how often it queries (and renders).
class HoldPolicy : public policies::Policy {
 public:
  policies::PolicyInfo Start() override {
    policies::PolicyInfo info;
    info.name = "hold";
    info.protocol = "builtin";
    return info;
  }
  void BeginEpisode(const policies::EpisodeContext&) override {}
  policies::ActionChunk Infer(const policies::Observation& o) override {
    std::vector<double> row(o.joint_positions.begin(), o.joint_positions.begin() + 7);
    row.push_back(1.0);
    return {std::vector<std::vector<double>>(20, row), 0, nlohmann::json::object()};
  }
};

// Steps per second of `repeats` episodes of the runner (median).
double RunnerRate(const tasks::Catalog& catalog, const tasks::Task& task, int replan_steps,
                  int repeats, const std::string& picture_cache) {
  RunnerOptions options;
  options.replan_steps = replan_steps;
  options.picture_cache = picture_cache;
  EpisodeRunner runner(catalog, options);
  HoldPolicy policy;
  const policies::PolicyInfo info = policy.Start();
  EpisodeJob job;
  job.task = &task;
  runner.Run(policy, info, job);  // warm-up: the scene, its pictures
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r)
    rates.push_back(runner.Run(policy, info, job).timing->env_steps_per_s);
  return common::Median(rates);
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace

int BenchEnv(const std::vector<std::string>& args) {
  std::string task_id = "test/animal/4";
  int repeats = 9;
  int steps = 120;
  TaskFlags task_flags;
  FlagParser flags("bench env",
                   "Steps per second of the Python environment (wiser.make_env, docs/python.md):\n"
                   "one env without rendering (obs state) and with rendering (main and wrist\n"
                   "images, state), VectorEnv(2), the same steps from C++ alone, and the C++\n"
                   "episode runner in the same run; the Python overhead per step. Medians of\n"
                   "--repeats. Needs the module built (build/python) and /usr/bin/python3.");
  flags.AddString("task", &task_id, "task id");
  flags.AddInt("repeats", &repeats, "repeats (medians are printed)", 1, 100);
  flags.AddInt("steps", &steps, "steps per repeat", 10, 100000);
  flags.AddString("picture-cache", &task_flags.picture_cache, "folder for generated pictures");
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const tasks::Catalog catalog = task_flags.Load();
  const tasks::Task& task = catalog.Find(tasks::TaskId::Parse(task_id));
  const double runner_every_step = RunnerRate(catalog, task, 1, repeats, task_flags.picture_cache);
  const double runner_default = RunnerRate(catalog, task, 20, repeats, task_flags.picture_cache);

  const std::filesystem::path exe = std::filesystem::canonical("/proc/self/exe");
  const std::string python_dir = (exe.parent_path() / "python").string();
  if (!std::filesystem::exists(python_dir + "/wiser/__init__.py")) {
    throw std::runtime_error("bench env: no Python module in " + python_dir +
                             "; build it (pybind11-dev, target _wiser)");
  }
  const std::string command = "PYTHONPATH=" + Quoted(python_dir) +
                              " PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 -m wiser.bench --task " +
                              Quoted(task_id) + " --steps " + std::to_string(steps) +
                              " --repeats " + std::to_string(repeats);
  std::string output;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("bench env: cannot run " + command);
  char buffer[4096];
  while (const size_t n = fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = pclose(pipe);
  if (status != 0) {
    throw std::runtime_error("bench env: " + command + " failed (status " + std::to_string(status) +
                             "); its output: " + output);
  }
  const nlohmann::json py = nlohmann::json::parse(output);
  const auto rate = [&](const char* key, int envs) {
    return envs * steps / common::Median(py.at(key).get<std::vector<double>>());
  };
  std::printf(
      "wiser bench env: %s, %d steps x %d repeats (medians); other processes share the "
      "CPUs\n\n",
      task_id.c_str(), steps, repeats);
  std::printf("%-44s %12s\n", "", "steps/s");
  const double env_nr = rate("env_no_render_s", 1), cpp_nr = rate("cpp_no_render_s", 1);
  const double env_r = rate("env_render_s", 1), cpp_r = rate("cpp_render_s", 1);
  const double vec_nr = rate("vector2_no_render_s", 2), vec_r = rate("vector2_render_s", 2);
  std::printf("%-44s %12.1f\n", "Python env, no rendering (obs state)", env_nr);
  std::printf("%-44s %12.1f\n", "  the same steps from C++ alone", cpp_nr);
  std::printf("%-44s %12.1f\n", "Python env, rendering (image, wrist, state)", env_r);
  std::printf("%-44s %12.1f\n", "  the same steps from C++ alone", cpp_r);
  std::printf("%-44s %12.1f  (%.2fx one env)\n", "VectorEnv(2), no rendering", vec_nr,
              vec_nr / env_nr);
  std::printf("%-44s %12.1f  (%.2fx one env)\n", "VectorEnv(2), rendering", vec_r, vec_r / env_r);
  const double two_nr = rate("cpp2_no_render_s", 2), two_r = rate("cpp2_render_s", 2);
  std::printf("%-44s %12.1f  (%.2fx one env: this machine's ceiling now)\n",
              "2 envs on 2 threads from C++, no rendering", two_nr, two_nr / cpp_nr);
  std::printf("%-44s %12.1f  (%.2fx one env)\n", "2 envs on 2 threads from C++, rendering", two_r,
              two_r / cpp_r);
  std::printf("%-44s %12.1f\n", "C++ episode runner, a query every step", runner_every_step);
  std::printf("%-44s %12.1f\n", "C++ episode runner, replan 20 (benchmark)", runner_default);
  // The overhead from each repeat's pair (Python, then the same steps from
  // C++, back to back): steadier than a ratio of medians when the load drifts.
  const auto overhead = [&](const char* py_key, const char* cpp_key) {
    const auto p = py.at(py_key).get<std::vector<double>>();
    const auto c = py.at(cpp_key).get<std::vector<double>>();
    std::vector<double> ratios;
    for (size_t i = 0; i < p.size() && i < c.size(); ++i) ratios.push_back(p[i] / c[i] - 1.0);
    return 100.0 * common::Median(ratios);
  };
  std::printf(
      "\nPython overhead per step (median of the repeats' pairs): %.1f %% without rendering, "
      "%.1f %% with rendering\n",
      overhead("env_no_render_s", "cpp_no_render_s"), overhead("env_render_s", "cpp_render_s"));
  return 0;
}

}  // namespace wiser::benchmark
