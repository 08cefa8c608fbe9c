// The LeRobot v3.0 exporter (`wiser export --format lerobot-v3`): the
// file-based layout that LeRobot v0.4 and later read, many episodes per file.
//
//   meta/info.json                               codebase_version "v3.0", fps, features,
//                                                splits, path templates, file sizes
//   meta/stats.json                              the episodes' statistics aggregated
//   meta/tasks.parquet                           task_index, task (the pandas index)
//   meta/episodes/chunk-000/file-000.parquet     one row per episode: where its frames are,
//                                                its video timestamps, its statistics
//   data/chunk-{c:03d}/file-{f:03d}.parquet      the frames of consecutive episodes, one
//                                                row group per episode
//   videos/{video_key}/chunk-{c:03d}/file-{f:03d}.mp4   those episodes' frames one after
//                                                another
//
// A unit is one episode: its two cameras encoded to mp4 segments under
// OUT/.wiser-export/segments/ and its record. Finish cuts the episodes into
// files as LeRobot's writer does (a file is closed before an episode would
// take it to data_file_mb or video_file_mb; 1000 files per chunk), joins each
// video file's segments without re-encoding (ConcatenateVideos), writes the
// data files from the HDF5 vectors, then the metadata. Every file is written
// under a temporary name and renamed. A video file already in place is kept
// when an export resumes (its segments are deleted once it is written); the
// other files are written again, to the same bytes. Layout and field mapping
// in docs/datasets.md.
#pragma once

#include "datasets/exporter.h"

namespace wiser::datasets {

std::unique_ptr<DatasetExporter> MakeLeRobotV30Exporter(const ExportOptions& options);

}  // namespace wiser::datasets
