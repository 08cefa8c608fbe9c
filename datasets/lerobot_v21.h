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

}  // namespace wiser::datasets
