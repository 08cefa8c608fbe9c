// `wiser demos`: the demonstration dataset, one HDF5 file per (category,
// split), resumable, with a JSON index. `wiser bench demos` times it.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "benchmark/cli_flags.h"
#include "benchmark/commands.h"
#include "benchmark/progress.h"
#include "benchmark/task_flags.h"
#include "common/file_io.h"
#include "common/numeric.h"
#include "common/parallel_for.h"
#include "common/stopwatch.h"
#include "scenes/render/renderer.h"
#include "tasks/demo_recorder.h"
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
                const tasks::Catalog& catalog, std::uint64_t seed) {
  nlohmann::ordered_json index;
  index["schema_version"] = 1;
  index["catalog_version"] = catalog.version;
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

// Is `path` a finished file holding exactly `groups`?
bool IsComplete(const std::string& path, const std::vector<std::string>& groups) {
  if (!std::filesystem::exists(path)) return false;
  try {
    return tasks::ListDemoTrajectories(path) == groups;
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
                   "category and split, plus index.json. Re-running resumes: finished files are\n"
                   "kept, unfinished ones redone.");
  flags.AddString("out", &out_dir, "output folder (required)");
  task_flags.Register(flags);
  flags.AddInt("jobs", &jobs, "worker threads, each with its own simulator and renderer", 1, 64);
  flags.AddInt("seed", &seed, "seed of the start noise", 0, 1 << 30);
  flags.AddInt("wrist-size", &wrist_size, "wrist camera width and height", 16, 2048);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (out_dir.empty()) throw UsageError("--out is required");
  const tasks::Catalog catalog = task_flags.Load();
  const auto selected = tasks::SelectTasks(catalog, task_flags.Selection());
  if (selected.empty()) throw UsageError("no task matches the selection");
  std::filesystem::create_directories(out_dir);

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
      for (int e = 0; e < tasks::DemosPerTask(t->id.split); ++e) {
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
    if (IsComplete(files[i].path, files[i].groups)) {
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

  std::mutex hdf5_mutex;   // guards every HDF5 call (Debian's HDF5 is not thread-safe)
  std::mutex queue_mutex;  // guards done and failures
  size_t done = 0;
  int failures = 0;
  const common::Stopwatch wall;
  Progress progress("demos", total, kept);
  // One per worker: its ~100 MB of image buffers are allocated once and reused.
  std::vector<tasks::DemoTrajectory> buffers(static_cast<size_t>(std::max(1, jobs)));
  common::ParallelFor(todo.size(), jobs, [&](int worker, size_t item) {
    const FileJob& job = files[todo[item]];
    tasks::DemoTrajectory& trajectory = buffers[static_cast<size_t>(worker)];
    scenes::SceneDescription d = tasks::DescribeScene(*job.scene, task_flags.picture_cache);
    d.wrist_width = d.wrist_height = wrist_size;
    const auto world = scenes::World::Build(d);
    scenes::Simulation sim(world);
    scenes::Renderer renderer(world->visuals());
    std::unique_ptr<tasks::DemoFileWriter> writer;
    {
      std::lock_guard<std::mutex> lock(hdf5_mutex);
      writer = std::make_unique<tasks::DemoFileWriter>(
          job.path, tasks::DemoFileInfo{job.scene->category, job.scene->split, catalog.version,
                                        SegmentsJson(*world)});
    }
    for (const tasks::Task* t : job.tasks) {
      for (int e = 0; e < tasks::DemosPerTask(t->id.split); ++e) {
        tasks::RecordDemo(sim, renderer, world, *t, e, static_cast<std::uint64_t>(seed),
                          &trajectory);
        // Compression needs no HDF5, so it runs here in parallel; the
        // lock covers only the writes of the finished chunks.
        const tasks::CompressedDemoImages images = tasks::CompressDemoImages(trajectory);
        {
          std::lock_guard<std::mutex> lock(hdf5_mutex);
          writer->Add(trajectory, images);
        }
        std::lock_guard<std::mutex> lock(queue_mutex);
        ++done;
        if (!trajectory.success) {
          ++failures;
          progress.Message("demos: " + t->id.ToString() + " start " + std::to_string(e) +
                           " did not succeed");
        }
        progress.Update(done, failures > 0 ? std::to_string(failures) + " not successful" : "");
      }
    }
    std::lock_guard<std::mutex> lock(hdf5_mutex);
    writer->Commit();
    writer.reset();
    WriteIndex(out_dir, files, catalog, static_cast<std::uint64_t>(seed));
  });
  {
    std::lock_guard<std::mutex> lock(hdf5_mutex);
    WriteIndex(out_dir, files, catalog, static_cast<std::uint64_t>(seed));
  }
  const double wall_s = wall.seconds();
  progress.Finish();
  std::printf(
      "wiser demos: %zu trajectories in %zu files under %s (%zu recorded in %.1f s, %zu "
      "kept); %d not successful\n",
      total, files.size(), out_dir.c_str(), done, wall_s, kept, failures);
  return failures == 0 ? 0 : 1;
}

}  // namespace wiser::benchmark

namespace wiser::benchmark {

int BenchDemos(const std::vector<std::string>& args) {
  TaskFlags task_flags;
  int count = 4;
  int jobs = 2;
  int repeats = 3;
  FlagParser flags("bench demos",
                   "Demonstration recording speed with all images (main RGB, segmentation,\n"
                   "robot-only, wrist) written to HDF5: demos/s over `--jobs` workers, median\n"
                   "of --repeats runs, and the time the full set (2016 trajectories) would take.");
  flags.AddInt("count", &count, "demos per worker per run", 1, 1000);
  flags.AddInt("jobs", &jobs, "worker threads", 1, 64);
  flags.AddInt("repeats", &repeats, "runs", 1, 100);
  task_flags.Register(flags, "train");
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const tasks::Catalog catalog = task_flags.Load();
  const auto selected = tasks::SelectTasks(catalog, task_flags.Selection());
  if (selected.empty()) throw UsageError("no task matches the selection");
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("wiser-bench-demos-" + std::to_string(getpid())))
          .string();
  std::filesystem::create_directories(dir);
  std::mutex hdf5_mutex;  // guards every HDF5 call
  // Per run: the fastest and the slowest worker's own demos/s; far apart, the
  // cores are not equally fast (on a shared host one often is not).
  std::vector<double> rates, record_s, compress_s, write_s, fastest_rates, slowest_rates;
  for (int r = 0; r < repeats; ++r) {
    std::vector<double> per_record(jobs, 0), per_compress(jobs, 0), per_write(jobs, 0);
    const common::Stopwatch run_time;
    // Exactly one worker per job, all at once: the figures are per worker.
    common::OnEachWorker(jobs, [&](int j) {
      const tasks::Task& first = *selected[j % selected.size()];
      const tasks::Scene& scene = catalog.Find(first.id.split, first.id.category);
      const auto world =
          scenes::World::Build(tasks::DescribeScene(scene, task_flags.picture_cache));
      scenes::Simulation sim(world);
      scenes::Renderer renderer(world->visuals());
      const std::string path = dir + "/worker" + std::to_string(j) + ".h5";
      std::unique_ptr<tasks::DemoFileWriter> writer;
      {
        std::lock_guard<std::mutex> lock(hdf5_mutex);
        writer = std::make_unique<tasks::DemoFileWriter>(
            path, tasks::DemoFileInfo{scene.category, scene.split, catalog.version, "[]"});
      }
      tasks::DemoTrajectory t;
      for (int k = 0; k < count; ++k) {
        const tasks::Task& task = scene.tasks[k % tasks::kTasksPerScene];
        common::Stopwatch step;
        tasks::RecordDemo(sim, renderer, world, task, k / tasks::kTasksPerScene, 0, &t);
        per_record[j] += step.seconds();
        step.Restart();
        const tasks::CompressedDemoImages images = tasks::CompressDemoImages(t);
        per_compress[j] += step.seconds();
        step.Restart();
        {
          std::lock_guard<std::mutex> lock(hdf5_mutex);
          writer->Add(t, images);
        }
        per_write[j] += step.seconds();
      }
      std::lock_guard<std::mutex> lock(hdf5_mutex);
      writer->Commit();
    });
    const double wall = run_time.seconds();
    rates.push_back(jobs * count / wall);
    double rec = 0, comp = 0, wr = 0;
    double fastest = 0, slowest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < jobs; ++j) {
      rec += per_record[j];
      comp += per_compress[j];
      wr += per_write[j];
      const double worker_rate = count / (per_record[j] + per_compress[j] + per_write[j]);
      fastest = std::max(fastest, worker_rate);
      slowest = std::min(slowest, worker_rate);
    }
    fastest_rates.push_back(fastest);
    slowest_rates.push_back(slowest);
    record_s.push_back(rec / (jobs * count));
    compress_s.push_back(comp / (jobs * count));
    write_s.push_back(wr / (jobs * count));
    std::fprintf(stderr, "  run %d/%d: %.2f demos/s\n", r + 1, repeats, rates.back());
  }
  std::uintmax_t bytes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) bytes += entry.file_size();
  std::filesystem::remove_all(dir);
  const double rate = common::Median(rates);
  std::printf("wiser bench demos  (%d workers x %d demos, %d runs)\n", jobs, count, repeats);
  const auto row = [](const char* what, const char* format, double value) {
    char cell[32];
    std::snprintf(cell, sizeof cell, format, value);
    std::printf("| %-50s | %10s |\n", what, cell);
  };
  std::printf("| %-50s | %-10s |\n", "measurement", "median");
  std::printf("|%s|%s|\n", std::string(52, '-').c_str(), std::string(12, '-').c_str());
  row("demos/s, all images, written to HDF5", "%.3f", rate);
  if (jobs > 1) {
    row("one worker's demos/s: the fastest", "%.3f", common::Median(fastest_rates));
    row("one worker's demos/s: the slowest", "%.3f", common::Median(slowest_rates));
  }
  row("per demo: simulate + render (s, one worker)", "%.3f", common::Median(record_s));
  row("per demo: compress images (s, one worker)", "%.3f", common::Median(compress_s));
  row("per demo: HDF5 write, incl. lock wait (s)", "%.3f", common::Median(write_s));
  row("file size per demo (MB)", "%.2f", bytes / 1e6 / (jobs * count));
  row("full set, 2016 trajectories, at this rate (min)", "%.1f", 2016 / rate / 60);
  return 0;
}

}  // namespace wiser::benchmark
