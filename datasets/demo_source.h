// The demonstrations an export reads: the episodes listed in a `wiser demos`
// folder's index.json, and each episode's values and camera frames from its
// HDF5 file (docs/tasks.md).
//
// Episode order (and so every exported episode index) is fixed by the index:
// the train split's files first, then the test split's, each split's files by
// name, each file's trajectories by group name. A file listed but missing, or
// a trajectory missing from its file, is an error naming both.
//
// Frames are read chunk by chunk with H5Dread_chunk and inflated with
// libdeflate, which is several times faster than HDF5's own zlib filter and
// reads only the two cameras exported. Plain functions; HDF5 calls are not
// thread-safe (Debian's HDF5), so call them from one thread per process.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tasks/demo_file.h"

namespace wiser::datasets {

struct DemoEpisodeRef {
  std::string path;        // the HDF5 file
  std::string file;        // its name, "animal_train.h5"
  std::string group;       // "task_04_start_2"
  std::string category;    // "animal"
  std::string split;       // "train" / "test"
  std::string task_id;     // "train/animal/4"
  std::string instruction;
  std::string outcome;     // "success" / "failure"
  int episode = 0;         // the start index within the task (0..5)
  int frames = 0;
};

// Reads DIR/index.json. Throws std::runtime_error naming the file and what is
// wrong (missing, not JSON, no files, a listed file missing).
std::vector<DemoEpisodeRef> ListDemoEpisodes(const std::string& demos_dir);

// One episode with the main and wrist camera frames (DemoTrajectory's other
// image buffers stay empty; with `cameras` false, all of them, which reads a
// small fraction of the file). Throws std::runtime_error naming file and
// group.
tasks::DemoTrajectory ReadDemoEpisode(const DemoEpisodeRef& ref, bool cameras = true);

}  // namespace wiser::datasets
