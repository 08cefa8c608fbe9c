// LeRobot v2.1: one Parquet file and one mp4 per camera for each episode,
// JSON Lines metadata (docs/datasets.md).
//
//   meta/info.json              codebase_version "v2.1", fps, features, splits, paths
//   meta/episodes.jsonl         {episode_index, tasks, length, + split, category, task_id, ...}
//   meta/tasks.jsonl            {task_index, task}
//   meta/episodes_stats.jsonl   {episode_index, stats}
//   meta/stats.json             the episodes' statistics aggregated
//   data/chunk-{c:03d}/episode_{e:06d}.parquet
//   videos/chunk-{c:03d}/{video_key}/episode_{e:06d}.mp4
// with 1000 episodes per chunk, as LeRobot's DEFAULT_CHUNK_SIZE.
#include "datasets/lerobot_v21.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "datasets/lerobot_features.h"

namespace wiser::datasets {
namespace {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr std::size_t kChunkSize = 1000;

// `pattern` with up to two size_t arguments (unused ones are ignored).
std::string Formatted(const char* pattern, std::size_t a, std::size_t b) {
  char text[128];
  std::snprintf(text, sizeof text, pattern, a, b);
  return text;
}

std::string DataPath(std::size_t episode) {
  return Formatted("data/chunk-%03zu/episode_%06zu.parquet", episode / kChunkSize, episode);
}

std::string VideoPath(const std::string& key, std::size_t episode) {
  char text[200];
  std::snprintf(text, sizeof text, "videos/chunk-%03zu/%s/episode_%06zu.mp4", episode / kChunkSize,
                key.c_str(), episode);
  return text;
}

void EncodeVideo(const std::string& path, const std::vector<std::uint8_t>& frames, int count,
                 int width, int height, const ExportOptions& options) {
  fs::create_directories(fs::path(path).parent_path());
  VideoWriter video(path, width, height, kFps, options.codec, options.gop);
  const std::size_t frame_bytes = static_cast<std::size_t>(width) * height * 3;
  for (int f = 0; f < count; ++f) video.AddFrame(frames.data() + f * frame_bytes);
  video.Close();
}

}  // namespace

Json LeRobotEncodeEpisode(const std::vector<DemoEpisodeRef>& episodes, std::size_t i,
                          const std::string& main_path, const std::string& wrist_path,
                          const ExportOptions& options, tasks::DemoTrajectory* trajectory) {
  const DemoEpisodeRef& ref = episodes.at(i);
  *trajectory = ReadDemoEpisode(ref);
  const tasks::DemoTrajectory& t = *trajectory;
  const std::int64_t task_index = LeRobotTaskIndices(episodes).at(ref.instruction);
  const std::int64_t first_index = LeRobotFirstIndices(episodes)[i];
  EncodeVideo(main_path, t.main_rgb, t.frames, t.main_width, t.main_height, options);
  EncodeVideo(wrist_path, t.wrist_rgb, t.frames, t.wrist_width, t.wrist_height, options);
  Json record = LeRobotEpisodeEntry(ref, i);
  record["cameras"] = Json{{kMainVideoKey, {t.main_width, t.main_height}},
                           {kWristVideoKey, {t.wrist_width, t.wrist_height}}};
  record["stats"] = LeRobotEpisodeStats(t, static_cast<std::int64_t>(i), first_index, task_index);
  record["video_bytes"] = Json{{kMainVideoKey, fs::file_size(main_path)},
                               {kWristVideoKey, fs::file_size(wrist_path)}};
  return record;
}

LeRobotCameras LeRobotCheckCameras(const std::vector<Json>& records, VideoCodec codec) {
  const Json& cameras = records.at(0).at("cameras");
  for (const Json& r : records) {
    if (r.at("cameras") != cameras) {
      throw std::runtime_error("export: episode " + r.at("source").get<std::string>() +
                               " has other camera sizes than " +
                               records[0].at("source").get<std::string>() +
                               "; one LeRobot dataset has one size per camera");
    }
  }
  LeRobotCameras out;
  out.main_width = cameras[kMainVideoKey][0];
  out.main_height = cameras[kMainVideoKey][1];
  out.wrist_width = cameras[kWristVideoKey][0];
  out.wrist_height = cameras[kWristVideoKey][1];
  out.video_info =
      Json{{kMainVideoKey, LeRobotVideoInfo(out.main_width, out.main_height, codec)},
           {kWristVideoKey, LeRobotVideoInfo(out.wrist_width, out.wrist_height, codec)}};
  return out;
}

std::vector<std::string> LeRobotTasks(const std::vector<DemoEpisodeRef>& episodes) {
  const auto task_indices = LeRobotTaskIndices(episodes);
  std::vector<std::string> tasks(task_indices.size());
  for (const auto& [task, index] : task_indices) tasks[static_cast<std::size_t>(index)] = task;
  return tasks;
}

std::map<std::string, std::int64_t> LeRobotTaskIndices(const std::vector<DemoEpisodeRef>& episodes) {
  std::map<std::string, std::int64_t> tasks;
  for (const DemoEpisodeRef& e : episodes) {
    tasks.emplace(e.instruction, static_cast<std::int64_t>(tasks.size()));
  }
  return tasks;
}

std::vector<std::int64_t> LeRobotFirstIndices(const std::vector<DemoEpisodeRef>& episodes) {
  std::vector<std::int64_t> first(episodes.size());
  std::int64_t index = 0;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    first[i] = index;
    index += episodes[i].frames;
  }
  return first;
}

