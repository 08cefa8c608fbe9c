// `wiser export`: the demonstration set in a training format (datasets/).
//
// Plans the format's units of work (datasets/exporter.h), skips those with a
// done-marker under OUT/.wiser-export/units/, writes the others on worker
// processes (each reads its episodes from HDF5, which is not thread-safe, and
// encodes video on its own core), then writes the dataset-wide files from all
// markers. An interrupted export resumed with the same command gives the same
// files; one resumed with other settings is refused.
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/progress.h"
#include "common/process_pool.h"
#include "common/stopwatch.h"
#include "datasets/exporter.h"

namespace wiser::benchmark {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr std::size_t kFullSetEpisodes = 2016;  // `wiser demos --split both` (docs/tasks.md)

std::uint64_t FolderBytes(const fs::path& dir) {
  std::uint64_t bytes = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file() &&
        entry.path().string().find("/.wiser-export/") == std::string::npos) {
      bytes += entry.file_size();
    }
  }
  return bytes;
}

// CPU seconds of this process and its finished children (the workers).
double CpuSeconds() {
  double total = 0;
  for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage usage{};
    getrusage(who, &usage);
    total += usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
             1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  }
  return total;
}

// Removes what a killed export left half-written: the temporary files the
// writers name "<file>.<pid>.part" (one export per OUT at a time).
void RemoveStaleTemporaries(const fs::path& dir) {
  const std::regex temporary(R"(.*\.[0-9]+\.part$)");
  std::vector<fs::path> stale;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file() && std::regex_match(entry.path().filename().string(), temporary)) {
      stale.push_back(entry.path());
    }
  }
  for (const fs::path& path : stale) fs::remove(path);
}

Json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return Json::parse(in);
}

}  // namespace

