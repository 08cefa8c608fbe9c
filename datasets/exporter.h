// Dataset exporters: one class per format behind one interface, chosen by
// name (`wiser export --format NAME`); each class lives in its format's .cc
// file, made by that file's factory (lerobot_v21.h, lerobot_v30.h, rlds.h).
//
// An export is cut into units of work, each a set of episodes whose files no
// other unit touches (LeRobot v2.1 and v3.0: one episode; RLDS: one TFRecord
// shard).
// A unit is written by WriteUnit, on any worker process, and returns its
// record (JSON: lengths, statistics, sizes) that the caller stores as the
// unit's done-marker; Finish then writes the dataset-wide files from every
// record. So an interrupted export keeps its finished units and a resumed one
// gives the same files. Exporters hold only their options: const and safe to
// use from forked workers.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "datasets/demo_source.h"
#include "datasets/video_writer.h"

namespace wiser::datasets {

constexpr int kFps = 20;  // control rate of every episode (docs/simulation.md)

struct ExportOptions {
  std::string out_dir;
  // The export's own state (markers, staged files), OUT/.wiser-export.
  std::string work_dir;
  VideoCodec codec = VideoCodec::kH264;  // LeRobot videos
  int gop = 2;                           // keyframe interval of the videos (LeRobot's default)
  int episodes_per_shard = 16;           // RLDS TFRecord shards
  // LeRobot v3.0: a data or video file is closed before an episode would take
  // it to this size (MiB; LeRobot's DEFAULT_DATA_FILE_SIZE_IN_MB and
  // DEFAULT_VIDEO_FILE_SIZE_IN_MB).
  double data_file_mb = 100;
  double video_file_mb = 200;
};

struct ExportUnit {
  std::string name;                   // "episode_000012", "train-00003"
  std::vector<std::size_t> episodes;  // indices into the episode list, ascending
};

using Json = nlohmann::ordered_json;
using Episodes = std::vector<DemoEpisodeRef>;

class DatasetExporter {
 public:
  explicit DatasetExporter(ExportOptions options) : options_(std::move(options)) {}
  virtual ~DatasetExporter() = default;
  // The units, in order; together they hold every episode once.
  virtual std::vector<ExportUnit> Plan(const Episodes& episodes) const = 0;
  // Writes the unit's files under out_dir; returns its record. Throws
  // std::runtime_error naming the file on any failure (no partial file is
  // left under its final name).
  virtual Json WriteUnit(const ExportUnit& unit, const Episodes& episodes) const = 0;
  // Writes the dataset-wide files from the records of all units (in Plan's
  // order).
  virtual void Finish(const Episodes& episodes, const std::vector<ExportUnit>& units,
                      const std::vector<Json>& records) const = 0;

 protected:
  ExportOptions options_;
};

// The formats `wiser export` offers.
const std::vector<std::string>& ExportFormats();
// Throws std::invalid_argument naming the format and the valid ones.
std::unique_ptr<DatasetExporter> MakeExporter(const std::string& format,
                                              const ExportOptions& options);

// Writes `bytes` to a temporary file beside `path` and renames it over
// `path` (no fsync: an interrupted export is redone from its markers, and the
// markers are written after the files they vouch for). Throws
// std::runtime_error naming the path.
void WriteFileReplacing(const std::string& path, const std::string& bytes);

}  // namespace wiser::datasets
