// What a demonstration episode becomes in a LeRobot dataset (v2.1 and v3.0
// alike): the per-frame columns, their `features` entries in meta/info.json,
// the HF datasets schema stored in each Parquet file, and the per-episode
// statistics (LeRobot's compute_episode_stats layout).
//
// Columns (frame t of an episode; docs/datasets.md has the mapping):
//   observation.state     float32[9]  joint_positions[t]
//   observation.velocity  float32[9]  joint_velocities[t]
//   observation.tcp_pose  float32[7]  tcp_pose[t]
//   action                float32[8]  actions[t]
//   next.reward           float32     success[t] (1 when the cube is on the goal after the step)
//   next.success          bool        success[t]
//   next.done             bool        t is the episode's last frame
//   timestamp             float32     t / fps
//   frame_index, episode_index, index, task_index  int64
// and, as videos, observation.images.main and observation.images.wrist.
// Plain functions of their arguments; thread-safe.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "datasets/parquet_writer.h"
#include "datasets/video_writer.h"
#include "tasks/demo_file.h"

namespace wiser::datasets {

inline constexpr const char* kMainVideoKey = "observation.images.main";
inline constexpr const char* kWristVideoKey = "observation.images.wrist";

// The data columns' Parquet schema, in the order above.
std::vector<ParquetColumnSpec> LeRobotColumns();

// Appends the episode's frames as rows. `first_index` is the dataset-wide
// index of its frame 0. Throws std::invalid_argument if a dataset of the
// trajectory has the wrong size.
void AppendLeRobotRows(const tasks::DemoTrajectory& t, std::int64_t episode_index,
                       std::int64_t first_index, std::int64_t task_index,
                       std::vector<ParquetColumn>* columns);

// The "huggingface" key-value metadata of the data files: the HF datasets
// Features of the columns, so `datasets` restores fixed-length Sequences.
std::string LeRobotHfFeaturesJson();

// The "features" object of meta/info.json for frames of the given camera
// sizes; `video_info` holds each camera's "info" object (codec, pix_fmt, ...).
nlohmann::ordered_json LeRobotFeatures(int main_width, int main_height, int wrist_width,
                                       int wrist_height, const nlohmann::ordered_json& video_info);

// The episode's statistics, one {min, max, mean, std, count} per feature, as
// LeRobot's compute_episode_stats lays them out (vectors per dimension,
// scalars as one-element lists, images per channel [3][1][1] in [0, 1] from
// up to 100 evenly spaced frames, downsampled as LeRobot does).
nlohmann::ordered_json LeRobotEpisodeStats(const tasks::DemoTrajectory& t,
                                           std::int64_t episode_index, std::int64_t first_index,
                                           std::int64_t task_index);

// LeRobot's aggregate_stats: the statistics of several episodes together
// (count-weighted means, pooled variances, min of mins, max of maxes).
nlohmann::ordered_json AggregateLeRobotStats(const std::vector<nlohmann::ordered_json>& stats);

// The "info" object of a video feature for one camera's mp4 files.
nlohmann::ordered_json LeRobotVideoInfo(int width, int height, VideoCodec codec);

}  // namespace wiser::datasets
