#include "benchmark/scene_facts.h"

#include <algorithm>
#include <vector>

#include "common/file_io.h"
#include "scenes/layout.h"
#include "tasks/picture_shapes.h"

namespace wiser::benchmark {
namespace {

nlohmann::json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json Camera(const scenes::CameraSpec& spec, const Eigen::Isometry3d& X_WC) {
  nlohmann::json rotation = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rotation.push_back(Vector(X_WC.linear().row(r).transpose()));
  return {{"width", spec.width},   {"height", spec.height}, {"fov_y_deg", spec.fov_y_deg},
          {"fx", spec.fx()},       {"fy", spec.fy()},       {"cx", spec.cx()},
          {"cy", spec.cy()},       {"near_m", spec.near_m}, {"far_m", spec.far_m},
          {"X_WC", {{"rotation", rotation}, {"translation", Vector(X_WC.translation())}}}};
}

}  // namespace

nlohmann::json SceneFacts(const std::shared_ptr<const scenes::World>& world) {
  scenes::RobotKinematics kinematics(world);
  const scenes::RobotSpec& robot = world->robot();
  kinematics.SetJoints(robot.reset);
  nlohmann::json wrist = Camera(world->wrist_camera(), kinematics.WristCameraPose());
  wrist["mounted_on"] = robot.wrist_camera_link;
  std::vector<std::string> shapes = tasks::internal::ShapeNames();
  std::sort(shapes.begin(), shapes.end());
  return {{"schema_version", 1},
          {"cameras",
           {{"main", Camera(world->main_camera(), world->X_WMainCamera())}, {"wrist", wrist}}},
          {"layout",
           {{"cube_edge", scenes::kCubeEdge},
            {"cube_x", scenes::kCubeX},
            {"cube_y", scenes::kCubeY},
            {"cube_z", scenes::kCubeZ},
            {"picture_size", scenes::kPictureSize},
            {"picture_x", scenes::kPictureX},
            {"picture_y", scenes::kPictureY},
            {"picture_z", scenes::kPictureZ},
            {"goal_z", scenes::kGoalZ}}},
          {"picture_shapes", shapes},
          {"robot",
           {{"name", robot.name},
            {"arm_joints", robot.arm_joints},
            {"state_size", robot.state_size()},
            {"action_size", robot.action_size()},
            {"base", Vector(robot.p_WBase)},
            {"reset_state", scenes::StateFromJoints(robot, robot.reset)}}}};
}

void WriteSceneFacts(const std::shared_ptr<const scenes::World>& world, const std::string& path) {
  common::WriteFileAtomically(path, SceneFacts(world).dump(2) + "\n");
}

void WriteSceneFacts(const std::string& cards_dir, int wrist_size, const std::string& path,
                     const std::string& robot) {
  scenes::SceneDescription d = scenes::DefaultSceneDescription(cards_dir);
  d.wrist_width = d.wrist_height = wrist_size;
  d.robot = robot;
  WriteSceneFacts(scenes::World::Build(d), path);
}

}  // namespace wiser::benchmark
