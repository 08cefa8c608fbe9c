#include "datasets/lerobot_features.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "datasets/exporter.h"

namespace wiser::datasets {
namespace {

using Json = nlohmann::ordered_json;

const std::vector<std::string> kJointNames = {
    "panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4",        "panda_joint5",
    "panda_joint6", "panda_joint7", "panda_finger_joint1", "panda_finger_joint2"};
const std::vector<std::string> kActionNames = {"panda_joint1", "panda_joint2", "panda_joint3",
                                               "panda_joint4", "panda_joint5", "panda_joint6",
                                               "panda_joint7", "gripper"};
const std::vector<std::string> kTcpNames = {"x", "y", "z", "qw", "qx", "qy", "qz"};

struct VectorFeature {
  const char* name;
  const std::vector<std::string>* names;
  const std::vector<double> tasks::DemoTrajectory::*values;
};
const VectorFeature kVectors[] = {
    {"observation.state", &kJointNames, &tasks::DemoTrajectory::joint_positions},
    {"observation.velocity", &kJointNames, &tasks::DemoTrajectory::joint_velocities},
    {"observation.tcp_pose", &kTcpNames, &tasks::DemoTrajectory::tcp_pose},
    {"action", &kActionNames, &tasks::DemoTrajectory::actions},
};

void CheckSize(const std::string& what, std::size_t got, std::size_t want) {
  if (got != want) {
    throw std::invalid_argument("export: " + what + " holds " + std::to_string(got) +
                                " values; " + std::to_string(want) + " expected");
  }
}

Json Stats(const std::vector<double>& v, std::size_t rows, std::size_t dims) {
  Json min = Json::array(), max = Json::array(), mean = Json::array(), sd = Json::array();
  for (std::size_t d = 0; d < dims; ++d) {
    double lo = INFINITY, hi = -INFINITY, sum = 0;
    for (std::size_t r = 0; r < rows; ++r) {
      const double x = v[r * dims + d];
      lo = std::min(lo, x);
      hi = std::max(hi, x);
      sum += x;
    }
    const double m = rows > 0 ? sum / rows : 0;
    double ss = 0;
    for (std::size_t r = 0; r < rows; ++r) ss += (v[r * dims + d] - m) * (v[r * dims + d] - m);
    min.push_back(lo);
    max.push_back(hi);
    mean.push_back(m);
    sd.push_back(rows > 0 ? std::sqrt(ss / rows) : 0);
  }
  return Json{{"min", min}, {"max", max}, {"mean", mean}, {"std", sd},
              {"count", Json::array({rows})}};
}

// LeRobot's sample_indices: round(linspace(0, n - 1, k)) with k from
// estimate_num_samples (100 for episodes of 100..500 frames).
std::vector<std::size_t> SampleIndices(std::size_t n) {
  std::size_t k = 100;
  if (n < 100) {
    k = n;
  } else {
    k = std::max<std::size_t>(100, std::min<std::size_t>(
                                       static_cast<std::size_t>(std::pow(double(n), 0.75)), 10000));
  }
  std::vector<std::size_t> out;
  if (k == 0) return out;
  if (k == 1) return {0};
  const double step = double(n - 1) / double(k - 1);
  for (std::size_t i = 0; i < k; ++i) {
    out.push_back(static_cast<std::size_t>(std::nearbyint(double(i) * step)));  // half to even
  }
  return out;
}

Json ImageStats(const std::vector<std::uint8_t>& frames, int count, int height, int width) {
  // auto_downsample_height_width: frames of 300 pixels or more on a side are
  // subsampled by int(longest / 150).
  int factor = 1;
  if (std::max(width, height) >= 300) factor = std::max(width, height) / 150;
  const std::vector<std::size_t> samples = SampleIndices(static_cast<std::size_t>(count));
  const std::size_t frame_bytes = static_cast<std::size_t>(width) * height * 3;
  int lo[3] = {255, 255, 255}, hi[3] = {0, 0, 0};
  std::uint64_t sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0}, n = 0;
  for (std::size_t s : samples) {
    const std::uint8_t* f = frames.data() + s * frame_bytes;
    for (int y = 0; y < height; y += factor) {
      for (int x = 0; x < width; x += factor) {
        const std::uint8_t* p = f + (static_cast<std::size_t>(y) * width + x) * 3;
        for (int c = 0; c < 3; ++c) {
          lo[c] = std::min<int>(lo[c], p[c]);
          hi[c] = std::max<int>(hi[c], p[c]);
          sum[c] += p[c];
          sq[c] += static_cast<std::uint64_t>(p[c]) * p[c];
        }
        ++n;
      }
    }
  }
  // Per channel, [3][1][1], divided by 255 (count stays the number of frames).
  auto channels = [](const double v[3]) {
    Json out = Json::array();
    for (int c = 0; c < 3; ++c) out.push_back(Json::array({Json::array({v[c] / 255.0})}));
    return out;
  };
  double min[3], max[3], mean[3], sd[3];
  for (int c = 0; c < 3; ++c) {
    min[c] = lo[c];
    max[c] = hi[c];
    const double m = n > 0 ? double(sum[c]) / double(n) : 0;
    mean[c] = m;
    sd[c] = n > 0 ? std::sqrt(std::max(0.0, double(sq[c]) / double(n) - m * m)) : 0;
  }
  return Json{{"min", channels(min)},   {"max", channels(max)},
              {"mean", channels(mean)}, {"std", channels(sd)},
              {"count", Json::array({samples.size()})}};
}

std::vector<double> Float32(const std::vector<double>& v) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<float>(v[i]);
  return out;
}

