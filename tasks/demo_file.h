// HDF5 files of demonstration trajectories: one file per (category, split).
//
// Layout (see docs/tasks.md): file attributes schema_version, category,
// split, catalog_version, wiser_version; one group per trajectory, named
// "task_{index:02d}_start_{episode}", with per-frame datasets (frame t = the
// observation before action t):
//   main_rgb            uint8   [T, 224, 448, 3]
//   wrist_rgb           uint8   [T, H, W, 3]
//   main_robot_only_rgb uint8   [T, 224, 448, 3]  robot alone on black
//   main_segmentation   uint16  [T, 224, 448]     ids as in segments (file attribute)
//   joint_positions     float64 [T, 9]
//   joint_velocities    float64 [T, 9]
//   actions             float64 [T, A]            exactly what was executed (A = 8 on the
//                                                 Panda, 7 on the xArm6)
//   tcp_pose            float64 [T, 7]            x, y, z, qw, qx, qy, qz (before the step:
//                                                 the TCP of joint_positions[t], shown in frame t)
//   grasp, reach, success  uint8 [T]              metrics after each step
// and attributes task_id, instruction, seed, episode, outcome ("success" /
// "failure"), start_joint_positions (float64[9]), final_state_hash (hex),
// physics_version (int; files without it were made with version 1).
// Image datasets are chunked per frame and deflate-compressed (uint16 ones
// byte-shuffled first): the standard HDF5 filters, so any HDF5 reader
// (h5py, HDFView) decodes them. main_robot_only_rgb, mostly black, is
// chunked in tiles of kRobotOnlyTile pixels instead, and its all-black tiles
// are not stored: HDF5 reads a chunk that was never written as the dataset's
// fill value, 0. The chunks are compressed by CompressDemoImages, which needs
// no HDF5 and so runs in parallel on the workers' threads, and written as
// they are (H5Dwrite_chunk).
//
// DemoFileWriter writes to "<path>.partial" and renames to <path> only in
// Commit(), so an interrupted write never leaves a file that looks complete.
// Not thread-safe: Debian's HDF5 is built without thread safety, so callers
// serialise all HDF5 calls (one writer at a time per process).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tasks/catalog.h"

namespace wiser::tasks {

struct DemoTrajectory {
  TaskId id;
  int episode = 0;
  std::uint64_t seed = 0;
  std::string instruction;
  bool success = false;
  std::vector<double> start_joint_positions;  // 9
  std::string final_state_hash;               // 16 hex digits
  int physics_version = 0;                    // the simulator's (scenes/world.h)
  // The robot that demonstrated (scenes/robot.h) and its action width: 8 on
  // the Panda, 7 on the xArm6. Files store a "robot" attribute only for a
  // robot other than the Panda (files from before it are the Panda's).
  std::string robot = "panda";
  int action_size = 8;
  int frames = 0;
  int main_width = 0, main_height = 0, wrist_width = 0, wrist_height = 0;
  std::vector<std::uint8_t> main_rgb, wrist_rgb, main_robot_only_rgb;
  std::vector<std::uint16_t> main_segmentation;
  std::vector<double> joint_positions, joint_velocities, actions, tcp_pose;
  std::vector<std::uint8_t> grasp, reach, success_flags;

  std::string GroupName() const;  // task_04_start_2
};

// Tile of the robot-only dataset's chunks, rows x columns of pixels (when
// they divide the image; otherwise its chunks are whole frames). At 448 x 224
// about a quarter of the tiles show part of the robot.
inline constexpr int kRobotOnlyTileRows = 56;
inline constexpr int kRobotOnlyTileCols = 64;

// A trajectory's image frames as the file stores them: one zlib stream per
// chunk, per image dataset, in the order DemoFileWriter writes them.
struct CompressedDemoImages {
  struct Dataset {
    // Chunk shape in pixels; a chunk is a whole frame when it is the image's.
    int tile_rows = 0, tile_cols = 0;
    // Frame by frame, each frame's tiles row by row; an empty stream is a
    // tile of zeros, which is not written.
    std::vector<std::vector<std::uint8_t>> chunks;
  };
  Dataset main_rgb, wrist_rgb, main_robot_only_rgb, main_segmentation;
};

// Compresses the image datasets of `trajectory` (libdeflate, level 2).
// Thread-safe; deterministic (same images give the same bytes). Throws
// std::invalid_argument if an image buffer does not hold frames x size.
CompressedDemoImages CompressDemoImages(const DemoTrajectory& trajectory);

struct DemoFileInfo {
  std::string category;
  Split split = Split::kTrain;
  std::string catalog_version;
  std::string segments_json;  // id -> object names, as wiser render writes
};

class DemoFileWriter {
 public:
  // Creates "<path>.partial" (replacing a stale one). Throws
  // std::runtime_error naming the path on any HDF5 failure.
  DemoFileWriter(const std::string& path, const DemoFileInfo& info);
  ~DemoFileWriter();  // an uncommitted file is closed and removed
  DemoFileWriter(const DemoFileWriter&) = delete;
  DemoFileWriter& operator=(const DemoFileWriter&) = delete;

  // Adds a trajectory whose images CompressDemoImages compressed (the
  // images in `trajectory` itself are not read again).
  void Add(const DemoTrajectory& trajectory, const CompressedDemoImages& images);
  void Add(const DemoTrajectory& trajectory) { Add(trajectory, CompressDemoImages(trajectory)); }
  // Closes the file and renames it into place.
  void Commit();

 private:
  std::string path_;
  std::string partial_;
  std::int64_t file_ = -1;  // hid_t
  bool committed_ = false;
};

// Group names in a demo file, sorted. Throws std::runtime_error naming the
// path if it is not a readable HDF5 file.
std::vector<std::string> ListDemoTrajectories(const std::string& path);

// Reads one trajectory (images only if `with_images`). Throws
// std::runtime_error naming the path and group.
DemoTrajectory ReadDemoTrajectory(const std::string& path, const std::string& group,
                                  bool with_images);

}  // namespace wiser::tasks
