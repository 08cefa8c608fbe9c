// What a policy observes, rendered from a simulator state: the main camera
// (with depth and segmentation when asked), the wrist camera, the point
// cloud and the robot state, as one policies::Observation. The episode
// runner renders every query's observation with it, and so does the Python
// environment (python/environment.h), so both see the same pixels.
//
// An ObservationRenderer borrows the world and the renderer (both must
// outlive it) and keeps the time it spent rendering. One per thread, like the
// Renderer it uses.
#pragma once

#include "policies/policy.h"
#include "scenes/point_cloud/point_cloud.h"
#include "scenes/render/renderer.h"
#include "scenes/simulation.h"
#include "scenes/world.h"

namespace wiser::benchmark {

class ObservationRenderer {
 public:
  ObservationRenderer(const scenes::World& world, scenes::Renderer& renderer,
                      const policies::ObservationRequest& request,
                      const scenes::PointCloudOptions& point_cloud);

  // The main camera at `sim`'s state; with depth (also for the point cloud)
  // and segmentation as the request asks when `extras`. Throws what the
  // renderer throws.
  scenes::RenderOutput RenderMain(const scenes::Simulation& sim, bool extras);

  // The observation of the query at control step `step`: `main` (from
  // RenderMain(sim, true), or empty when the caller observes no main camera)
  // moved in, the robot's joints and TCP pose, the wrist image and the point
  // cloud as requested, and a copy of `first` when the first image is
  // requested. Throws what the renderer and the point cloud throw.
  policies::Observation Observe(int step, const policies::EpisodeContext* episode,
                                const scenes::Simulation& sim, scenes::RenderOutput main,
                                const scenes::ImageRgb8& first);

  // Wall time spent rendering since construction (s).
  double render_seconds() const { return render_s_; }

 private:
  const policies::ObservationRequest& want_;
  scenes::Renderer& renderer_;
  const scenes::PointCloudOptions point_cloud_;
  const scenes::CameraSpec main_, wrist_;
  const Eigen::Isometry3d X_WMain_;
  double render_s_ = 0;
};

}  // namespace wiser::benchmark
