// The proposal library of GWM-MPC and the retrieval baselines: the 12 clean
// expert demonstrations of one scene (one per (cube slot, picture slot)
// motion, each from the exact reset pose), and nearest-neighbour search over
// their joint states.
//
// Per frame t an episode stores the joint positions observed BEFORE action t,
// the action t, and the poses of every visual body (so that GT-MPC can render
// the demonstration's real frames on demand instead of storing images). The
// state after the last action is stored as one extra frame, so futures that
// run past the end of a demonstration have a state to show.
//
// KNN follows the original planner: states are standard-scaled with the mean
// and the population standard deviation of every library frame, the distance
// is the mean over the 9 joints of the squared difference of scaled states,
// each episode contributes its best frame, the k nearest episodes are kept,
// and those farther than `max_distance` are dropped unless that would drop
// them all (then all k are kept).
//
// A recorded library takes about 5 MB (body poses of 1452 frames and its
// World). A DemoLibrary is immutable after construction and may be shared
// between threads (std::shared_ptr<const DemoLibrary>). DemoLibraryCache
// records libraries on first use, keeps them for its lifetime, and is
// thread-safe.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scenes/world.h"
#include "tasks/catalog.h"
#include "tasks/expert.h"

namespace wiser::policies {

struct LibraryEpisode {
  tasks::TaskId task;       // the demonstrated task; its index names the motion
  std::string instruction;  // the task's instruction
  // joints[t], t < frames(): observed before action t; joints[frames()]: after
  // the last action.
  std::vector<scenes::JointVector> joints;
  std::vector<std::vector<double>> actions;  // frames() rows of 8
  // One pose per SceneVisuals body of the library's world, indexed like
  // `joints`; empty for libraries built from joint data alone (tests).
  std::vector<std::vector<Eigen::Isometry3d>> visual_poses;

  int frames() const { return static_cast<int>(actions.size()); }
  int motion() const { return task.index; }  // 3 * cube_slot + picture_slot
  // The state at `frame`, clamped to [0, frames()].
  const scenes::JointVector& JointsAt(int frame) const;
  // The action at `frame`, clamped to [0, frames() - 1] (the padding rule).
  const std::vector<double>& ActionAt(int frame) const;
};

struct LibraryMatch {
  int episode = 0;  // index into DemoLibrary::episodes()
  int frame = 0;    // best frame of that episode
  double distance = 0;
  bool operator==(const LibraryMatch& o) const {
    return episode == o.episode && frame == o.frame && distance == o.distance;
  }
};

class DemoLibrary {
 public:
  // Records the 12 clean demonstrations of `scene` with the privileged expert
  // (tasks::PlanExpert from the reset pose, stepped in a simulator of the
  // scene with physics `physics_version`: the run's, so that a planner plans
  // from trajectories of the physics it is evaluated in) and keeps the
  // scene's World for rendering. Takes about 0.4 s per demonstration. Throws
  // std::runtime_error if a demonstration fails (the library must hold all 12
  // motions), std::invalid_argument for an unknown physics version, and
  // whatever building the scene throws. `robot` (scenes::RobotByName) is the
  // robot that demonstrates; its world renders the candidates.
  static std::shared_ptr<const DemoLibrary> Record(const tasks::Scene& scene,
                                                   const std::string& picture_cache,
                                                   int physics_version,
                                                   const tasks::ExpertOptions& expert = {},
                                                   const std::string& robot = "panda");

  // A library of given episodes (`world` may be null: no rendering). `name`
  // identifies it in provenance (e.g. "train/country"). Throws
  // std::invalid_argument for no episodes, an episode without frames, or
  // `joints` / `visual_poses` of the wrong length.
  DemoLibrary(std::vector<LibraryEpisode> episodes, std::shared_ptr<const scenes::World> world,
              std::string name);

  const std::string& name() const { return name_; }
  const std::vector<LibraryEpisode>& episodes() const { return episodes_; }
  int size() const { return static_cast<int>(episodes_.size()); }
  // The World the demonstrations were recorded in; null if none.
  const std::shared_ptr<const scenes::World>& world() const { return world_; }

  // The standard scaler fitted over every frame t < frames() of every episode
  // (population standard deviation; a constant joint gets scale 1).
  const scenes::JointVector& mean() const { return mean_; }
  const scenes::JointVector& scale() const { return scale_; }
  // Mean over the 9 joints of the squared difference of the scaled states.
  double Distance(const scenes::JointVector& a, const scenes::JointVector& b) const;

  // The best frame of every episode (earliest on ties), the `k` nearest
  // episodes by that distance (lower index on ties), without those farther
  // than `max_distance` unless none would remain. Sorted by distance.
  // Throws std::invalid_argument for k < 1.
  std::vector<LibraryMatch> Nearest(const scenes::JointVector& q, int k, double max_distance) const;
  // The best frame of one episode. Throws std::out_of_range for a bad index.
  LibraryMatch NearestInEpisode(const scenes::JointVector& q, int episode) const;
  // The episode demonstrating task index `motion`, or -1.
  int FindMotion(int motion) const;

 private:
  std::string name_;
  std::vector<LibraryEpisode> episodes_;
  std::shared_ptr<const scenes::World> world_;
  scenes::JointVector mean_{}, scale_{};
  int used_joints_ = scenes::kNumJoints;  // the robot's state_size()
  // Scaled states of the matchable frames, per episode.
  std::vector<std::vector<scenes::JointVector>> scaled_;
};

// Libraries of catalog scenes, recorded on first use and shared. Get() is
// thread-safe; concurrent requests for the same scene wait for one recording.
// The catalog must outlive the cache. Every library is recorded with physics
// `physics_version` (DemoLibrary::Record).
class DemoLibraryCache {
 public:
  DemoLibraryCache(const tasks::Catalog& catalog, std::string picture_cache, int physics_version,
                   tasks::ExpertOptions expert = {}, std::string robot = "panda");
  int physics_version() const { return physics_version_; }
  const std::string& robot() const { return robot_; }
  // Throws std::out_of_range for an unknown category (listing valid ones) and
  // what DemoLibrary::Record throws.
  std::shared_ptr<const DemoLibrary> Get(tasks::Split split, const std::string& category);

 private:
  struct Entry {
    std::mutex mutex;  // guards library (held while recording)
    std::shared_ptr<const DemoLibrary> library;
  };
  const tasks::Catalog& catalog_;
  std::string picture_cache_;
  int physics_version_;
  tasks::ExpertOptions expert_;
  std::string robot_;  // the robot the demonstrations are recorded with
  std::mutex mutex_;  // guards entries_ (not the entries' contents)
  std::map<std::string, std::shared_ptr<Entry>> entries_;
};

}  // namespace wiser::policies
