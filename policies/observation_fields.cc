#include "policies/observation_fields.h"

#include <array>

#include "policies/adapters.h"
#include "scenes/robot.h"

namespace wiser::policies {
namespace {

template <typename T>
ObservationField Borrowed(const char* key, const char* dtype, std::vector<std::int64_t> shape,
                          const T* data, std::size_t count) {
  ObservationField f;
  f.key = key;
  f.dtype = dtype;
  f.shape = std::move(shape);
  f.borrowed = data;
  f.bytes = count * sizeof(T);
  return f;
}

template <typename T, std::size_t N>
ObservationField Owned(const char* key, const char* dtype, const std::array<T, N>& values) {
  ObservationField f;
  f.key = key;
  f.dtype = dtype;
  f.shape = {static_cast<std::int64_t>(N)};
  f.owned.assign(reinterpret_cast<const char*>(values.data()), N * sizeof(T));
  f.bytes = f.owned.size();
  return f;
}

ObservationField OwnedVector(const char* key, const char* dtype, const std::vector<float>& values) {
  ObservationField f;
  f.key = key;
  f.dtype = dtype;
  f.shape = {static_cast<std::int64_t>(values.size())};
  f.owned.assign(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
  f.bytes = f.owned.size();
  return f;
}

ObservationField Image(const char* key, const scenes::ImageRgb8& image) {
  return Borrowed(key, "|u1", {image.height, image.width, 3}, image.data.data(), image.data.size());
}

// An RGB image at the adapter's square size (resized with padding, owned),
// or as rendered (borrowed).
ObservationField AdaptedImage(const char* key, const scenes::ImageRgb8& image, int size) {
  if (size <= 0 || (image.width == size && image.height == size)) return Image(key, image);
  const scenes::ImageRgb8 square = ResizeWithPad(image, size);
  ObservationField f;
  f.key = key;
  f.dtype = "|u1";
  f.shape = {square.height, square.width, 3};
  f.owned.assign(reinterpret_cast<const char*>(square.data.data()), square.data.size());
  f.bytes = f.owned.size();
  return f;
}

ObservationField Text(const char* key, std::string text) {
  ObservationField f;
  f.key = key;
  f.kind = ObservationField::Kind::kString;
  f.owned = std::move(text);
  return f;
}

ObservationField Integer(const char* key, std::int64_t value) {
  ObservationField f;
  f.key = key;
  f.kind = ObservationField::Kind::kInt;
  f.integer = value;
  return f;
}

}  // namespace

std::vector<ObservationField> ObservationFields(const Observation& o, const PolicyInfo& info) {
  std::vector<ObservationField> fields;
  const ObservationRequest& r = info.observations;
  const Adapter& adapter = info.adapter;
  const int size = adapter.image_size;
  switch (adapter.keys) {
    case ObservationKeys::kWiser: {
      fields.push_back(AdaptedImage("observation/image", o.main_rgb, size));
      if (r.wrist_image) {
        fields.push_back(AdaptedImage("observation/wrist_image", o.wrist_rgb, size));
      }
      // The robot's state: its arm joints (rad), then the two fingers (m):
      // 9 numbers on the Panda, 8 on the xArm6.
      std::vector<float> state;
      for (int i = 0; i < o.arm_joints; ++i)
        state.push_back(static_cast<float>(o.joint_positions[i]));
      state.push_back(static_cast<float>(o.joint_positions[scenes::kFingerSlot]));
      state.push_back(static_cast<float>(o.joint_positions[scenes::kFingerSlot + 1]));
      fields.push_back(OwnedVector("observation/state", "<f4", state));
      break;
    }
    case ObservationKeys::kDroid: {
      // openpi's pi0_droid inputs: one exterior camera, the wrist camera, 7
      // joint positions and the gripper as a closed fraction.
      fields.push_back(AdaptedImage("observation/exterior_image_1_left", o.main_rgb, size));
      if (r.wrist_image) {
        fields.push_back(AdaptedImage("observation/wrist_image_left", o.wrist_rgb, size));
      }
      std::vector<float> joints;
      for (int i = 0; i < o.arm_joints; ++i)
        joints.push_back(static_cast<float>(o.joint_positions[i]));
      fields.push_back(OwnedVector("observation/joint_position", "<f4", joints));
      const std::array<float, 1> gripper{
          static_cast<float>(DroidGripperPosition(o.joint_positions[scenes::kFingerSlot]))};
      fields.push_back(Owned("observation/gripper_position", "<f4", gripper));
      break;
    }
    case ObservationKeys::kLibero: {
      // openpi's pi0_libero inputs: the agent-view and wrist images and an
      // 8-number state: TCP position in the robot base frame (m), its
      // orientation as an axis-angle vector (rad), and the two finger
      // positions with robosuite's signs (left +, right -).
      fields.push_back(AdaptedImage("observation/image", o.main_rgb, size));
      if (r.wrist_image) {
        fields.push_back(AdaptedImage("observation/wrist_image", o.wrist_rgb, size));
      }
      const Eigen::Vector3d p = o.X_WTcp.translation() - o.p_WBase;
      const Eigen::AngleAxisd aa(o.X_WTcp.linear());
      const Eigen::Vector3d rotation = aa.axis() * aa.angle();
      const std::array<float, 8> state{float(p.x()),
                                       float(p.y()),
                                       float(p.z()),
                                       float(rotation.x()),
                                       float(rotation.y()),
                                       float(rotation.z()),
                                       float(o.joint_positions[scenes::kFingerSlot]),
                                       float(-o.joint_positions[scenes::kFingerSlot + 1])};
      fields.push_back(Owned("observation/state", "<f4", state));
      break;
    }
  }
  if (r.first_image) fields.push_back(AdaptedImage("observation/first_image", o.first_rgb, size));
  if (r.depth) {
    fields.push_back(Borrowed("observation/depth", "<f4", {o.main_depth.height, o.main_depth.width},
                              o.main_depth.data.data(), o.main_depth.data.size()));
  }
  if (r.segmentation) {
    fields.push_back(Borrowed("observation/segmentation", "<u2",
                              {o.main_segmentation.height, o.main_segmentation.width},
                              o.main_segmentation.data.data(), o.main_segmentation.data.size()));
  }
  if (r.point_cloud) {
    const auto n = static_cast<std::int64_t>(o.point_cloud.size());
    fields.push_back(Borrowed("observation/point_cloud", "<f4", {n, 3}, o.point_cloud.xyz_W.data(),
                              o.point_cloud.xyz_W.size()));
    fields.push_back(Borrowed("observation/point_cloud_rgb", "|u1", {n, 3},
                              o.point_cloud.rgb.data(), o.point_cloud.rgb.size()));
  }
  if (r.tcp_pose) {
    const Eigen::Vector3d p = o.X_WTcp.translation();
    const Eigen::Quaterniond q(o.X_WTcp.linear());
    const std::array<float, 7> pose{float(p.x()), float(p.y()), float(p.z()), float(q.w()),
                                    float(q.x()), float(q.y()), float(q.z())};
    fields.push_back(Owned("observation/tcp_pose", "<f4", pose));
  }
  fields.push_back(Text("prompt", o.episode->task->instruction));
  fields.push_back(Text("wiser/task_id", o.episode->task->id.ToString()));
  fields.push_back(Text("wiser/robot", o.robot));
  fields.push_back(Integer("wiser/episode", o.episode->episode));
  fields.push_back(Integer("wiser/step", o.step));
  return fields;
}

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace wiser::policies
