// LeRobot v3.0: consecutive episodes share data and video files
// (lerobot_v30.h). The facts of the layout are LeRobot's own
// (src/lerobot/datasets/utils.py, dataset_metadata.py and
// scripts/convert_dataset_v21_to_v30.py): the path templates, the column
// names of meta/episodes, the chunk size and the file size limits.
#include "datasets/lerobot_v30.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>

#include "datasets/lerobot_features.h"
#include "datasets/lerobot_v21.h"

namespace wiser::datasets {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kChunkSize = 1000;  // files per chunk (DEFAULT_CHUNK_SIZE)
constexpr double kMiB = 1024.0 * 1024.0;   // LeRobot's "MB" (get_file_size_in_mb)
const char* const kVideoKeys[] = {kMainVideoKey, kWristVideoKey};  // sorted, as LeRobot orders them

// A file's place: chunk-{chunk:03d}/file-{file:03d}.
struct FileIndex {
  std::int64_t chunk = 0, file = 0;
  // LeRobot's update_chunk_file_indices.
  void Next() {
    if (file == kChunkSize - 1) {
      file = 0;
      ++chunk;
    } else {
      ++file;
    }
  }
};

std::string ChunkFile(const std::string& folder, FileIndex at, const char* extension) {
  char name[64];
  std::snprintf(name, sizeof name, "/chunk-%03lld/file-%03lld", static_cast<long long>(at.chunk),
                static_cast<long long>(at.file));
  return folder + name + extension;
}

std::string SegmentPath(const ExportOptions& options, const char* key, std::size_t episode) {
  char name[64];
  std::snprintf(name, sizeof name, "/episode_%06zu.mp4", episode);
  return (fs::path(options.work_dir) / "segments" / key).string() + name;
}

// Splits items of the given sizes into consecutive files as LeRobot does: a
// new file before an item would take the current one to `limit` bytes (a
// file holds at least one item).
template <typename SizeOf>
std::vector<std::vector<std::size_t>> CutIntoFiles(std::size_t count, double limit, SizeOf size_of) {
  std::vector<std::vector<std::size_t>> files;
  double size = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double bytes = size_of(i);
    if (files.empty() || size + bytes >= limit) {
      files.emplace_back();
      size = 0;
    }
    files.back().push_back(i);
    size += bytes;
  }
  return files;
}

// The shape and the row-major values of a JSON number or nested array.
void Flatten(const Json& v, std::vector<double>* values, std::vector<std::size_t>* shape,
             std::size_t depth = 0) {
  if (!v.is_array()) {
    values->push_back(v.get<double>());
    return;
  }
  if (shape->size() == depth) shape->push_back(v.size());
  for (const Json& x : v) Flatten(x, values, shape, depth + 1);
}

std::vector<ParquetColumn> Columns(const std::vector<ParquetColumnSpec>& specs) {
  std::vector<ParquetColumn> columns;
  columns.reserve(specs.size());
  for (const ParquetColumnSpec& s : specs) columns.emplace_back(s);
  return columns;
}

// pandas' "pandas" key-value metadata for a frame with the int64 column
// task_index and the string index "task", as pyarrow writes it, so that
// pd.read_parquet (LeRobot's load_tasks) restores the index.
std::string TasksPandasMetadata() {
  const Json columns = Json::array(
      {Json{{"name", "task_index"}, {"field_name", "task_index"}, {"pandas_type", "int64"},
            {"numpy_type", "int64"}, {"metadata", nullptr}},
       Json{{"name", "task"}, {"field_name", "task"}, {"pandas_type", "unicode"},
            {"numpy_type", "object"}, {"metadata", nullptr}}});
  const Json column_indexes = Json::array(
      {Json{{"name", nullptr}, {"field_name", nullptr}, {"pandas_type", "unicode"},
            {"numpy_type", "object"}, {"metadata", {{"encoding", "UTF-8"}}}}});
  return Json{{"index_columns", Json::array({"task"})},
              {"column_indexes", column_indexes},
              {"columns", columns},
              {"attributes", Json::object()},
              {"creator", {{"library", "wiser export"}}}}
      .dump();
}

