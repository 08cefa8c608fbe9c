#include "policies/builtin/demo_library.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "scenes/simulation.h"
#include "tasks/rollout.h"
#include "tasks/scene_setup.h"

namespace wiser::policies {

const scenes::JointVector& LibraryEpisode::JointsAt(int frame) const {
  return joints[std::clamp(frame, 0, frames())];
}

const std::vector<double>& LibraryEpisode::ActionAt(int frame) const {
  return actions[std::clamp(frame, 0, frames() - 1)];
}

namespace {

// Keeps the joint state and the visual body poses before every step.
class FrameRecorder : public tasks::RolloutObserver {
 public:
  explicit FrameRecorder(LibraryEpisode* episode) : episode_(*episode) {}
  void BeforeStep(int, bool, const scenes::Simulation& sim) override { Keep(sim); }
  void Keep(const scenes::Simulation& sim) {
    episode_.joints.push_back(sim.Robot().q);
    episode_.visual_poses.push_back(sim.VisualPoses());
  }

 private:
  LibraryEpisode& episode_;
};

}  // namespace

std::shared_ptr<const DemoLibrary> DemoLibrary::Record(const tasks::Scene& scene,
                                                       const std::string& picture_cache,
                                                       int physics_version,
                                                       const tasks::ExpertOptions& expert,
                                                       const std::string& robot) {
  tasks::WorldOptions options;
  options.picture_cache = picture_cache;
  options.robot = robot;
  options.physics = scenes::PhysicsOptions::ForVersion(physics_version);
  const std::shared_ptr<const scenes::World> world = tasks::BuildWorld(scene, options);
  scenes::Simulation sim(world);
  std::vector<LibraryEpisode> episodes;
  for (const tasks::Task& task : scene.tasks) {
    const int cube = task.id.cube_slot(), picture = task.id.picture_slot();
    LibraryEpisode e;
    e.task = task.id;
    e.instruction = task.instruction;
    tasks::ExpertActions planned(world, cube, picture, expert);
    FrameRecorder frames(&e);
    tasks::Rollout rollout(sim, cube, picture);
    rollout.Run(world->robot().reset, expert.episode_steps, planned, {&frames});
    frames.Keep(sim);  // the state after the last action
    e.actions = planned.plan();
    if (!rollout.metrics().success) {
      throw std::runtime_error("demo library: the expert demonstration of " + task.id.ToString() +
                               " failed (cube " + std::to_string(rollout.metrics().cube_to_goal_m) +
                               " m from the goal); the library needs all 12 motions");
    }
    episodes.push_back(std::move(e));
  }
  return std::make_shared<const DemoLibrary>(
      std::move(episodes), world,
      std::string(tasks::SplitName(scene.split)) + "/" + scene.category);
}

DemoLibrary::DemoLibrary(std::vector<LibraryEpisode> episodes,
                         std::shared_ptr<const scenes::World> world, std::string name)
    : name_(std::move(name)), episodes_(std::move(episodes)), world_(std::move(world)) {
  if (episodes_.empty()) {
    throw std::invalid_argument("demo library '" + name_ + "': no episodes");
  }
  const scenes::RobotSpec robot = world_ ? world_->robot() : scenes::PandaRobot();
  used_joints_ = robot.state_size();
  for (const LibraryEpisode& e : episodes_) {
    const std::string who = "demo library '" + name_ + "', episode " + e.task.ToString();
    if (e.frames() < 1) throw std::invalid_argument(who + ": no frames");
    if (static_cast<int>(e.joints.size()) != e.frames() + 1) {
      throw std::invalid_argument(who + ": " + std::to_string(e.joints.size()) +
                                  " joint states for " + std::to_string(e.frames()) +
                                  " actions; valid: actions + 1");
    }
    if (!e.visual_poses.empty() && e.visual_poses.size() != e.joints.size()) {
      throw std::invalid_argument(who + ": " + std::to_string(e.visual_poses.size()) +
                                  " visual pose sets; valid: 0 or one per joint state");
    }
    for (const auto& a : e.actions) {
      if (static_cast<int>(a.size()) != robot.action_size()) {
        throw std::invalid_argument(who + ": an action has " + std::to_string(a.size()) +
                                    " numbers; valid: " + std::to_string(robot.action_size()) +
                                    " (robot " + robot.name + ")");
      }
    }
  }
  // Fit the scaler over the matchable frames (t < frames()).
  std::array<double, scenes::kNumJoints> sum{}, sum_sq{};
  double n = 0;
  for (const LibraryEpisode& e : episodes_) {
    for (int t = 0; t < e.frames(); ++t) {
      for (int j = 0; j < scenes::kNumJoints; ++j) sum[j] += e.joints[t][j];
      n += 1;
    }
  }
  for (int j = 0; j < scenes::kNumJoints; ++j) mean_[j] = sum[j] / n;
  for (const LibraryEpisode& e : episodes_) {
    for (int t = 0; t < e.frames(); ++t) {
      for (int j = 0; j < scenes::kNumJoints; ++j) {
        const double d = e.joints[t][j] - mean_[j];
        sum_sq[j] += d * d;
      }
    }
  }
  for (int j = 0; j < scenes::kNumJoints; ++j) {
    const double sd = std::sqrt(sum_sq[j] / n);
    scale_[j] = sd > 1e-12 ? sd : 1.0;
  }
  scaled_.resize(episodes_.size());
  for (size_t i = 0; i < episodes_.size(); ++i) {
    const LibraryEpisode& e = episodes_[i];
    for (int t = 0; t < e.frames(); ++t) {
      scenes::JointVector s;
      for (int j = 0; j < scenes::kNumJoints; ++j) s[j] = (e.joints[t][j] - mean_[j]) / scale_[j];
      scaled_[i].push_back(s);
    }
  }
}

double DemoLibrary::Distance(const scenes::JointVector& a, const scenes::JointVector& b) const {
  double sum = 0;
  for (int j = 0; j < scenes::kNumJoints; ++j) {
    const double d = (a[j] - b[j]) / scale_[j];
    sum += d * d;
  }
  // Unused slots (scenes/robot.h) are zero in both and add nothing; the mean
  // is over the robot's joints (all 9 on the Panda).
  return sum / used_joints_;
}

LibraryMatch DemoLibrary::NearestInEpisode(const scenes::JointVector& q, int episode) const {
  if (episode < 0 || episode >= size()) {
    throw std::out_of_range("demo library '" + name_ + "': episode " + std::to_string(episode) +
                            " is out of range; valid: 0.." + std::to_string(size() - 1));
  }
  scenes::JointVector s;
  for (int j = 0; j < scenes::kNumJoints; ++j) s[j] = (q[j] - mean_[j]) / scale_[j];
  LibraryMatch best{episode, 0, 0};
  bool first = true;
  const auto& frames = scaled_[episode];
  for (size_t t = 0; t < frames.size(); ++t) {
    double sum = 0;
    for (int j = 0; j < scenes::kNumJoints; ++j) {
      const double d = frames[t][j] - s[j];
      sum += d * d;
    }
    const double distance = sum / scenes::kNumJoints;
    if (first || distance < best.distance) {
      best.frame = static_cast<int>(t);
      best.distance = distance;
      first = false;
    }
  }
  return best;
}

std::vector<LibraryMatch> DemoLibrary::Nearest(const scenes::JointVector& q, int k,
                                               double max_distance) const {
  if (k < 1) {
    throw std::invalid_argument("demo library: k must be >= 1, got " + std::to_string(k));
  }
  std::vector<LibraryMatch> best;
  for (int i = 0; i < size(); ++i) best.push_back(NearestInEpisode(q, i));
  std::stable_sort(best.begin(), best.end(), [](const LibraryMatch& a, const LibraryMatch& b) {
    return a.distance < b.distance;
  });
  if (static_cast<int>(best.size()) > k) best.resize(k);
  std::vector<LibraryMatch> kept;
  for (const LibraryMatch& m : best) {
    if (m.distance <= max_distance) kept.push_back(m);
  }
  return kept.empty() ? best : kept;
}

int DemoLibrary::FindMotion(int motion) const {
  for (int i = 0; i < size(); ++i) {
    if (episodes_[i].motion() == motion) return i;
  }
  return -1;
}

DemoLibraryCache::DemoLibraryCache(const tasks::Catalog& catalog, std::string picture_cache,
                                   int physics_version, tasks::ExpertOptions expert,
                                   std::string robot)
    : catalog_(catalog),
      picture_cache_(std::move(picture_cache)),
      physics_version_(physics_version),
      expert_(expert),
      robot_(std::move(robot)) {}

std::shared_ptr<const DemoLibrary> DemoLibraryCache::Get(tasks::Split split,
                                                         const std::string& category) {
  const tasks::Scene& scene = catalog_.Find(split, category);  // throws for unknown names
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::shared_ptr<Entry>& slot = entries_[std::string(tasks::SplitName(split)) + "/" + category];
    if (!slot) slot = std::make_shared<Entry>();
    entry = slot;
  }
  std::lock_guard<std::mutex> lock(entry->mutex);
  if (!entry->library) {
    entry->library = DemoLibrary::Record(scene, picture_cache_, physics_version_, expert_, robot_);
  }
  return entry->library;
}

}  // namespace wiser::policies
