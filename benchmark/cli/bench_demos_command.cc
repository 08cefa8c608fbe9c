// `wiser bench demos`: demonstration recording speed (simulate, render,
// compress, write) per worker and in all.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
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

// Per worker and run: wall s recording, compressing, writing; CPU s of the
// recording (all), its main, robot-only and wrist rendering, compressing, writing.
constexpr int kParts = 9;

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
  // CPU seconds per demo and worker, by part (the worker's own thread).
  std::vector<double> cpu_total_s, cpu_main_s, cpu_robot_s, cpu_wrist_s, cpu_compress_s,
      cpu_write_s;
  // One worker's run: `count` demos into its own file; returns its seconds
  // recording, compressing and writing (wall), then its CPU seconds: the
  // whole, main, robot-only and wrist rendering, compressing, writing.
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
    std::array<double, kParts> seconds{};
    tasks::DemoTrajectory t;
    DemoRecordTimes times;
    for (int k = 0; k < count; ++k) {
      const tasks::Task& task = scene.tasks[k % tasks::kTasksPerScene];
      common::Stopwatch step;
      RecordDemo(sim, renderer, world, task, k / tasks::kTasksPerScene, 0, &t, &times);
      seconds[0] += step.seconds();
      step.Restart();
      double cpu = common::ThreadCpuSeconds();
      const tasks::CompressedDemoImages images = tasks::CompressDemoImages(t);
      seconds[1] += step.seconds();
      seconds[7] += common::ThreadCpuSeconds() - cpu;
      step.Restart();
      cpu = common::ThreadCpuSeconds();
      {
        std::lock_guard<std::mutex> lock(hdf5_mutex);
        writer->Add(t, images);
      }
      seconds[2] += step.seconds();
      seconds[8] += common::ThreadCpuSeconds() - cpu;
    }
    seconds[3] = times.total_s;
    seconds[4] = times.main_s;
    seconds[5] = times.robot_only_s;
    seconds[6] = times.wrist_s;
    std::lock_guard<std::mutex> lock(hdf5_mutex);
    writer->Commit();
    return seconds;
  };
  for (int r = 0; r < repeats; ++r) {
    std::vector<std::array<double, kParts>> per(jobs);
    const auto store = [&](int j, const std::array<double, kParts>& seconds) { per[j] = seconds; };
    const common::Stopwatch run_time;
    // Exactly one worker per job, all at once: the figures are per worker.
    if (in_processes) {
      common::OnEachProcess(
          jobs,
          [&](int j, const common::PostMessage& post) {
            const std::array<double, kParts> seconds = work(j);
            std::string text;
            for (const double s : seconds) {
              char number[40];
              std::snprintf(number, sizeof number, "%a ", s);
              text += number;
            }
            post(text);
          },
          [&](int j, const std::string& text) {
            std::array<double, kParts> seconds{};
            const char* at = text.c_str();
            for (double& s : seconds) {
              char* end = nullptr;
              s = std::strtod(at, &end);
              if (end == at) {
                throw std::logic_error("bench demos: unexpected worker message '" + text + "'");
              }
              at = end;
            }
            store(j, seconds);
          });
    } else {
      common::OnEachWorker(jobs, [&](int j) { store(j, work(j)); });
    }
    const double wall = run_time.seconds();
    rates.push_back(jobs * count / wall);
    std::array<double, kParts> sum{};
    double fastest = 0, slowest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < jobs; ++j) {
      for (int p = 0; p < kParts; ++p) sum[p] += per[j][p];
      const double worker_rate = count / (per[j][0] + per[j][1] + per[j][2]);
      fastest = std::max(fastest, worker_rate);
      slowest = std::min(slowest, worker_rate);
    }
    fastest_rates.push_back(fastest);
    slowest_rates.push_back(slowest);
    const double n = jobs * count;
    record_s.push_back(sum[0] / n);
    compress_s.push_back(sum[1] / n);
    write_s.push_back(sum[2] / n);
    cpu_total_s.push_back((sum[3] + sum[7] + sum[8]) / n);
    cpu_main_s.push_back(sum[4] / n);
    cpu_robot_s.push_back(sum[5] / n);
    cpu_wrist_s.push_back(sum[6] / n);
    cpu_compress_s.push_back(sum[7] / n);
    cpu_write_s.push_back(sum[8] / n);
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
  row("CPU per demo: all of it (s, one worker)", "%.3f", common::Median(cpu_total_s));
  row("CPU per demo: physics, expert, metrics (s)", "%.3f",
      common::Median(cpu_total_s) - common::Median(cpu_main_s) - common::Median(cpu_robot_s) -
          common::Median(cpu_wrist_s) - common::Median(cpu_compress_s) -
          common::Median(cpu_write_s));
  row("CPU per demo: main RGB + segmentation render (s)", "%.3f", common::Median(cpu_main_s));
  row("CPU per demo: robot-only render (s)", "%.3f", common::Median(cpu_robot_s));
  row("CPU per demo: wrist render (s)", "%.3f", common::Median(cpu_wrist_s));
  row("CPU per demo: compress images (s)", "%.3f", common::Median(cpu_compress_s));
  row("CPU per demo: HDF5 write (s)", "%.3f", common::Median(cpu_write_s));
  row("file size per demo (MB)", "%.2f", bytes / 1e6 / (jobs * count));
  row("full set, 2016 trajectories, at this rate (min)", "%.1f", 2016 / rate / 60);
  return 0;
}

}  // namespace wiser::benchmark