// A size limit as info.json gives it: an integer where it is one (LeRobot's
// type), else the fraction.
Json Megabytes(double mb) {
  if (mb == std::floor(mb) && mb < 1e15) return static_cast<std::int64_t>(mb);
  return mb;
}

class LeRobotV30Exporter : public DatasetExporter {
 public:
  using DatasetExporter::DatasetExporter;

  std::vector<ExportUnit> Plan(const Episodes& episodes) const override {
    std::vector<ExportUnit> units(episodes.size());
    for (std::size_t i = 0; i < units.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "episode_%06zu", i);
      units[i] = {name, {i}};
    }
    return units;
  }

  Json WriteUnit(const ExportUnit& unit, const Episodes& episodes) const override {
    const std::size_t i = unit.episodes.at(0);
    tasks::DemoTrajectory t;
    return LeRobotEncodeEpisode(episodes, i, SegmentPath(options_, kMainVideoKey, i),
                                SegmentPath(options_, kWristVideoKey, i), options_, &t);
  }

  void Finish(const Episodes& episodes, const std::vector<ExportUnit>& units,
              const std::vector<Json>& records) const override {
    (void)units;
    const fs::path out(options_.out_dir);
    const std::size_t n = episodes.size();
    const LeRobotCameras cameras = LeRobotCheckCameras(records, options_.codec);
    const std::vector<std::int64_t> first = LeRobotFirstIndices(episodes);
    const auto task_indices = LeRobotTaskIndices(episodes);

    // Where each episode's frames and videos went.
    std::vector<FileIndex> data_at(n);
    std::vector<std::map<std::string, FileIndex>> video_at(n);
    std::vector<std::map<std::string, std::pair<double, double>>> timestamps(n);

    WriteDataFiles(episodes, first, task_indices, &data_at);
    for (const char* key : kVideoKeys) {
      WriteVideoFiles(key, episodes, records, &video_at, &timestamps);
    }

    fs::create_directories(out / "meta" / "episodes" / "chunk-000");
    WriteEpisodes(episodes, records, first, data_at, video_at, timestamps);
    WriteTasks(episodes);

    std::vector<Json> stats;
    std::int64_t frames = 0;
    for (std::size_t i = 0; i < n; ++i) {
      stats.push_back(records.at(i).at("stats"));
      frames += episodes[i].frames;
    }
    Json features = LeRobotFeatures(cameras.main_width, cameras.main_height, cameras.wrist_width,
                                    cameras.wrist_height, cameras.video_info);
    // v3.0 gives every feature but the videos (whose info holds it) its fps.
    for (auto& [key, feature] : features.items()) {
      if (feature.at("dtype") != "video") feature["fps"] = kFps;
    }
    Json info{{"codebase_version", "v3.0"},
              {"robot_type", "panda"},
              {"total_episodes", n},
              {"total_frames", frames},
              {"total_tasks", task_indices.size()},
              {"chunks_size", kChunkSize},
              {"data_files_size_in_mb", Megabytes(options_.data_file_mb)},
              {"video_files_size_in_mb", Megabytes(options_.video_file_mb)},
              {"fps", kFps},
              {"splits", LeRobotSplits(episodes)},
              {"data_path", "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"},
              {"video_path",
               "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"},
              {"features", features}};
    WriteFileReplacing((out / "meta" / "stats.json").string(),
                       AggregateLeRobotStats(stats).dump(4) + "\n");
    WriteFileReplacing((out / "meta" / "info.json").string(), info.dump(4) + "\n");
  }

 private:
  // The data files, rewritten every time (the vectors are read again from
  // HDF5: a small part of each file).
  void WriteDataFiles(const Episodes& episodes, const std::vector<std::int64_t>& first,
                      const std::map<std::string, std::int64_t>& task_indices,
                      std::vector<FileIndex>* data_at) const {
    const std::string folder = (fs::path(options_.out_dir) / "data").string();
    const std::vector<std::pair<std::string, std::string>> metadata = {
        {"huggingface", LeRobotHfFeaturesJson()}};
    const std::vector<ParquetColumnSpec> specs = LeRobotColumns();
    const double limit = options_.data_file_mb * kMiB;
    FileIndex at;
    std::unique_ptr<ParquetFileWriter> writer;
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      const tasks::DemoTrajectory t = ReadDemoEpisode(episodes[i], false);
      std::vector<ParquetColumn> columns = Columns(specs);
      AppendLeRobotRows(t, static_cast<std::int64_t>(i), first[i],
                        task_indices.at(episodes[i].instruction), &columns);
      double bytes = 0;
      for (const ParquetColumn& c : columns) bytes += static_cast<double>(c.bytes());
      if (writer != nullptr && static_cast<double>(writer->bytes()) + bytes >= limit) {
        writer->Close(metadata);
        writer.reset();
        at.Next();
      }
      if (writer == nullptr) {
        const std::string path = ChunkFile(folder, at, ".parquet");
        fs::create_directories(fs::path(path).parent_path());
        writer = std::make_unique<ParquetFileWriter>(path, specs);
      }
      writer->WriteRowGroup(columns);  // one row group per episode, as LeRobot writes them
      (*data_at)[i] = at;
    }
    if (writer != nullptr) writer->Close(metadata);
  }

  // One camera's video files: each the segments of its episodes joined.
  void WriteVideoFiles(const char* key, const Episodes& episodes, const std::vector<Json>& records,
                       std::vector<std::map<std::string, FileIndex>>* video_at,
                       std::vector<std::map<std::string, std::pair<double, double>>>* timestamps)
      const {
    const std::string folder = (fs::path(options_.out_dir) / "videos" / key).string();
    const auto files = CutIntoFiles(episodes.size(), options_.video_file_mb * kMiB,
                                    [&](std::size_t i) {
                                      return records.at(i).at("video_bytes").at(key).get<double>();
                                    });
    FileIndex at;
    for (std::size_t f = 0; f < files.size(); ++f, at.Next()) {
      std::int64_t frames_before = 0;
      for (std::size_t i : files[f]) {
        (*video_at)[i][key] = at;
        (*timestamps)[i][key] = {double(frames_before) / kFps,
                                 double(frames_before + episodes[i].frames) / kFps};
        frames_before += episodes[i].frames;
      }
      const std::string path = ChunkFile(folder, at, ".mp4");
      if (fs::exists(path)) continue;  // written whole by an earlier run of this export
      std::vector<std::string> segments;
      for (std::size_t i : files[f]) segments.push_back(SegmentPath(options_, key, i));
      fs::create_directories(fs::path(path).parent_path());
      const std::vector<std::int64_t> counts = ConcatenateVideos(segments, path, kFps);
      for (std::size_t k = 0; k < counts.size(); ++k) {
        if (counts[k] != episodes[files[f][k]].frames) {
          fs::remove(path);
          throw std::runtime_error("export: " + segments[k] + " holds " +
                                   std::to_string(counts[k]) + " frames; its episode has " +
                                   std::to_string(episodes[files[f][k]].frames));
        }
      }
      for (const std::string& s : segments) fs::remove(s);
    }
  }

  // meta/episodes/chunk-000/file-000.parquet: LeRobot's columns (where the
  // episode is, its tasks and length, its statistics flattened as
  // stats/FEATURE/STAT) and ours (split, category, task id, start, outcome,
  // source), in the order LeRobot's converter writes them.
  void WriteEpisodes(const Episodes& episodes, const std::vector<Json>& records,
                     const std::vector<std::int64_t>& first, const std::vector<FileIndex>& data_at,
                     const std::vector<std::map<std::string, FileIndex>>& video_at,
                     const std::vector<std::map<std::string, std::pair<double, double>>>&
                         timestamps) const {
    std::vector<ParquetColumnSpec> specs;
    auto add = [&](const std::string& name, ParquetType type, bool list = false, int depth = 1) {
      specs.push_back({name, type, list, depth});
    };
    add("episode_index", ParquetType::kInt64);
    add("data/chunk_index", ParquetType::kInt64);
    add("data/file_index", ParquetType::kInt64);
    add("dataset_from_index", ParquetType::kInt64);
    add("dataset_to_index", ParquetType::kInt64);
    for (const char* key : kVideoKeys) {
      const std::string prefix = std::string("videos/") + key + "/";
      add(prefix + "chunk_index", ParquetType::kInt64);
      add(prefix + "file_index", ParquetType::kInt64);
      add(prefix + "from_timestamp", ParquetType::kDouble);
      add(prefix + "to_timestamp", ParquetType::kDouble);
    }
    add("tasks", ParquetType::kString, true);
    add("length", ParquetType::kInt64);
    for (const char* name : {"split", "category", "task_id"}) add(name, ParquetType::kString);
    add("start", ParquetType::kInt64);
    for (const char* name : {"outcome", "source"}) add(name, ParquetType::kString);
    const std::size_t first_stat = specs.size();
    const Json& stats0 = records.at(0).at("stats");
    for (const auto& [feature, stats] : stats0.items()) {
      for (const char* stat : {"min", "max", "mean", "std"}) {
        std::vector<double> values;
        std::vector<std::size_t> shape;
        Flatten(stats.at(stat), &values, &shape);
        add("stats/" + feature + "/" + stat, ParquetType::kDouble, true,
            static_cast<int>(shape.size()));
      }
      add("stats/" + feature + "/count", ParquetType::kInt64, true);
    }
    add("meta/episodes/chunk_index", ParquetType::kInt64);
    add("meta/episodes/file_index", ParquetType::kInt64);

    const std::string path =
        ChunkFile((fs::path(options_.out_dir) / "meta" / "episodes").string(), FileIndex{},
                  ".parquet");
    ParquetFileWriter writer(path, specs);
    std::vector<ParquetColumn> columns = writer.NewColumns();
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      const DemoEpisodeRef& e = episodes[i];
      std::size_t c = 0;
      columns[c++].AddInt64(static_cast<std::int64_t>(i));
      columns[c++].AddInt64(data_at[i].chunk);
      columns[c++].AddInt64(data_at[i].file);
      columns[c++].AddInt64(first[i]);
      columns[c++].AddInt64(first[i] + e.frames);
      for (const char* key : kVideoKeys) {
        columns[c++].AddInt64(video_at[i].at(key).chunk);
        columns[c++].AddInt64(video_at[i].at(key).file);
        columns[c++].AddDouble(timestamps[i].at(key).first);
        columns[c++].AddDouble(timestamps[i].at(key).second);
      }
      columns[c++].AddStringList({e.instruction});
      columns[c++].AddInt64(e.frames);
      columns[c++].AddString(e.split);
      columns[c++].AddString(e.category);
      columns[c++].AddString(e.task_id);
      columns[c++].AddInt64(e.episode);
      columns[c++].AddString(e.outcome);
      columns[c++].AddString(e.file + ":" + e.group);
      if (c != first_stat) throw std::logic_error("export: episodes columns out of step");
      const Json& stats = records.at(i).at("stats");
      for (const auto& [feature, ignored] : stats0.items()) {
        const Json& s = stats.at(feature);
        for (const char* stat : {"min", "max", "mean", "std"}) {
          std::vector<double> values;
          std::vector<std::size_t> shape;
          Flatten(s.at(stat), &values, &shape);
          columns[c++].AddDoubleTensor(values.data(), shape);
        }
        std::vector<std::int64_t> count;
        for (const Json& x : s.at("count")) count.push_back(x.get<std::int64_t>());
        columns[c++].AddInt64List(count.data(), count.size());
      }
      columns[c++].AddInt64(0);  // one episodes file (LeRobot's converter writes one too)
      columns[c++].AddInt64(0);
    }
    writer.WriteRowGroup(columns);
    writer.Close({});
  }

  // meta/tasks.parquet: task_index and the instruction, in task-index order.
  void WriteTasks(const Episodes& episodes) const {
    const std::vector<std::string> tasks = LeRobotTasks(episodes);
    ParquetFileWriter writer((fs::path(options_.out_dir) / "meta" / "tasks.parquet").string(),
                             {{"task_index", ParquetType::kInt64}, {"task", ParquetType::kString}});
    std::vector<ParquetColumn> columns = writer.NewColumns();
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      columns[0].AddInt64(static_cast<std::int64_t>(k));
      columns[1].AddString(tasks[k]);
    }
    writer.WriteRowGroup(columns);
    writer.Close({{"pandas", TasksPandasMetadata()}});
  }
};

}  // namespace

std::unique_ptr<DatasetExporter> MakeLeRobotV30Exporter(const ExportOptions& options) {
  return std::make_unique<LeRobotV30Exporter>(options);
}

}  // namespace wiser::datasets
