// The LeRobot v2.1 exporter (`wiser export --format lerobot-v2.1`): one unit
// per episode, its Parquet file and two mp4 files; Finish writes meta/.
// Layout in lerobot_v21.cc and docs/datasets.md. Helpers shared with the
// v3.0 exporter are declared here too.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "datasets/exporter.h"

namespace wiser::datasets {

std::unique_ptr<DatasetExporter> MakeLeRobotV21Exporter(const ExportOptions& options);

// Task index of each instruction: in order of first appearance.
std::map<std::string, std::int64_t> LeRobotTaskIndices(const std::vector<DemoEpisodeRef>& episodes);
// Dataset-wide index of each episode's first frame.
std::vector<std::int64_t> LeRobotFirstIndices(const std::vector<DemoEpisodeRef>& episodes);
// info.json "splits": {"train": "0:1728", "test": "1728:2016"} (episode ranges).
nlohmann::ordered_json LeRobotSplits(const std::vector<DemoEpisodeRef>& episodes);
// An episodes.jsonl line: LeRobot's keys plus where the episode came from.
nlohmann::ordered_json LeRobotEpisodeEntry(const DemoEpisodeRef& episode, std::size_t index);
// The instructions in task-index order.
std::vector<std::string> LeRobotTasks(const std::vector<DemoEpisodeRef>& episodes);

// Reads episode i (into *trajectory) and encodes its two cameras to the given
// mp4 paths; returns its record: LeRobotEpisodeEntry plus "cameras" (each
// camera's [width, height]), "stats" (LeRobotEpisodeStats) and "video_bytes"
// (each mp4's size). Throws std::runtime_error naming the file.
nlohmann::ordered_json LeRobotEncodeEpisode(const std::vector<DemoEpisodeRef>& episodes,
                                            std::size_t i, const std::string& main_path,
                                            const std::string& wrist_path,
                                            const ExportOptions& options,
                                            tasks::DemoTrajectory* trajectory);

// The camera sizes every record shares and their info.json video info.
struct LeRobotCameras {
  int main_width = 0, main_height = 0, wrist_width = 0, wrist_height = 0;
  nlohmann::ordered_json video_info;  // {video_key: LeRobotVideoInfo}
};
// Throws std::runtime_error naming an episode whose cameras differ from the
// first's (one LeRobot dataset has one size per camera).
LeRobotCameras LeRobotCheckCameras(const std::vector<nlohmann::ordered_json>& records,
                                   VideoCodec codec);

}  // namespace wiser::datasets
