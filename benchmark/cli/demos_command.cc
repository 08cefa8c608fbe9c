// `wiser demos`: the demonstration dataset, one HDF5 file per (category,
// split), resumable, with a JSON index.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>

#include <sys/resource.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/scene_flags.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/demo_recorder.h"
#include "benchmark/progress.h"
#include "benchmark/scene_facts.h"
#include "common/file_io.h"
#include "common/numeric.h"
#include "common/process_pool.h"
#include "common/stopwatch.h"
#include "scenes/render/renderer.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

struct FileJob {
  const tasks::Scene* scene = nullptr;
  std::vector<const tasks::Task*> tasks;
  std::string path;
  std::vector<std::string> groups;  // expected trajectory names
};

std::string SegmentsJson(const scenes::World& world) {
  nlohmann::ordered_json segments = nlohmann::ordered_json::array();
  for (const auto& s : world.segments()) segments.push_back({{"id", s.id}, {"name", s.name}});
  return segments.dump();
}

void WriteIndex(const std::string& dir, const std::vector<FileJob>& files,
                const tasks::Catalog& catalog, std::uint64_t seed, const std::string& robot) {
  nlohmann::ordered_json index;
  index["schema_version"] = 1;
  index["catalog_version"] = catalog.version;
  index["physics_version"] = scenes::kLatestPhysicsVersion;
  index["robot"] = robot;
  index["seed"] = seed;
  nlohmann::ordered_json entries = nlohmann::ordered_json::array();
  for (const FileJob& f : files) {
    if (!std::filesystem::exists(f.path)) continue;  // not finished yet
    nlohmann::ordered_json trajectories = nlohmann::ordered_json::array();
    for (const std::string& group : tasks::ListDemoTrajectories(f.path)) {
      const tasks::DemoTrajectory t = tasks::ReadDemoTrajectory(f.path, group, false);
      trajectories.push_back({{"group", group},
                              {"task_id", t.id.ToString()},
                              {"episode", t.episode},
                              {"instruction", t.instruction},
                              {"outcome", t.success ? "success" : "failure"},
                              {"frames", t.frames}});
    }
    entries.push_back({{"file", std::filesystem::path(f.path).filename().string()},
                       {"category", f.scene->category},
                       {"split", tasks::SplitName(f.scene->split)},
                       {"trajectories", trajectories}});
  }
  index["files"] = entries;
  const std::string path = (std::filesystem::path(dir) / "index.json").string();
  common::WriteFileAtomically(path, index.dump(2) + "\n");
}

// User + system CPU seconds of this process and of its children that have
// ended (the worker processes, once ProcessParallelFor has returned).
double ProcessCpuSeconds() {
  double seconds = 0;
  for (const int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage usage{};
    getrusage(who, &usage);
    for (const timeval& t : {usage.ru_utime, usage.ru_stime}) {
      seconds += static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
    }
  }
  return seconds;
}

