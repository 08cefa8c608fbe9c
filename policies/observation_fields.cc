#include "policies/observation_fields.h"

#include <array>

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

ObservationField Image(const char* key, const scenes::ImageRgb8& image) {
  return Borrowed(key, "|u1", {image.height, image.width, 3}, image.data.data(), image.data.size());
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
  fields.push_back(Image("observation/image", o.main_rgb));
  if (r.wrist_image) fields.push_back(Image("observation/wrist_image", o.wrist_rgb));
  std::array<float, scenes::kNumJoints> state{};
  for (int i = 0; i < scenes::kNumJoints; ++i) state[i] = static_cast<float>(o.joint_positions[i]);
  fields.push_back(Owned("observation/state", "<f4", state));
  if (r.first_image) fields.push_back(Image("observation/first_image", o.first_rgb));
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