Json FeatureEntry(const char* dtype, Json shape, Json names) {
  return Json{{"dtype", dtype}, {"shape", std::move(shape)}, {"names", std::move(names)}};
}

// Elementwise over equally nested arrays of numbers.
Json Zip(const std::vector<const Json*>& values, const std::function<double(std::vector<double>)>& f) {
  if (!values[0]->is_array()) {
    std::vector<double> x;
    for (const Json* v : values) x.push_back(v->get<double>());
    return f(x);
  }
  Json out = Json::array();
  for (std::size_t i = 0; i < values[0]->size(); ++i) {
    std::vector<const Json*> column;
    for (const Json* v : values) column.push_back(&(*v)[i]);
    out.push_back(Zip(column, f));
  }
  return out;
}

}  // namespace

std::vector<ParquetColumnSpec> LeRobotColumns() {
  std::vector<ParquetColumnSpec> columns;
  for (const VectorFeature& f : kVectors) columns.push_back({f.name, ParquetType::kFloat, true});
  columns.push_back({"next.reward", ParquetType::kFloat, false});
  columns.push_back({"next.success", ParquetType::kBoolean, false});
  columns.push_back({"next.done", ParquetType::kBoolean, false});
  columns.push_back({"timestamp", ParquetType::kFloat, false});
  for (const char* name : {"frame_index", "episode_index", "index", "task_index"}) {
    columns.push_back({name, ParquetType::kInt64, false});
  }
  return columns;
}

void AppendLeRobotRows(const tasks::DemoTrajectory& t, std::int64_t episode_index,
                       std::int64_t first_index, std::int64_t task_index,
                       std::vector<ParquetColumn>* columns) {
  const std::size_t frames = static_cast<std::size_t>(t.frames);
  const std::string where = t.id.ToString() + " start " + std::to_string(t.episode);
  std::size_t c = 0;
  for (const VectorFeature& f : kVectors) {
    const std::vector<double>& v = t.*f.values;
    const std::size_t dims = f.names->size();
    CheckSize(where + " " + f.name, v.size(), frames * dims);
    std::vector<float> row(dims);
    ParquetColumn& column = (*columns)[c++];
    for (std::size_t r = 0; r < frames; ++r) {
      for (std::size_t d = 0; d < dims; ++d) row[d] = static_cast<float>(v[r * dims + d]);
      column.AddFloatList(row.data(), dims);
    }
  }
  CheckSize(where + " success", t.success_flags.size(), frames);
  ParquetColumn& reward = (*columns)[c++];
  ParquetColumn& success = (*columns)[c++];
  ParquetColumn& done = (*columns)[c++];
  ParquetColumn& timestamp = (*columns)[c++];
  ParquetColumn& frame_index = (*columns)[c++];
  ParquetColumn& episode = (*columns)[c++];
  ParquetColumn& index = (*columns)[c++];
  ParquetColumn& task = (*columns)[c++];
  for (std::size_t r = 0; r < frames; ++r) {
    const bool s = t.success_flags[r] != 0;
    reward.AddFloat(s ? 1.0f : 0.0f);
    success.AddBool(s);
    done.AddBool(r + 1 == frames);
    timestamp.AddFloat(static_cast<float>(r) / kFps);
    frame_index.AddInt64(static_cast<std::int64_t>(r));
    episode.AddInt64(episode_index);
    index.AddInt64(first_index + static_cast<std::int64_t>(r));
    task.AddInt64(task_index);
  }
}

std::string LeRobotHfFeaturesJson() {
  Json features = Json::object();
  auto value = [](const char* dtype) { return Json{{"dtype", dtype}, {"_type", "Value"}}; };
  for (const VectorFeature& f : kVectors) {
    features[f.name] = Json{{"feature", value("float32")},
                            {"length", f.names->size()},
                            {"_type", "Sequence"}};
  }
  features["next.reward"] = value("float32");
  features["next.success"] = value("bool");
  features["next.done"] = value("bool");
  features["timestamp"] = value("float32");
  for (const char* name : {"frame_index", "episode_index", "index", "task_index"}) {
    features[name] = value("int64");
  }
  return Json{{"info", {{"features", features}}}}.dump();
}

Json LeRobotVideoInfo(int width, int height, VideoCodec codec) {
  return Json{{"video.height", height},      {"video.width", width},
              {"video.codec", VideoCodecName(codec)},
              {"video.pix_fmt", "yuv420p"},   {"video.is_depth_map", false},
              {"video.fps", kFps},            {"video.channels", 3},
              {"has_audio", false}};
}

