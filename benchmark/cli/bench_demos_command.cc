// `wiser bench demos`: demonstration recording speed (simulate, render,
// compress, write) per worker and in all.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/task_flags.h"
#include "benchmark/demo_recorder.h"
#include "common/numeric.h"
#include "common/parallel_for.h"
#include "common/process_pool.h"
#include "common/stopwatch.h"
#include "scenes/render/renderer.h"
#include "tasks/demo_file.h"
#include "tasks/scene_setup.h"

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
  std::string workers = "processes";
  flags.AddInt("jobs", &jobs, "workers", 1, 64);
  flags.AddInt("repeats", &repeats, "runs", 1, 100);
  flags.AddChoice("workers", &workers,
                  "what a worker is: a process (as `wiser demos` runs them) or a thread of this "
                  "one (whose renderers share llvmpipe's one rasterizer)",
                  {"processes", "threads"});
  task_flags.Register(flags, "train");
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  const tasks::Catalog catalog = task_flags.Load();
  const auto selected = task_flags.SelectOrExplain(catalog);
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("wiser-bench-demos-" + std::to_string(getpid())))
          .string();
  std::filesystem::create_directories(dir);
  const bool in_processes = workers == "processes";
  std::mutex hdf5_mutex;  // guards every HDF5 call of threads (Debian's HDF5 is not thread-safe)
  // Per run: the fastest and the slowest worker's own demos/s; far apart, the
  // cores are not equally fast (on a shared host one often is not).
  std::vector<double> rates, record_s, compress_s, write_s, fastest_rates, slowest_rates;
  // One worker's run: `count` demos into its own file; returns its seconds
  // recording, compressing and writing.
  const auto work = [&](int j) {
    const tasks::Task& first = *selected[j % selected.size()];
    const tasks::Scene& scene = catalog.Find(first.id.split, first.id.category);
    tasks::WorldOptions world_options;
    world_options.picture_cache = task_flags.picture_cache;
    const auto world = tasks::BuildWorld(scene, world_options);
    scenes::Simulation sim(world);
    scenes::Renderer renderer(world->visuals());
    const std::string path = dir + "/worker" + std::to_string(j) + ".h5";
    std::unique_ptr<tasks::DemoFileWriter> writer;
    {
      std::lock_guard<std::mutex> lock(hdf5_mutex);
      writer = std::make_unique<tasks::DemoFileWriter>(
          path, tasks::DemoFileInfo{scene.category, scene.split, catalog.version, "[]"});
    }
    std::array<double, 3> seconds{0, 0, 0};
    tasks::DemoTrajectory t;
    for (int k = 0; k < count; ++k) {
      const tasks::Task& task = scene.tasks[k % tasks::kTasksPerScene];
      common::Stopwatch step;
      RecordDemo(sim, renderer, world, task, k / tasks::kTasksPerScene, 0, &t);
      seconds[0] += step.seconds();
      step.Restart();
      const tasks::CompressedDemoImages images = tasks::CompressDemoImages(t);
      seconds[1] += step.seconds();
      step.Restart();
      {
        std::lock_guard<std::mutex> lock(hdf5_mutex);
        writer->Add(t, images);
      }
      seconds[2] += step.seconds();
    }
    std::lock_guard<std::mutex> lock(hdf5_mutex);
    writer->Commit();
    return seconds;
  };
  for (int r = 0; r < repeats; ++r) {
    std::vector<double> per_record(jobs, 0), per_compress(jobs, 0), per_write(jobs, 0);
    const auto store = [&](int j, const std::array<double, 3>& seconds) {
      per_record[j] = seconds[0];
      per_compress[j] = seconds[1];
      per_write[j] = seconds[2];
    };
    const common::Stopwatch run_time;
    // Exactly one worker per job, all at once: the figures are per worker.
    if (in_processes) {
      common::OnEachProcess(
          jobs,
          [&](int j, const common::PostMessage& post) {
            const std::array<double, 3> seconds = work(j);
            char text[96];
            std::snprintf(text, sizeof text, "%a %a %a", seconds[0], seconds[1], seconds[2]);
            post(text);
          },
          [&](int j, const std::string& text) {
            std::array<double, 3> seconds{0, 0, 0};
            if (std::sscanf(text.c_str(), "%la %la %la", &seconds[0], &seconds[1], &seconds[2]) !=
                3) {
              throw std::logic_error("bench demos: unexpected worker message '" + text + "'");
            }
            store(j, seconds);
          });
    } else {
      common::OnEachWorker(jobs, [&](int j) { store(j, work(j)); });
    }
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
  std::printf("wiser bench demos  (%d worker %s x %d demos, %d runs)\n", jobs,
              in_processes ? "processes" : "threads", count, repeats);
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
