// Records expert demonstrations with every camera image, for the dataset
// (`wiser demos`). Here rather than in tasks/ because it renders: the task
// catalog library links no GL.
#pragma once

#include <cstdint>
#include <memory>

#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "tasks/catalog.h"
#include "tasks/demo_file.h"

namespace wiser::benchmark {

// CPU seconds of the calling thread that one RecordDemo spent, by part, for
// `wiser bench demos`.
struct DemoRecordTimes {
  double main_s = 0;        // main camera: RGB + segmentation (and its shadow map)
  double robot_only_s = 0;  // main camera, the robot alone
  double wrist_s = 0;       // wrist camera
  double total_s = 0;       // the whole call: the above + physics, expert, metrics
};

// Runs the expert on `task` from DemoStart(task.id, episode, seed) and
// returns the trajectory: per frame t the main RGB, wrist RGB, robot-only
// main image, main segmentation, joint positions and velocities and TCP pose
// observed BEFORE action t, the action t, and the metrics after it.
// `sim` and `renderer` must belong to `world` (the scene of the task).
tasks::DemoTrajectory RecordDemo(scenes::Simulation& sim, scenes::Renderer& renderer,
                                 std::shared_ptr<const scenes::World> world,
                                 const tasks::Task& task, int episode, std::uint64_t seed);
// The same, into `out`, whose buffers are reused: a worker recording many
// demonstrations keeps one DemoTrajectory and allocates its ~100 MB of
// images once.
void RecordDemo(scenes::Simulation& sim, scenes::Renderer& renderer,
                std::shared_ptr<const scenes::World> world, const tasks::Task& task, int episode,
                std::uint64_t seed, tasks::DemoTrajectory* out, DemoRecordTimes* times = nullptr);

// Number of demonstrations per task: 6 for train (1 reset + 5 noisy starts),
// 1 for test (the ground-truth futures GT-MPC scores).
int DemosPerTask(tasks::Split split);

}  // namespace wiser::benchmark