Json LeRobotFeatures(int main_width, int main_height, int wrist_width, int wrist_height,
                     const Json& video_info) {
  Json features = Json::object();
  const Json image_names = Json::array({"height", "width", "channels"});
  Json main = FeatureEntry("video", Json::array({main_height, main_width, 3}), image_names);
  main["info"] = video_info.at(kMainVideoKey);
  features[kMainVideoKey] = main;
  Json wrist = FeatureEntry("video", Json::array({wrist_height, wrist_width, 3}), image_names);
  wrist["info"] = video_info.at(kWristVideoKey);
  features[kWristVideoKey] = wrist;
  for (const VectorFeature& f : kVectors) {
    features[f.name] = FeatureEntry("float32", Json::array({f.names->size()}), *f.names);
  }
  features["next.reward"] = FeatureEntry("float32", Json::array({1}), nullptr);
  features["next.success"] = FeatureEntry("bool", Json::array({1}), nullptr);
  features["next.done"] = FeatureEntry("bool", Json::array({1}), nullptr);
  features["timestamp"] = FeatureEntry("float32", Json::array({1}), nullptr);
  for (const char* name : {"frame_index", "episode_index", "index", "task_index"}) {
    features[name] = FeatureEntry("int64", Json::array({1}), nullptr);
  }
  return features;
}

Json LeRobotEpisodeStats(const tasks::DemoTrajectory& t, std::int64_t episode_index,
                         std::int64_t first_index, std::int64_t task_index) {
  const std::size_t frames = static_cast<std::size_t>(t.frames);
  Json stats = Json::object();
  stats[kMainVideoKey] = ImageStats(t.main_rgb, t.frames, t.main_height, t.main_width);
  stats[kWristVideoKey] = ImageStats(t.wrist_rgb, t.frames, t.wrist_height, t.wrist_width);
  for (const VectorFeature& f : kVectors) {
    stats[f.name] = Stats(Float32(t.*f.values), frames, f.names->size());
  }
  std::vector<double> success(frames), done(frames), timestamp(frames), frame_index(frames),
      episode(frames, double(episode_index)), index(frames), task(frames, double(task_index));
  for (std::size_t r = 0; r < frames; ++r) {
    success[r] = t.success_flags[r] ? 1 : 0;
    done[r] = r + 1 == frames ? 1 : 0;
    timestamp[r] = static_cast<float>(r) / kFps;
    frame_index[r] = double(r);
    index[r] = double(first_index + static_cast<std::int64_t>(r));
  }
  stats["next.reward"] = Stats(success, frames, 1);
  stats["next.success"] = Stats(success, frames, 1);
  stats["next.done"] = Stats(done, frames, 1);
  stats["timestamp"] = Stats(timestamp, frames, 1);
  stats["frame_index"] = Stats(frame_index, frames, 1);
  stats["episode_index"] = Stats(episode, frames, 1);
  stats["index"] = Stats(index, frames, 1);
  stats["task_index"] = Stats(task, frames, 1);
  return stats;
}

Json AggregateLeRobotStats(const std::vector<Json>& list) {
  Json out = Json::object();
  if (list.empty()) return out;
  for (const auto& [key, ignored] : list[0].items()) {
    std::vector<const Json*> mins, maxs, means, stds, counts;
    for (const Json& s : list) {
      const Json& f = s.at(key);
      mins.push_back(&f.at("min"));
      maxs.push_back(&f.at("max"));
      means.push_back(&f.at("mean"));
      stds.push_back(&f.at("std"));
      counts.push_back(&f.at("count"));
    }
    std::vector<double> n;
    double total = 0;
    for (const Json* c : counts) {
      n.push_back((*c)[0].get<double>());
      total += n.back();
    }
    const Json mean = Zip(means, [&](std::vector<double> m) {
      double s = 0;
      for (std::size_t i = 0; i < m.size(); ++i) s += m[i] * n[i];
      return s / total;
    });
    // Pooled variance: sum n_i (var_i + (mean_i - mean)^2) / N.
    std::vector<const Json*> pooled_input;
    for (std::size_t i = 0; i < list.size(); ++i) {
      pooled_input.push_back(means[i]);
      pooled_input.push_back(stds[i]);
    }
    pooled_input.push_back(&mean);
    const Json sd = Zip(pooled_input, [&](std::vector<double> v) {
      const double m = v.back();
      double s = 0;
      for (std::size_t i = 0; i < n.size(); ++i) {
        const double d = v[2 * i] - m;
        s += n[i] * (v[2 * i + 1] * v[2 * i + 1] + d * d);
      }
      return std::sqrt(s / total);
    });
    out[key] = Json{
        {"min", Zip(mins, [](std::vector<double> v) { return *std::min_element(v.begin(), v.end()); })},
        {"max", Zip(maxs, [](std::vector<double> v) { return *std::max_element(v.begin(), v.end()); })},
        {"mean", mean},
        {"std", sd},
        {"count", Json::array({static_cast<std::int64_t>(total)})}};
  }
  return out;
}

}  // namespace wiser::datasets