int ExportCommand(const std::vector<std::string>& args) {
  std::string format, split = "train", codec = "h264";
  int jobs = 2, limit = 0, shard = 16;
  datasets::ExportOptions options;
  std::string formats;
  for (const std::string& f : datasets::ExportFormats()) formats += (formats.empty() ? "" : "|") + f;
  FlagParser flags("export",
                   "Write a `wiser demos` folder (DEMOS, with its index.json) as a dataset that\n"
                   "training code reads, into OUT (docs/datasets.md). Re-running the same command\n"
                   "resumes: finished episodes (or shards) are kept.",
                   "DEMOS OUT --format " + formats + " [flags]");
  flags.AddString("format", &format, "dataset format (required): " + formats);
  flags.AddChoice("split", &split,
                  "which demonstrations: train (the ones to fine-tune on), test (the test tasks' "
                  "ground-truth trajectories) or both, train first",
                  {"train", "test", "both"});
  flags.AddChoice("codec", &codec,
                  "LeRobot video codec: h264 (libx264, meets the 10-minute target) or av1 "
                  "(libsvtav1, LeRobot's default, about 7x the CPU time)",
                  {"h264", "av1"});
  flags.AddInt("jobs", &jobs, "worker processes (video encoding runs on one core each)", 1, 64);
  flags.AddInt("limit", &limit, "export only the first N episodes of the selection (0: all)", 0,
               1 << 30);
  flags.AddInt("episodes-per-shard", &shard, "RLDS: episodes per TFRecord shard", 1, 4096);
  flags.AddDouble("data-file-size-mb", &options.data_file_mb,
                  "LeRobot v3.0: data files are closed before they reach this size (MiB; "
                  "LeRobot's default 100)",
                  0.001, 1e6);
  flags.AddDouble("video-file-size-mb", &options.video_file_mb,
                  "LeRobot v3.0: video files (one per camera) are closed before they reach this "
                  "size (MiB; LeRobot's default 200)",
                  0.001, 1e6);
  std::vector<std::string> positionals;
  if (!flags.ParseWithPositionals(args, &positionals)) return 0;
  if (positionals.size() != 2) {
    throw UsageError("expected DEMOS and OUT folders, got " + std::to_string(positionals.size()) +
                     " positional arguments; usage: wiser export DEMOS OUT --format " + formats);
  }
  if (format.empty()) throw UsageError("--format is required; valid: " + formats);
  if (format == "lerobot-v3.0") format = "lerobot-v3";  // the codebase version's own spelling
  const auto& valid = datasets::ExportFormats();
  if (std::find(valid.begin(), valid.end(), format) == valid.end()) {
    throw UsageError("--format: '" + format + "' is invalid; valid: " + formats);
  }
  const std::string demos_dir = positionals[0], out_dir = positionals[1];

  std::vector<datasets::DemoEpisodeRef> episodes;
  for (datasets::DemoEpisodeRef& e : datasets::ListDemoEpisodes(demos_dir)) {
    if (split == "both" || e.split == split) episodes.push_back(std::move(e));
  }
  if (episodes.empty()) {
    throw UsageError("no " + split + " episodes in " + demos_dir + "/index.json");
  }
  if (limit > 0 && episodes.size() > static_cast<std::size_t>(limit)) {
    episodes.resize(static_cast<std::size_t>(limit));
  }

  options.out_dir = out_dir;
  options.work_dir = (fs::path(out_dir) / ".wiser-export").string();
  options.codec = datasets::ParseVideoCodec(codec);
  options.episodes_per_shard = shard;
  const auto exporter = datasets::MakeExporter(format, options);
  const std::vector<datasets::ExportUnit> units = exporter->Plan(episodes);

  // The settings a resume must share with the run it continues.
  const fs::path state = fs::path(out_dir) / ".wiser-export";
  const fs::path markers = state / "units";
  Json config{{"schema_version", 1},
              {"format", format},
              {"codec", codec},
              {"gop", options.gop},
              {"episodes_per_shard", shard},
              {"data_file_size_mb", options.data_file_mb},
              {"video_file_size_mb", options.video_file_mb},
              {"split", split},
              {"source", fs::weakly_canonical(demos_dir).string()},
              {"episodes", episodes.size()},
              {"wiser_version", WISER_VERSION}};
  if (fs::exists(state / "config.json")) {
    const Json previous = ReadJson(state / "config.json");
    for (const auto& [key, value] : config.items()) {
      if (!previous.contains(key) || previous[key] != value) {
        throw std::runtime_error("export: " + out_dir + " holds an export with " + key + " = " +
                                 (previous.contains(key) ? previous[key].dump() : "(none)") +
                                 ", this one has " + value.dump() +
                                 "; use another OUT folder or delete this one");
      }
    }
  } else if (fs::exists(out_dir) && !fs::is_empty(out_dir)) {
    throw std::runtime_error("export: " + out_dir +
                             " is not empty and holds no wiser export; choose an empty or new "
                             "folder");
  }
  fs::create_directories(markers);
  RemoveStaleTemporaries(out_dir);
  datasets::WriteFileReplacing((state / "config.json").string(), config.dump(2) + "\n");

  std::vector<std::size_t> todo;
  std::size_t kept_episodes = 0;
  for (std::size_t u = 0; u < units.size(); ++u) {
    if (fs::exists(markers / (units[u].name + ".json"))) {
      kept_episodes += units[u].episodes.size();
    } else {
      todo.push_back(u);
    }
  }
  std::fprintf(stderr, "export: %zu episodes as %s in %zu units; %zu units already done, %zu to write\n",
               episodes.size(), format.c_str(), units.size(), units.size() - todo.size(),
               todo.size());

  const common::Stopwatch wall;
  const double cpu_start = CpuSeconds();
  Progress progress("export", episodes.size(), kept_episodes);
  std::size_t done = 0;
  const auto write_unit = [&](int, std::size_t item, const common::PostMessage& post) {
    const datasets::ExportUnit& unit = units[todo[item]];
    const Json record = exporter->WriteUnit(unit, episodes);
    datasets::WriteFileReplacing((markers / (unit.name + ".json")).string(), record.dump() + "\n");
    post(std::to_string(unit.episodes.size()));
  };
  const auto on_message = [&](int, const std::string& message) {
    done += std::stoul(message);
    progress.Update(done);
  };
  common::ProcessParallelFor(todo.size(), jobs, write_unit, on_message);
  const double write_s = wall.seconds();
  const double cpu_s = CpuSeconds() - cpu_start;

  std::vector<Json> records;
  for (const datasets::ExportUnit& unit : units) {
    records.push_back(ReadJson(markers / (unit.name + ".json")));
  }
  exporter->Finish(episodes, units, records);
  const double wall_s = wall.seconds();
  progress.Finish();

  const std::uint64_t bytes = FolderBytes(out_dir);
  const double per_episode = double(bytes) / double(episodes.size());
  std::printf("wiser export: %zu episodes as %s in %s (%.2f GB, %.2f MB per episode)\n",
              episodes.size(), format.c_str(), out_dir.c_str(), bytes / 1e9, per_episode / 1e6);
  if (done > 0) {
    // Wall time moves with whatever else the machine runs; CPU time per
    // episode gives the full set's time on idle cores too.
    const double rate = double(done) / write_s;
    const double cpu_per_episode = cpu_s / double(done);
    std::printf(
        "  wrote %zu episodes in %.1f s (%.1f s with the metadata) on %d workers: %.2f "
        "episodes/s, %.3f CPU s per episode\n"
        "  the full set (%zu episodes): %.1f min at this rate, %.1f min on %d idle cores; "
        "%.1f GB\n",
        done, write_s, wall_s, jobs, rate, cpu_per_episode, kFullSetEpisodes,
        kFullSetEpisodes / rate / 60.0, kFullSetEpisodes * cpu_per_episode / jobs / 60.0, jobs,
        per_episode * kFullSetEpisodes / 1e9);
  } else {
    std::printf("  every unit was already done; wrote the metadata in %.1f s\n", wall_s);
  }
  return 0;
}

}  // namespace wiser::benchmark