Json LeRobotSplits(const std::vector<DemoEpisodeRef>& episodes) {
  Json splits = Json::object();
  std::size_t begin = 0;
  for (std::size_t i = 1; i <= episodes.size(); ++i) {
    if (i == episodes.size() || episodes[i].split != episodes[begin].split) {
      splits[episodes[begin].split] = std::to_string(begin) + ":" + std::to_string(i);
      begin = i;
    }
  }
  return splits;
}

Json LeRobotEpisodeEntry(const DemoEpisodeRef& e, std::size_t index) {
  return Json{{"episode_index", index},     {"tasks", Json::array({e.instruction})},
              {"length", e.frames},         {"split", e.split},
              {"category", e.category},     {"task_id", e.task_id},
              {"start", e.episode},         {"outcome", e.outcome},
              {"source", e.file + ":" + e.group}};
}

namespace {

// One unit per episode: its Parquet file and its two videos.
class LeRobotV21Exporter : public DatasetExporter {
 public:
  using DatasetExporter::DatasetExporter;

  std::vector<ExportUnit> Plan(const Episodes& episodes) const override {
    std::vector<ExportUnit> units(episodes.size());
    for (std::size_t i = 0; i < units.size(); ++i) units[i] = {Formatted("episode_%06zu", i, 0), {i}};
    return units;
  }

  Json WriteUnit(const ExportUnit& unit, const Episodes& episodes) const override {
    const std::size_t i = unit.episodes.at(0);
    const fs::path out(options_.out_dir);
    const std::string main_path = (out / VideoPath(kMainVideoKey, i)).string();
    const std::string wrist_path = (out / VideoPath(kWristVideoKey, i)).string();
    tasks::DemoTrajectory t;
    Json record = LeRobotEncodeEpisode(episodes, i, main_path, wrist_path, options_, &t);

    const std::string data_path = (out / DataPath(i)).string();
    fs::create_directories(fs::path(data_path).parent_path());
    ParquetFileWriter parquet(data_path, LeRobotColumns());
    std::vector<ParquetColumn> columns = parquet.NewColumns();
    AppendLeRobotRows(t, static_cast<std::int64_t>(i), LeRobotFirstIndices(episodes)[i],
                      LeRobotTaskIndices(episodes).at(episodes[i].instruction), &columns);
    parquet.WriteRowGroup(columns);
    parquet.Close({{"huggingface", LeRobotHfFeaturesJson()}});
    record["bytes"] = fs::file_size(data_path) + fs::file_size(main_path) + fs::file_size(wrist_path);
    return record;
  }

  void Finish(const Episodes& episodes, const std::vector<ExportUnit>& units,
                const std::vector<Json>& records) const override {
    (void)units;
    const fs::path meta = fs::path(options_.out_dir) / "meta";
    fs::create_directories(meta);
    std::string episodes_jsonl, stats_jsonl, tasks_jsonl;
    std::vector<Json> stats;
    std::int64_t frames = 0;
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      episodes_jsonl += LeRobotEpisodeEntry(episodes[i], i).dump() + "\n";
      const Json& s = records.at(i).at("stats");
      stats_jsonl += Json{{"episode_index", i}, {"stats", s}}.dump() + "\n";
      stats.push_back(s);
      frames += episodes[i].frames;
    }
    const std::vector<std::string> tasks = LeRobotTasks(episodes);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      tasks_jsonl += Json{{"task_index", k}, {"task", tasks[k]}}.dump() + "\n";
    }
    const LeRobotCameras cameras = LeRobotCheckCameras(records, options_.codec);
    Json info{{"codebase_version", "v2.1"},
              {"robot_type", "panda"},
              {"total_episodes", episodes.size()},
              {"total_frames", frames},
              {"total_tasks", tasks.size()},
              {"total_videos", 2 * episodes.size()},
              {"total_chunks", (episodes.size() + kChunkSize - 1) / kChunkSize},
              {"chunks_size", kChunkSize},
              {"fps", kFps},
              {"splits", LeRobotSplits(episodes)},
              {"data_path", "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"},
              {"video_path",
               "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"},
              {"features", LeRobotFeatures(cameras.main_width, cameras.main_height,
                                           cameras.wrist_width, cameras.wrist_height,
                                           cameras.video_info)}};
    WriteFileReplacing((meta / "episodes.jsonl").string(), episodes_jsonl);
    WriteFileReplacing((meta / "episodes_stats.jsonl").string(), stats_jsonl);
    WriteFileReplacing((meta / "tasks.jsonl").string(), tasks_jsonl);
    WriteFileReplacing((meta / "stats.json").string(), AggregateLeRobotStats(stats).dump(4) + "\n");
    WriteFileReplacing((meta / "info.json").string(), info.dump(4) + "\n");
  }
};

}  // namespace

std::unique_ptr<DatasetExporter> MakeLeRobotV21Exporter(const ExportOptions& options) {
  return std::make_unique<LeRobotV21Exporter>(options);
}

}  // namespace wiser::datasets
