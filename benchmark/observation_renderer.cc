#include "benchmark/observation_renderer.h"

#include <utility>

#include "common/stopwatch.h"

namespace wiser::benchmark {

ObservationRenderer::ObservationRenderer(const scenes::World& world, scenes::Renderer& renderer,
                                         const policies::ObservationRequest& request,
                                         const scenes::PointCloudOptions& point_cloud)
    : want_(request),
      renderer_(renderer),
      point_cloud_(point_cloud),
      main_(world.main_camera()),
      wrist_(world.wrist_camera()),
      X_WMain_(world.X_WMainCamera()) {}

scenes::RenderOutput ObservationRenderer::RenderMain(const scenes::Simulation& sim, bool extras) {
  const common::Stopwatch t;
  scenes::RenderRequest request;
  request.depth = extras && (want_.depth || want_.point_cloud);
  request.segmentation = extras && want_.segmentation;
  scenes::RenderOutput out = renderer_.Render(main_, X_WMain_, sim.VisualPoses(), request);
  render_s_ += t.seconds();
  return out;
}

policies::Observation ObservationRenderer::Observe(int step,
                                                   const policies::EpisodeContext* episode,
                                                   const scenes::Simulation& sim,
                                                   scenes::RenderOutput main,
                                                   const scenes::ImageRgb8& first) {
  policies::Observation obs;
  obs.step = step;
  obs.episode = episode;
  const scenes::RobotObservation robot = sim.Robot();
  obs.joint_positions = robot.q;
  obs.X_WTcp = robot.X_WTcp;
  const scenes::RobotSpec& spec = sim.world().robot();
  obs.robot = spec.name;
  obs.arm_joints = spec.arm_joints;
  obs.p_WBase = spec.p_WBase;
  obs.main_rgb = std::move(main.rgb);
  obs.main_depth = std::move(main.depth);
  obs.main_segmentation = std::move(main.segmentation);
  if (want_.first_image) obs.first_rgb = first;
  const common::Stopwatch t;
  if (want_.wrist_image) {
    obs.wrist_rgb = renderer_.Render(wrist_, sim.WristCameraPose(), sim.VisualPoses(), {}).rgb;
  }
  if (want_.point_cloud) {
    obs.point_cloud =
        scenes::BuildPointCloud(obs.main_depth, &obs.main_rgb, main_, X_WMain_, point_cloud_);
  }
  render_s_ += t.seconds();
  return obs;
}

}  // namespace wiser::benchmark