// Is `path` a finished file holding exactly `groups`, recorded with the
// latest physics version by `robot`? (A file of another version or robot is
// recorded again.)
bool IsComplete(const std::string& path, const std::vector<std::string>& groups,
                const std::string& robot) {
  if (!std::filesystem::exists(path)) return false;
  try {
    if (tasks::ListDemoTrajectories(path) != groups) return false;
    if (groups.empty()) return true;
    const tasks::DemoTrajectory first = tasks::ReadDemoTrajectory(path, groups.front(), false);
    return first.physics_version == scenes::kLatestPhysicsVersion && first.robot == robot;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

int DemosCommand(const std::vector<std::string>& args) {
  TaskFlags task_flags;
  std::string out_dir;
  int jobs = 2;
  int seed = 0;
  int wrist_size = 128;
  FlagParser flags("demos",
                   "Write the demonstration dataset: 6 expert trajectories per train task (1 from\n"
                   "the reset pose + 5 noisy starts) and 1 per test task, one HDF5 file per\n"
                   "category and split, plus index.json and scene_facts.json (`wiser facts`).\n"
                   "Re-running resumes: finished files are kept, unfinished ones redone.");
  flags.AddString("out", &out_dir, "output folder (required)");
  task_flags.Register(flags);
  flags.AddInt("jobs", &jobs, "worker processes, each with its own simulator and renderer", 1, 64);
  flags.AddInt("seed", &seed, "seed of the start noise", 0, 1 << 30);
  flags.AddInt("wrist-size", &wrist_size, "wrist camera width and height", 16, 2048);
  std::string robot = "panda";
  AddRobotFlag(flags, &robot);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (out_dir.empty()) throw UsageError("--out is required");
  const tasks::Catalog catalog = task_flags.Load();
  const auto selected = task_flags.SelectOrExplain(catalog);
  std::filesystem::create_directories(out_dir);
  WriteSceneFacts(task_flags.picture_cache, wrist_size,
                  (std::filesystem::path(out_dir) / "scene_facts.json").string(), robot);

  std::vector<FileJob> files;
  for (const tasks::Scene& scene : catalog.scenes) {
    FileJob job;
    job.scene = &scene;
    for (const tasks::Task* t : selected) {
      if (t->id.split == scene.split && t->id.category == scene.category) job.tasks.push_back(t);
    }
    if (job.tasks.empty()) continue;
    job.path = (std::filesystem::path(out_dir) /
                (scene.category + "_" + tasks::SplitName(scene.split) + ".h5"))
                   .string();
    for (const tasks::Task* t : job.tasks) {
      for (int e = 0; e < DemosPerTask(t->id.split); ++e) {
        tasks::DemoTrajectory probe;
        probe.id = t->id;
        probe.episode = e;
        job.groups.push_back(probe.GroupName());
      }
    }
    std::sort(job.groups.begin(), job.groups.end());
    files.push_back(std::move(job));
  }
  size_t total = 0, kept = 0;
  std::vector<size_t> todo;
  for (size_t i = 0; i < files.size(); ++i) {
    total += files[i].groups.size();
    if (IsComplete(files[i].path, files[i].groups, robot)) {
      kept += files[i].groups.size();
    } else {
      todo.push_back(i);
    }
  }
  // Largest files first (train: 72 trajectories, test: 12), so the last file
  // a worker takes is a small one and the other worker idles briefly at the
  // end; the files and their contents do not depend on this order.
  std::stable_sort(todo.begin(), todo.end(), [&](size_t a, size_t b) {
    return files[a].groups.size() > files[b].groups.size();
  });
  std::fprintf(stderr, "demos: %zu trajectories in %zu files; %zu already done, %zu to record\n",
               total, files.size(), kept, total - kept);

  size_t done = 0;
  int failures = 0;
  const common::Stopwatch wall;
  const double cpu_start_s = ProcessCpuSeconds();
  Progress progress("demos", total, kept);
  // Workers are processes, not threads: llvmpipe rasterizes the OSMesa
  // contexts of one process one at a time (process_pool.h), and Debian's HDF5
  // is not thread-safe. Each writes whole files and reports each trajectory
  // ("t <0|1 success> <task id> <start>") and each finished file ("f"); the
  // index is written here, by the one process that reads the files.
  // One buffer per worker: its ~100 MB of images are allocated once and reused.
  std::vector<tasks::DemoTrajectory> buffers(static_cast<size_t>(std::max(1, jobs)));
  const auto record_file = [&](int worker, size_t item, const common::PostMessage& post) {
    const FileJob& job = files[todo[item]];
    tasks::DemoTrajectory& trajectory = buffers[static_cast<size_t>(worker)];
    tasks::WorldOptions options;
    options.picture_cache = task_flags.picture_cache;
    options.wrist_size = wrist_size;
    options.robot = robot;
    const auto world = tasks::BuildWorld(*job.scene, options);
    scenes::Simulation sim(world);
    scenes::Renderer renderer(world->visuals());
    tasks::DemoFileWriter writer(
        job.path, tasks::DemoFileInfo{job.scene->category, job.scene->split, catalog.version,
                                      SegmentsJson(*world)});
    for (const tasks::Task* t : job.tasks) {
      for (int e = 0; e < DemosPerTask(t->id.split); ++e) {
        RecordDemo(sim, renderer, world, *t, e, static_cast<std::uint64_t>(seed), &trajectory);
        writer.Add(trajectory, tasks::CompressDemoImages(trajectory));
        post(std::string("t ") + (trajectory.success ? "1 " : "0 ") + t->id.ToString() + " " +
             std::to_string(e));
      }
    }
    writer.Commit();
    post("f");
  };
  const auto on_message = [&](int, const std::string& message) {
    if (message == "f") {
      WriteIndex(out_dir, files, catalog, static_cast<std::uint64_t>(seed), robot);
      return;
    }
    char success = '0';
    char id[128] = {0};
    int start = 0;
    if (std::sscanf(message.c_str(), "t %c %127s %d", &success, id, &start) != 3) {
      throw std::logic_error("demos: unexpected worker message '" + message + "'");
    }
    ++done;
    if (success != '1') {
      ++failures;
      progress.Message(std::string("demos: ") + id + " start " + std::to_string(start) +
                       " did not succeed");
    }
    progress.Update(done, failures > 0 ? std::to_string(failures) + " not successful" : "");
  };
  common::ProcessParallelFor(todo.size(), jobs, record_file, on_message);
  WriteIndex(out_dir, files, catalog, static_cast<std::uint64_t>(seed), robot);
  const double wall_s = wall.seconds();
  progress.Finish();
  std::printf(
      "wiser demos: %zu trajectories in %zu files under %s (%zu recorded in %.1f s, %zu "
      "kept); %d not successful\n",
      total, files.size(), out_dir.c_str(), done, wall_s, kept, failures);
  if (done > 0) {
    // CPU time moves less than wall time on a shared host: per trajectory,
    // and what it makes of the full set on two idle cores.
    const double cpu_s = ProcessCpuSeconds() - cpu_start_s;
    std::printf(
        "wiser demos: %.1f CPU s (this process and its workers), %.3f CPU s per trajectory; "
        "the full set (2016) at this rate on 2 idle cores: %.1f min\n",
        cpu_s, cpu_s / static_cast<double>(done),
        2016 * cpu_s / static_cast<double>(done) / 2 / 60);
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace wiser::benchmark
